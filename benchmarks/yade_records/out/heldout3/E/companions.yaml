# companion (reference) records of each record, folders relative to this folder
yE_beam1:
- yE_ref1
- yE_ref2
yE_beam2:
- yE_ref1
- yE_ref2
yE_beam3:
- yE_ref1
- yE_ref2
yE_beam4:
- yE_ref1
- yE_ref2
yE_beam5:
- yE_ref1
- yE_ref2
yE_beam6:
- yE_ref1
- yE_ref2
yE_beam7:
- yE_ref1
- yE_ref2
yE_beam8:
- yE_ref1
- yE_ref2
yE_ref1:
- yE_ref2
yE_ref2:
- yE_ref1

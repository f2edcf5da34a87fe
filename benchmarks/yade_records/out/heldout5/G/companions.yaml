# companion (reference) records of each record, folders relative to this folder
yG_beam1:
- yG_ref1
- yG_ref2
yG_beam2:
- yG_ref1
- yG_ref2
yG_beam3:
- yG_ref1
- yG_ref2
yG_beam4:
- yG_ref1
- yG_ref2
yG_beam5:
- yG_ref1
- yG_ref2
yG_beam6:
- yG_ref1
- yG_ref2
yG_beam7:
- yG_ref1
- yG_ref2
yG_beam8:
- yG_ref1
- yG_ref2
yG_ref1:
- yG_ref2
yG_ref2:
- yG_ref1

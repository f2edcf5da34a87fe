# companion (reference) records of each record, folders relative to this folder
yD_beam1:
- yD_ref1
- yD_ref2
yD_beam2:
- yD_ref1
- yD_ref2
yD_beam3:
- yD_ref1
- yD_ref2
yD_beam4:
- yD_ref1
- yD_ref2
yD_beam5:
- yD_ref1
- yD_ref2
yD_beam6:
- yD_ref1
- yD_ref2
yD_beam7:
- yD_ref1
- yD_ref2
yD_beam8:
- yD_ref1
- yD_ref2
yD_ref1:
- yD_ref2
yD_ref2:
- yD_ref1

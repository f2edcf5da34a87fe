# companion (reference) records of each record, folders relative to this folder
yH_beam1:
- yH_ref1
- yH_ref2
yH_beam2:
- yH_ref1
- yH_ref2
yH_beam3:
- yH_ref1
- yH_ref2
yH_beam4:
- yH_ref1
- yH_ref2
yH_beam5:
- yH_ref1
- yH_ref2
yH_beam6:
- yH_ref1
- yH_ref2
yH_beam7:
- yH_ref1
- yH_ref2
yH_beam8:
- yH_ref1
- yH_ref2
yH_ref1:
- yH_ref2
yH_ref2:
- yH_ref1

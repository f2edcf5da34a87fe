# companion (reference) records of each record, folders relative to this folder
yB_beam1:
- yB_ref1
- yB_ref2
yB_beam2:
- yB_ref1
- yB_ref2
yB_beam3:
- yB_ref1
- yB_ref2
yB_beam4:
- yB_ref1
- yB_ref2
yB_beam5:
- yB_ref1
- yB_ref2
yB_beam6:
- yB_ref1
- yB_ref2
yB_ref1:
- yB_ref2
yB_ref2:
- yB_ref1

# companion (reference) records of each record, folders relative to this folder
yA_beam1:
- yA_ref1
- yA_ref2
yA_beam2:
- yA_ref1
- yA_ref2
yA_beam3:
- yA_ref1
- yA_ref2
yA_beam4:
- yA_ref1
- yA_ref2
yA_beam5:
- yA_ref1
- yA_ref2
yA_beam6:
- yA_ref1
- yA_ref2
yA_ref1:
- yA_ref2
yA_ref2:
- yA_ref1

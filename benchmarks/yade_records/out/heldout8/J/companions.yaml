# companion (reference) records of each record, folders relative to this folder
yJ_beam1:
- yJ_ref1
- yJ_ref2
yJ_beam2:
- yJ_ref1
- yJ_ref2
yJ_beam3:
- yJ_ref1
- yJ_ref2
yJ_beam4:
- yJ_ref1
- yJ_ref2
yJ_beam5:
- yJ_ref1
- yJ_ref2
yJ_beam6:
- yJ_ref1
- yJ_ref2
yJ_beam7:
- yJ_ref1
- yJ_ref2
yJ_beam8:
- yJ_ref1
- yJ_ref2
yJ_ref1:
- yJ_ref2
yJ_ref2:
- yJ_ref1

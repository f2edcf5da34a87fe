# companion (reference) records of each record, folders relative to this folder
yC_beam1:
- yC_ref1
- yC_ref2
yC_beam2:
- yC_ref1
- yC_ref2
yC_beam3:
- yC_ref1
- yC_ref2
yC_beam4:
- yC_ref1
- yC_ref2
yC_beam5:
- yC_ref1
- yC_ref2
yC_beam6:
- yC_ref1
- yC_ref2
yC_ref1:
- yC_ref2
yC_ref2:
- yC_ref1

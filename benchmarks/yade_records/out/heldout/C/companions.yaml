# companion (reference) records of each record, folders relative to this folder
yC_beam1:
- yC_ref1
- yC_ref2
yC_ref1:
- yC_ref2
yC_ref2:
- yC_ref1

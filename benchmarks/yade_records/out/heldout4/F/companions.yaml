# companion (reference) records of each record, folders relative to this folder
yF_beam1:
- yF_ref1
- yF_ref2
yF_beam2:
- yF_ref1
- yF_ref2
yF_beam3:
- yF_ref1
- yF_ref2
yF_beam4:
- yF_ref1
- yF_ref2
yF_beam5:
- yF_ref1
- yF_ref2
yF_beam6:
- yF_ref1
- yF_ref2
yF_beam7:
- yF_ref1
- yF_ref2
yF_beam8:
- yF_ref1
- yF_ref2
yF_ref1:
- yF_ref2
yF_ref2:
- yF_ref1

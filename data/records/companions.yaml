# companion (reference) records of each record, folders relative to data/records/:
# python -m dem diagnose data/records/R --reference data/records/C ... for each C of R
batch_A_beam1:
- batch_A_ref1
- batch_A_ref2
batch_A_beam2:
- batch_A_ref1
- batch_A_ref2
batch_A_beam3:
- batch_A_ref1
- batch_A_ref2
batch_A_beam4:
- batch_A_ref1
- batch_A_ref2
batch_A_ref1:
- batch_A_ref2
batch_A_ref2:
- batch_A_ref1

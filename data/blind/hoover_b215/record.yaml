id: hoover_b215
specimen:
  length_mm: 516.0      # not given: 2.4 D, as the B93 record assumes
  width_mm: 40.0
  depth_mm: 215.0
setup:
  span_mm: 469.0
  load_span_mm: 0
  loading: deflection
  notch_depth_mm: 65.0
material:
  E_GPa: 34.4
  fc_MPa: 55.6
  GF_N_per_m: 104.0
  max_aggregate_mm: 10.0
notes: >-
  The D = 215 mm beam of the Hoover et al. (2013) batch (same concrete as data/records/hoover_b93):
  40 mm thick, span 469 mm, notch 65 mm.  No curve: a blind prediction (python -m dem predict
  data/blind/hoover_b215 --calibrate-on data/records/hoover_b93); the comparison needs the held-out
  test curve, which this repository does not hold.

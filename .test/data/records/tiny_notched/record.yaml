id: tiny_notched
specimen:
  length_mm: 200.0
  width_mm: 40.0
  depth_mm: 50.0
setup:
  span_mm: 160.0
  load_span_mm: 0
  loading: deflection
  notch_depth_mm: 15.0
material:
  E_GPa: 34.4
  fc_MPa: 55.6
  GF_N_per_m: 104.0
  max_aggregate_mm: 16.0
notes: >-
  SYNTHETIC.  A made-up small notched three-point beam for the CI smoke workflow (the predict rule
  end to end on a few hundred spheres); geometry and material only, no curve.  Not a test record.

id: batch_A_ref2
specimen:
  length_mm: 400.0
  width_mm: 100.0
  depth_mm: 100.0
  mass_kg: 9.663315659382544
setup:
  span_mm: 300.0
  load_span_mm: 100.0
  rate_mm_per_s: 0.002183035438000088
  loading: crosshead
material:
  E_GPa: 33.5
  poisson: 0.2
  density_kg_m3: 2416.0
  fc_MPa: 30.78
  ft_split_MPa: 3.024
notes: 'SYNTHETIC record, not a measurement: made by benchmarks.synth'

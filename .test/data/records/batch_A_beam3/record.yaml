id: batch_A_beam3
specimen:
  length_mm: 504.0
  width_mm: 105.0
  depth_mm: 105.0
  mass_kg: 13.423794948231263
setup:
  span_mm: 450.0
  load_span_mm: 150.0
  rate_mm_per_s: 0.00270275251896911
  loading: crosshead
material:
  E_GPa: 33.5
  poisson: 0.2
  density_kg_m3: 2416.0
  fc_MPa: 30.78
  ft_split_MPa: 3.024
notes: 'SYNTHETIC record, not a measurement: made by benchmarks.synth'

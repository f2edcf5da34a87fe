id: batch_A_beam2
specimen:
  length_mm: 600.0
  width_mm: 150.0
  depth_mm: 150.0
  mass_kg: 32.613690350416086
setup:
  span_mm: 450.0
  load_span_mm: 150.0
  rate_mm_per_s: 0.0017781625729026808
  loading: crosshead
material:
  E_GPa: 33.5
  poisson: 0.2
  density_kg_m3: 2416.0
  fc_MPa: 30.78
  ft_split_MPa: 3.024
notes: 'SYNTHETIC record, not a measurement: made by benchmarks.synth'

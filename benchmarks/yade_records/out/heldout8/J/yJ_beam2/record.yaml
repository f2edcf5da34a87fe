id: yJ_beam2
specimen:
  length_mm: 535.0
  width_mm: 105.0
  depth_mm: 105.0
setup:
  span_mm: 450.0
  load_span_mm: 150.0
  rate_mm_per_s: 0.000917
  loading: crosshead
material:
  E_GPa: 27.9
  poisson: 0.2
  density_kg_m3: 2500.0
  fc_MPa: 27.0
  ft_split_MPa: 3.8
notes: 'Synthetic benchmark record, not a measurement: simulated with YADE 2023.02a
  (CPM law) by benchmarks/yade_records (generate.py); measurement noise added'

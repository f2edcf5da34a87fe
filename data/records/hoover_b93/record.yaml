id: hoover_b93
specimen:
  length_mm: 223.2      # not in the source files: taken as 2.4 D (the test series' proportion), an assumption
  width_mm: 40.0
  depth_mm: 93.0
setup:
  span_mm: 202.4        # 2.176 D
  load_span_mm: 0       # centre (three-point) loading
  loading: deflection   # closed loop; the curve is load vs mid-span deflection, no time channel
  notch_depth_mm: 27.9  # a/D = 0.3 (the source: 27-28 mm)
material:
  E_GPa: 34.4           # 75x150 mm cylinders, 400 days
  fc_MPa: 55.6          # mean cylinder strength, 400 days
  GF_N_per_m: 104.0     # work of fracture 0.097-0.111 N/mm (the paper): the middle of the range
  max_aggregate_mm: 10.0
notes: >-
  Hoover, Bazant, Vorel, Wendner, Hubler, "Comprehensive concrete fracture tests: description and
  results", Eng. Fract. Mech. 114 (2013) 92-103, doi:10.1016/j.engfracmech.2013.08.007; Wendner et
  al., Mater. Struct. 48 (2015) 3603-3626, doi:10.1617/s11527-014-0426-0.  curve.csv is the group's
  mean curve (force_N as load_N, midspan deflection); envelope_min.csv / envelope_max.csv are its
  min/max envelope, the scatter band.  See SOURCE.md.

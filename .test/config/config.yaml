# CI smoke scenario: a small beam (span = 3 x depth, as ASTM C78), so the whole pipeline runs in
# a few minutes on 2 cores (measured: .ci/slurm-smoke prints both runs' times).
results_dir: results
aggregates:
  fine: data/aggregates/fine.csv
  coarse: data/aggregates/coarse.csv
mix:
  fine_kg_m3: 744
  coarse_kg_m3: 1707
packing:
  length_mm: 240
  width_mm: 60
  depth_mm: 60
  models: [uniform]        # the graded model runs in the mix what-ifs below
  radius_mm: 5.0
  dmin_mm: 9.5
  solid_fraction: 0.55
  seeds: [1]
flexure:
  span_mm: 180
  support_diameter_mm: 20
  nose_diameter_mm: 20
  max_crosshead_mm: 0.5
calibration:
  seeds: [1]
  prism_mm: [60, 60, 120]
  disc_mm: [100, 50]
  tol: 0.05
prediction:
  specimens: .test/data/specimens.csv
  seeds: [1]
  softening_calibrated: false       # the G_F-calibrated beams: a work-of-fracture calibration, too long here
mixes:
  table: .test/data/mixes.csv
  seeds: [1]
  model: graded        # spheres from the combined sieve curve above 9.5 mm, x0.6 to suit the 60 mm beam
  dmin_mm: 9.5
  scale: 0.6
  solid_fraction: 0.55
  calibration_seeds: [1]
  prism_mm: [60, 60, 120]
  disc_mm: [100, 50]
diagnosis:
  records_dir: .test/data/records   # one shipped record (data/records/batch_A_beam3), hinge simulator
  budget: 20
predict:
  records_dir: .test/data/records   # tiny_notched: a small notched beam, geometry only (no curve)
  softening: false                  # the calibration's rel_ductility (the GF calibration: tests/)
  seeds: 1                          # one packing seed keeps the smoke run short (the default is 3)

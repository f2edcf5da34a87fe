# Default pipeline configuration: the seed paper's beam and mix (data/seed, data/aggregates).
# Every key is checked against workflow/schemas/config.schema.yaml before any rule runs.
results_dir: results
aggregates:
  fine: data/aggregates/fine.csv
  coarse: data/aggregates/coarse.csv
mix:
  fine_kg_m3: 744      # seed Table 1
  coarse_kg_m3: 1707   # seed Table 1
packing:
  length_mm: 535
  width_mm: 105
  depth_mm: 105
  models: [uniform, graded]  # uniform: one diameter (the seed's 10 mm spheres); graded: from the combined sieve curve
  radius_mm: 5.0
  dmin_mm: 4.75
  seeds: [1]
mixes:                 # mix-design what-ifs (workflow/rules/mix.smk): one results/mix~NAME/ per row
  table: data/mixes.csv
  base: base            # the row the relations are anchored on (the seed's Table 1)
  seeds: [1, 2, 3]      # packing seeds of the base specimen's beam per mix
  model: graded         # spheres from each mix's combined sieve curve (uniform: the seed's 10 mm spheres for every mix)
  dmin_mm: 9.5          # graded: smallest resolved sphere -- the seed's 10 mm size class and up; finer is matrix

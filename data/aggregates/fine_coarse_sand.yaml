# Companion metadata of fine_coarse_sand.csv (read by gradation.analyze).
name: fine_coarse_sand
kind: fine
original_mass_g: 500.0   # oven-dry mass before sieving; the sieved masses sum to 499.0 g (loss 0.20 % < 0.3 %, ASTM C136 §8.7)
c33: fine
reconstructed: true
source: >-
  CONSTRUCTED what-if table, not a measurement: a coarser natural sand for the mix-design
  what-if "coarse_sand" of data/mixes.csv (issue 8), to be compared with the seed's zone III
  sand (fine.csv, FM 2.239).
reasoning: >-
  Masses chosen so that, on the basis of the original dry mass (ASTM C136 §9.1), the
  cumulative percentages retained on the FM sieves are 4.75: 4, 2.36: 16, 1.18: 34, 0.6: 58,
  0.3: 84, 0.15: 96 %; FM = (4 + 16 + 34 + 58 + 84 + 96)/100 = 2.92 (ASTM C136 §9.2), inside
  the ASTM C33 §6.3 range 2.3-3.1.  Passing 96, 84, 66, 42, 16, 4 % lies inside every ASTM C33
  Table 1 limit (4.75: 95-100, 2.36: 80-100, 1.18: 50-85, 0.6: 25-60, 0.3: 5-30, 0.15: 0-10) and
  inside IS 383:2016 Table 9 zone II (90-100, 75-100, 55-90, 35-59, 8-30, 0-10), outside zone I
  (0.6 mm: 15-34) and zone III (0.6 mm: 60-79).  A 500 g sample exceeds the 300 g minimum of
  ASTM C136 §7.3.

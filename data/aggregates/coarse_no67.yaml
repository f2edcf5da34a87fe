# Companion metadata of coarse_no67.csv (read by gradation.analyze).
name: coarse_no67
kind: coarse
original_mass_g: 8000.0  # oven-dry mass before sieving; the sieved masses sum to 7990 g (loss 0.125 % < 0.3 %, ASTM C136 §8.7)
c33: "67"
reconstructed: true
source: >-
  CONSTRUCTED what-if table, not a measurement: a 19 mm crushed-stone coarse aggregate of ASTM C33
  size No. 67 (19 to 4.75 mm) for the mix-design what-if "coarse19" of data/mixes.csv (issue 8),
  to be compared with the seed's 37.5 mm coarse aggregate (coarse.csv).
reasoning: >-
  Masses chosen so that, on the basis of the original dry mass (ASTM C136 §9.1), the percentages
  passing are 25: 100, 19: 95, 12.5: 60, 9.5: 38, 4.75: 5, 2.36: 2, 1.18: 1 %, near the middle of
  every ASTM C33 Table 2 No. 67 limit (25: 100, 19: 90-100, 9.5: 20-55, 4.75: 0-10, 2.36: 0-5).
  An 8 kg sample exceeds the 5 kg minimum of ASTM C136 §7.4 for a 19 mm nominal maximum size.

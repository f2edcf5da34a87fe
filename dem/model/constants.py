"""Physical constants, one place each (SI)."""

#: standard acceleration of gravity, m/s² (3rd CGPM, 1901; ISO 80000-3): self weight of beams
G_STANDARD = 9.80665

"""Layer 6 — mix what-ifs: a mix table, targets from w/c, parameters scaled from a calibration,
beams per mix and the sweep (:mod:`.whatif`).

May import: layers 0–5.
"""

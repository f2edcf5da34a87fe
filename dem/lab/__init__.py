"""Layer 4 — laboratory data: test records and their signal processing (:mod:`.records`) and the
audit of the seed paper's tables (:mod:`.audit`).

May import: layers 0–3 (for the strength formula and the concrete relations).
"""

"""The YADE diagnosis benchmark's population of the issue's goal ("effects beyond three normal
tolerances", benchmarks/bench_diagnosis_yade.py): each regime's threshold, from the truth
files' noise-free figures against the references' mean."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from bench_diagnosis_yade import exceeds_three_tolerances  # noqa: E402


def _truth(peak=20e3, kx=100e3, kd=130e3, cracks=()):
    return {"noise_free": {"peak_load_N": peak, "stiffness_crosshead_N_per_mm": kx,
                           "stiffness_deflection_N_per_mm": kd},
            "cracks": [{"x_mm": x, "height_mm": h} for x, h in cracks]}


REFS = [_truth(peak=19e3), _truth(peak=21e3)]  # mean peak 20 kN


def test_peak_and_stiffness_thresholds_are_three_tolerances():
    # 3 × 5.7 % = 17.1 % of the peak; 3 × 5 % = 15 % of either stiffness
    assert exceeds_three_tolerances(_truth(peak=20e3 * (1 - 0.175)), REFS, 75.0, 105.0)[0]
    assert not exceeds_three_tolerances(_truth(peak=20e3 * (1 - 0.165)), REFS, 75.0, 105.0)[0]
    ok, why = exceeds_three_tolerances(_truth(kd=130e3 * 0.84), REFS, 75.0, 105.0)
    assert ok and "net stiffness" in why
    assert not exceeds_three_tolerances(_truth(kx=100e3 * 0.86), REFS, 75.0, 105.0)[0]


def test_a_crack_outside_the_middle_third_counts_beyond_three_position_tolerances():
    # outside |x| = 75 mm by more than 3 × 0.1 × 105 = 31.5 mm, at least 0.25 × 105 mm high
    assert exceeds_three_tolerances(_truth(cracks=[(-110.0, 30.0)]), REFS, 75.0, 105.0)[0]
    assert not exceeds_three_tolerances(_truth(cracks=[(-104.0, 30.0)]), REFS, 75.0, 105.0)[0]
    assert not exceeds_three_tolerances(_truth(cracks=[(120.0, 20.0)]), REFS, 75.0, 105.0)[0]

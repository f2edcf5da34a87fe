"""Regenerate data/calibration_default.json: the CPM parameters the DEM simulator of the diagnosis
uses when it is given no calibration file.

    python data/make_calibration_default.py            (about 1 to 2 minutes on 2 cores)

It runs the default pipeline's calibration (the ``calibration`` rule with config/config.yaml's
defaults: targets data/seed/material.yaml, uniform 10 mm spheres, the default prism and disc,
fixed platens, seeds 1 2 3, tol 0.02; :func:`dem.calibration.run_stage`) into a temporary stage
file and writes its parameters, targets, slopes and what they achieve on the seed-1 specimens,
with the settings that rebuild those specimens.  ``tests/test_calibration_default.py`` re-measures
them with today's code and fails when they no longer agree: then run this script again.
"""
import json
import pathlib
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from dem import calibration  # noqa: E402
from dem.experiments import material_tests  # noqa: E402

OUT = ROOT / "data" / "calibration_default.json"


def _default_settings() -> dict:
    """The calibration rule's settings under the default config: the schema's defaults for
    calibration (targets, seeds, tol, platens) and the packing's sphere radius; prism and disc
    (not set there) are the material tests' defaults."""
    import stageio

    schema = stageio.load_yaml(ROOT / "workflow" / "schemas" / "config.schema.yaml")["properties"]
    cal = {k: v["default"] for k, v in schema["calibration"]["properties"].items() if "default" in v}
    radius_mm = stageio.load_yaml(ROOT / "config" / "config.yaml")["packing"]["radius_mm"]
    return dict(targets=cal["targets"], diameter_mm=2.0 * float(radius_mm), seeds=list(cal["seeds"]),
                tol=float(cal["tol"]), platens=cal["platens"], prism_m=list(material_tests.PRISM),
                disc_m=list(material_tests.DISC), relax=True)


def main() -> int:
    s = _default_settings()
    with tempfile.TemporaryDirectory() as tmp:
        h5 = pathlib.Path(tmp) / "uniform.h5"
        calibration.run_stage(h5, ROOT / s["targets"], seeds=s["seeds"], sizes={"diameter_mm": s["diameter_mm"]},
                              tol=s["tol"], prism_dims=tuple(s["prism_m"]), disc_dims=tuple(s["disc_m"]),
                              platens=s["platens"])
        d = calibration.read_calibration(h5)
    out = {
        "_comment": ("CPM parameters (SI) of the uniform 10 mm packing from the default pipeline's calibration, "
                     "written by data/make_calibration_default.py (rerun it when "
                     "tests/test_calibration_default.py fails); used by dem.diagnosis.dem_simulator when no "
                     "calibration file is given. achieved: what the parameters reach in the virtual material "
                     "tests on the seed-1 specimens that 'specimens' rebuilds."),
        "cpm_params": d["params"].as_dict(), "targets": d["targets"].as_dict(), "slopes": d["slopes"],
        "achieved": d["achieved"], "rel_error": d["rel_error"], "converged": d["converged"],
        "specimens": {"seed": s["seeds"][0], **{k: s[k] for k in ("diameter_mm", "prism_m", "disc_m", "relax",
                                                                   "platens")}},
        "settings": s,
    }
    import stageio

    stageio.atomic_write_bytes(OUT, (json.dumps(out, indent=1, sort_keys=True) + "\n").encode())
    print(f"wrote {OUT.relative_to(ROOT)}: achieved {d['achieved']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

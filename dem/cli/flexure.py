"""``python -m dem flexure``: simulate a flexural test of a packed beam to failure."""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path


def register(sub) -> None:
    p = sub.add_parser(
        "flexure",
        help="four-point (ASTM C78 third-point) or centre-point flexural test of a packed beam",
        description="Simulate a flexural test to failure with the CPM law and report what a lab reads: "
        "peak load, modulus of rupture (ASTM C78 rules), net deflection (C1609 yoke), crack position "
        "and height, and whether the beam failed by a flexural crack.",
    )
    p.add_argument("--packing", required=True, help="packing stage file (python -m dem pack)")
    p.add_argument("--config", help="YAML with a 'flexure' mapping (FlexureConfig fields, mm) and/or a "
                   "'material' mapping (CpmParams fields, SI)")
    p.add_argument("--material", help="calibration stage file whose CPM parameters to use")
    p.add_argument("--out", required=True, help="flexure stage file to write (HDF5)")
    p.add_argument("--plots", metavar="PREFIX", help="write PREFIX_load.png and PREFIX_cracks.png")
    p.add_argument("--vtk", metavar="DIR", help="write a ParaView series (beam.pvd) into DIR")
    p.add_argument("--json", action="store_true", help="machine-readable summary")
    p.set_defaults(func=_run)


def _read_config(path):
    import stageio

    try:
        d = stageio.load_yaml(Path(path), where=f"--config {path}") or {}
    except stageio.YamlError as exc:
        msg = str(exc)
        raise ValueError(msg if msg.startswith("--config") else f"--config {msg}") from None
    if not isinstance(d, dict):
        raise ValueError(f"--config {path}: expected a mapping with 'flexure' and/or 'material'")
    bad = sorted(set(d) - {"flexure", "material"})
    if bad:
        raise ValueError(f"--config {path}: unknown top-level key(s) {', '.join(map(str, bad))} (allowed: flexure, material)")
    for sec in ("flexure", "material"):
        v = d.get(sec)
        if v is not None and not isinstance(v, dict):
            raise ValueError(f"--config {path}: '{sec}' must be a mapping of field names to values")
        for k, x in (v or {}).items():
            if isinstance(x, float) and not math.isfinite(x):
                raise ValueError(f"--config {path}: {sec}.{k}: {x} is not a finite number")
    return d.get("flexure") or {}, d.get("material") or {}


def _run(args) -> int:
    import stageio
    from dem.experiments import flexure

    try:
        load_png = f"{args.plots}_load.png" if args.plots else None
        crack_png = f"{args.plots}_cracks.png" if args.plots else None
        stageio.check_outputs({"--out": args.out, "--plots": load_png, "--plots (cracks)": crack_png, "--vtk": args.vtk},
                              {"--packing": args.packing, "--config": args.config, "--material": args.material},
                              directory=("--vtk",))
        fcfg, mat = _read_config(args.config) if args.config else ({}, {})
        with stageio.outputs_together():  # every output written, or none
            res = flexure.run_stage(
                args.packing, args.out, material=mat, config=fcfg, material_h5=args.material,
                load_png=load_png, crack_png=crack_png, vtk_dir=args.vtk)
    except (ValueError, stageio.StageFileError, OSError) as exc:
        print(f"error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    s = res.summary()
    if args.json:
        print(json.dumps(s, indent=2))
    else:
        print(f"peak load            {s['peak_load_N'] / 1e3:10.3f} kN")
        print(f"flexural strength R  {s['flexural_strength_MPa']:10.3f} MPa  ({s['strength_formula']})")
        print(f"deflection at peak   {s['deflection_at_peak_mm']:10.4f} mm (net, yoke)")
        cx = "none" if s["crack_x_mm"] is None else f"{s['crack_x_mm']:.1f} mm from mid-span, {s['crack_height_mm']:.0f} mm high"
        print(f"main crack           {cx}")
        print(f"failure              {s['failure_mode']}{'' if s['valid'] else '  (INVALID test: ' + '; '.join(s['validity_reasons']) + ')'}")
        print(f"steps / wall         {s['steps']} / {s['wall_s']:.1f} s")
        for why in s["reruns"]:
            print(f"rerun                {why}; run again with half the time step (dt_safety {s['dt_safety']:g} used)")
    return 0

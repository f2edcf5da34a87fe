"""``python -m dem material`` and ``python -m dem calibrate``: virtual material tests and the
calibration of the CPM micro-parameters.

Wiring (done by dem/__main__.py)::

    from dem.cli.material import register
    register(subparsers)          # adds "material" and "calibrate", sets func=handler

Exit status: 0 success, 2 bad input (one line on stderr naming the option; nothing written).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys

__all__ = ["register", "handler", "build_parser"]

MAT_DESCRIPTION = """Virtual material test on the beam's particle model: uniaxial compression or
tension of a prism (default 105 x 105 x 210 mm, like YADE's prism_cpm.py; --cylinder: 100 x 200 mm)
or Brazilian splitting of a 100 mm x 50 mm disc (ft,split = 2P/(pi D L), ASTM C496). Writes a
'material_test' HDF5 stage file (--out) with the stress-strain (load-displacement) curve."""

CAL_DESCRIPTION = """Calibrate the CPM micro-parameters (ktkn, young, eps0, sigma_t) to macroscopic
targets E, nu, fc, ft,split (a material YAML like data/seed/material.yaml) using the model's
scaling laws; the first seed calibrates, the others give the specimen-to-specimen scatter.
Writes a 'calibration' HDF5 stage file (--out) whose attribute cpm_params the beam stages read."""

_MAT_FIELDS = ("young", "ktkn", "tan_phi", "sigma_t", "eps0", "rel_ductility", "density", "interaction_radius")


class _Bad(Exception):
    """Bad command-line input: message names the option."""


def _common(p):
    s = p.add_argument_group("specimen")
    s.add_argument("--packing-size", type=float, default=10.0, metavar="D_MM",
                   help="uniform sphere diameter in mm (default 10, the beam's default model)")
    s.add_argument("--seed", type=int, default=1, help="packing seed (default 1)")
    m = p.add_argument_group("material (CPM parameters, SI; default YADE peer values)")
    for k in _MAT_FIELDS:
        m.add_argument(f"--{k.replace('_', '-')}", dest=k, type=float, default=None)
    p.add_argument("--threads", type=int, default=None, help="numba threads (default: numba's setting)")
    p.add_argument("--json", action="store_true", help="print a JSON summary instead of text")


def _add_material(sub):
    p = sub.add_parser("material", help="virtual compression / tension / splitting test",
                       description=MAT_DESCRIPTION)
    p.add_argument("test", choices=["compression", "tension", "split", "elastic"])
    p.add_argument("--out", required=True, help="output .h5 stage file")
    p.add_argument("--packing", default=None, help="use this packing stage file instead of packing anew")
    p.add_argument("--material-file", default=None, help="calibration stage file whose cpm_params to use")
    p.add_argument("--cylinder", action="store_true", help="compression/tension of a 100 x 200 mm cylinder")
    p.add_argument("--dims-mm", type=float, nargs="+", default=None,
                   help="specimen dimensions in mm: W B H (prism) or D H (cylinder, disc)")
    p.add_argument("--rate", type=float, default=None, help="strain rate [1/s] (default YADE's, scaled)")
    p.add_argument("--platens", choices=["free", "fixed"], default="free",
                   help="uniaxial platens: free (frictionless, YADE's default) or fixed (no lateral slip)")
    _common(p)
    p.set_defaults(func=handler, command="material")


def _add_calibrate(sub):
    p = sub.add_parser("calibrate", help="calibrate CPM parameters to E, nu, fc, ft,split",
                       description=CAL_DESCRIPTION)
    p.add_argument("--targets", required=True, help="material YAML (E_GPa, poisson, fc_MPa, ft_split_MPa)")
    p.add_argument("--out", required=True, help="output .h5 stage file")
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3],
                   help="packing seeds: the first calibrates, the rest give the scatter (default 1 2 3)")
    p.add_argument("--tol", type=float, default=0.02, help="relative tolerance on each target (default 0.02)")
    p.add_argument("--platens", choices=["fixed", "free"], default="fixed",
                   help="compression platens: fixed (no lateral slip, as steel bearing blocks on an uncapped "
                        "cylinder; default) or free (frictionless, YADE's UniaxialStrainer)")
    p.add_argument("--prism-mm", type=float, nargs=3, default=None, metavar=("W", "B", "H"),
                   help="compression prism (default 105 105 210)")
    p.add_argument("--disc-mm", type=float, nargs=2, default=None, metavar=("D", "L"),
                   help="splitting disc (default 100 50)")
    p.add_argument("--gradation", default=None, metavar="H5",
                   help="graded spheres: a gradation stage file (the combined sieve curve, python -m gradation "
                        "combine); specimens default to 3 x the top sphere size (ASTM C31/C192)")
    p.add_argument("--dmin-mm", type=float, default=4.75,
                   help="with --gradation: smallest resolved sphere, finer material is matrix (default 4.75)")
    p.add_argument("--transfer-from", default=None, metavar="H5",
                   help="carry this calibration's parameters over to these specimens (3 DEM runs per "
                        "correction) instead of the full search")
    _common(p)
    p.set_defaults(func=handler, command="calibrate")


def register(subparsers) -> None:
    """Add the ``material`` and ``calibrate`` subcommands to an argparse subparsers object."""
    _add_material(subparsers)
    _add_calibrate(subparsers)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m dem")
    register(p.add_subparsers(dest="command", required=True))
    return p


def _material(args) -> dict:
    from dem.model.cpm import CpmError, CpmParams

    d = {k: getattr(args, k) for k in _MAT_FIELDS if getattr(args, k, None) is not None}
    for k, v in d.items():
        if not math.isfinite(v):
            raise _Bad(f"--{k.replace('_', '-')}: must be a finite number, got {v!r}")
    try:
        CpmParams(**d)
    except CpmError as exc:
        raise _Bad(str(exc).replace("CpmParams.", "--").replace("_", "-")) from None
    return d


def _check_common(args):
    if not (math.isfinite(args.packing_size) and args.packing_size > 0):
        raise _Bad(f"--packing-size: must be a positive diameter in mm, got {args.packing_size!r}")
    if args.threads is not None and args.threads < 1:
        raise _Bad(f"--threads: must be >= 1, got {args.threads}")
    out = args.out
    if not out.endswith(".h5"):
        raise _Bad(f"--out: expected a .h5 file name, got {out!r}")
    parent = os.path.dirname(os.path.abspath(out))
    if os.path.exists(parent) and not os.path.isdir(parent):
        raise _Bad(f"--out: {parent} is not a folder")


def _run_material(args) -> dict:
    from dem.experiments import material_tests

    _check_common(args)
    mat = _material(args)
    if args.seed < 0:
        raise _Bad(f"--seed: must be >= 0, got {args.seed}")
    if args.rate is not None and not (math.isfinite(args.rate) and args.rate > 0):
        raise _Bad(f"--rate: must be a strain rate > 0 [1/s], got {args.rate!r}")
    for opt, path in (("--packing", args.packing), ("--material-file", args.material_file)):
        if path is not None and not os.path.isfile(path):
            raise _Bad(f"{opt}: no such file {path!r}")
    dims = None
    if args.dims_mm is not None:
        want = 2 if (args.test == "split" or args.cylinder) else 3
        if len(args.dims_mm) != want or not all(math.isfinite(v) and v > 0 for v in args.dims_mm):
            raise _Bad(f"--dims-mm: expected {want} positive sizes in mm for this specimen, got {args.dims_mm}")
        dims = tuple(v * 1e-3 for v in args.dims_mm)
        if min(dims) < args.packing_size * 1e-3 * 2:
            raise _Bad(f"--dims-mm: specimen {args.dims_mm} mm is smaller than two spheres of {args.packing_size} mm")
    kw = {}
    if args.test != "split":
        kw["platen_restraint"] = args.platens
    if args.rate is not None:
        kw["rate"] = args.rate
    if args.threads is not None:
        kw["threads"] = args.threads
    res = material_tests.run_stage(args.out, args.test, packing_h5=args.packing, sizes={"diameter_mm": args.packing_size},
                       seed=args.seed, material=mat, material_h5=args.material_file, dims=dims,
                       cylinder=args.cylinder, **kw)
    return res.summary()


def _run_calibrate(args) -> dict:
    from dem import calibration

    _check_common(args)
    base = _material(args)
    if not os.path.isfile(args.targets):
        raise _Bad(f"--targets: no such file {args.targets!r}")
    targets = calibration.targets_from_yaml(args.targets)  # CalibrationError names the file and field
    if any(s < 0 for s in args.seeds) or len(set(args.seeds)) != len(args.seeds):
        raise _Bad(f"--seeds: expected distinct non-negative seeds, got {args.seeds}")
    if not (0 < args.tol < 0.5):
        raise _Bad(f"--tol: must be in (0, 0.5), got {args.tol!r}")
    for opt, v in (("--prism-mm", args.prism_mm), ("--disc-mm", args.disc_mm)):
        if v is not None and not all(math.isfinite(x) and x > 2 * args.packing_size for x in v):
            raise _Bad(f"--{opt[2:]}: sizes must exceed two sphere diameters ({2 * args.packing_size} mm), got {v}")
    for opt, v in (("--gradation", args.gradation), ("--transfer-from", args.transfer_from)):
        if v is not None and not os.path.isfile(v):
            raise _Bad(f"{opt}: no such file {v!r}")
    if not (math.isfinite(args.dmin_mm) and args.dmin_mm > 0):
        raise _Bad(f"--dmin-mm: must be a positive size, got {args.dmin_mm!r}")
    sizes = {"dmin_mm": args.dmin_mm} if args.gradation else {"diameter_mm": args.packing_size}
    run_kw = {"threads": args.threads} if args.threads else {}
    log = None if args.json else (lambda r: print(f"  run {r['run']:2d} {r['test']:<11s} {r['steps']:6d} steps "
                                                  f"{r['wall_s']:6.1f} s", file=sys.stderr, flush=True))
    res = calibration.run_stage(args.out, args.targets, seeds=args.seeds, sizes=sizes, base=base,
                       gradation_h5=args.gradation, transfer_from=args.transfer_from,
                       tol=args.tol, prism_dims=tuple(x * 1e-3 for x in args.prism_mm) if args.prism_mm else None,
                       disc_dims=tuple(x * 1e-3 for x in args.disc_mm) if args.disc_mm else None,
                       run_kw=run_kw, log=log, platens=args.platens)
    sc = res["scatter"]
    return dict(cpm_params=res["params"].as_dict(), targets=targets.as_dict(), achieved=res["achieved"],
                rel_error=res["rel_error"], converged=res["converged"], runs=res["runs"],
                mode=res.get("mode", "search"), n_spheres=res.get("n_spheres"),
                runs_uncertainty=sc.get("runs", 0), wall_s=res["wall_s"], per_seed=sc.get("per_seed", []),
                param_rel_sd=sc.get("param_rel_sd"), macro_cv=sc.get("macro_cv"))


def _print_human(cmd, s):
    if cmd == "material":
        if s["test"] == "split":
            print(f"splitting: ft,split = {s['ft_split'] / 1e6:.3f} MPa (P = {s['peak_load'] / 1e3:.2f} kN, "
                  f"D = {s['diameter'] * 1e3:.0f} mm, L = {s['length'] * 1e3:.0f} mm), {s['n_spheres']} spheres, "
                  f"{s['steps']} steps, {s['wall_s']:.1f} s")
        elif s["test"] == "elastic":
            print(f"elastic: E = {s['E'] / 1e9:.2f} GPa, nu = {s['nu']:.3f} (to strain {s['strain_at_peak']:.3g}), "
                  f"{s['n_spheres']} spheres, {s['n_bonds']} bonds, {s['steps']} steps, {s['wall_s']:.1f} s")
        else:
            print(f"{s['test']}: E = {s['E'] / 1e9:.2f} GPa, nu = {s['nu']:.3f}, peak = {s['peak_stress'] / 1e6:.2f} MPa "
                  f"at strain {s['strain_at_peak']:.3g}, {s['n_spheres']} spheres, {s['n_bonds']} bonds, "
                  f"{s['steps']} steps, {s['wall_s']:.1f} s")
    else:
        print(f"calibration ({s.get('mode', 'search')}): {s['runs']} DEM runs (+{s['runs_uncertainty']} for the seed scatter), "
              f"converged={s['converged']}, {s['wall_s']:.0f} s")
        for k, unit, f in (("E", "GPa", 1e-9), ("nu", "", 1.0), ("fc", "MPa", 1e-6), ("ft_split", "MPa", 1e-6)):
            print(f"  {k:9s} target {s['targets'][k] * f:8.4g} {unit:3s} achieved {s['achieved'][k] * f:8.4g} "
                  f"({100 * s['rel_error'][k]:+.2f} %)")
        p = s["cpm_params"]
        print(f"  young {p['young'] / 1e9:.3f} GPa, ktkn {p['ktkn']:.4f}, eps0 {p['eps0']:.4g}, "
              f"sigma_t {p['sigma_t'] / 1e6:.3f} MPa, tan_phi {p['tan_phi']}, rel_ductility {p['rel_ductility']}")


def handler(args) -> int:
    """Run ``material`` or ``calibrate``; 0 on success, 2 on bad input (nothing written)."""
    from dem.calibration import CalibrationError
    from dem.experiments.material_tests import MaterialTestError

    try:
        s = _run_material(args) if args.command == "material" else _run_calibrate(args)
    except (_Bad, MaterialTestError, CalibrationError) as exc:
        print(f"python -m dem {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except ValueError as exc:  # packing / solver / stage-file input errors
        print(f"python -m dem {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:
        import stageio

        if isinstance(exc, stageio.StageFileError):
            print(f"python -m dem {args.command}: error: {exc}", file=sys.stderr)
            return 2
        raise
    if args.json:
        import stageio

        json.dump(stageio._jsonable(s), sys.stdout, sort_keys=True)
        print()
    else:
        _print_human(args.command, s)
    return 0


if __name__ == "__main__":  # pragma: no cover
    a = build_parser().parse_args()
    sys.exit(a.func(a))

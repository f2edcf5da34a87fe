"""``python -m dem pack``: pack the beam (or import a YADE packing) into a packing stage file.

Wiring (done by dem/__main__.py)::

    from dem.cli.pack import register
    register(subparsers)          # adds "pack", sets func=handler

Exit status: 0 success, 2 bad input (one line on stderr naming the option; nothing written).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys

__all__ = ["register", "handler", "build_parser"]

DESCRIPTION = """Dense random sphere packing of a box (default: the 535 x 105 x 105 mm beam).
Uniform spheres (--radius-mm) or graded from a gradation stage file (--gradation), or
imported from YADE's SpherePack.save text format (--from-yade). Writes an HDF5 packing
stage file (--out); --export-yade also writes YADE's format."""

JSON_KEYS = ("n_spheres", "solid_fraction", "max_overlap_rel", "mean_bonds_per_sphere", "n_bonds", "seconds",
             "ks_distance", "mass_fraction_resolved", "max_wall_penetration_rel", "n_removed",
             "target_solid_fraction", "d_min_m", "d_max_m")


class _Bad(Exception):
    """Bad command-line input: message names the option."""


def _add_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("container (mm); with --from-yade and none given: the spheres' bounding box")
    g.add_argument("--length-mm", type=float, default=None, help="box length along x (default 535)")
    g.add_argument("--width-mm", type=float, default=None, help="box width along y (default 105)")
    g.add_argument("--depth-mm", type=float, default=None, help="box depth along z (default 105)")
    s = p.add_argument_group("particle sizes (one of)")
    m = s.add_mutually_exclusive_group()
    m.add_argument("--radius-mm", type=float, help="uniform spheres of this radius (default 5, the paper's)")
    m.add_argument("--gradation", metavar="FILE.h5", help="gradation stage file (mass percent passing)")
    m.add_argument("--from-yade", metavar="FILE", help="import a YADE SpherePack.save file instead of packing")
    s.add_argument("--dmin-mm", type=float, default=4.75, help="cut-off diameter; finer is matrix (default 4.75)")
    s.add_argument("--scale", type=float, default=1.0, help="factor on the resolved diameters (default 1)")
    s.add_argument("--sampling", default="mass-log", choices=["mass-log", "mass-linear", "loguniform"],
                   help="diameter density inside each sieve interval (default mass-log)")
    o = p.add_argument_group("packing")
    o.add_argument("--solid-fraction", type=float, default=None,
                   help="target solid fraction (default 0.58 uniform, 0.63 graded)")
    o.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    o.add_argument("--out", required=True, metavar="FILE.h5", help="packing stage file to write")
    o.add_argument("--export-yade", metavar="FILE", help="also write the packing in YADE's text format")
    o.add_argument("--json", action="store_true", help="print the metrics as JSON")


def build_parser(parser: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    p = parser or argparse.ArgumentParser(prog="python -m dem pack", description=DESCRIPTION)
    _add_arguments(p)
    p.set_defaults(func=handler)
    return p


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``pack`` subcommand to an argparse subparsers object."""
    p = subparsers.add_parser("pack", help="dense sphere packing of the beam -> packing stage file",
                              description=DESCRIPTION)
    return build_parser(p)


def _positive(args, name, allow_none=True):
    v = getattr(args, name)
    if v is None and allow_none:
        return
    if v is None or not math.isfinite(v) or v <= 0:
        raise _Bad(f"--{name.replace('_', '-')}: must be a positive number, got {v}")


def _run(args):
    from dem.geometry import packing
    from dem.geometry import sizes
    from dem.geometry import yade_io

    for name in ("length_mm", "width_mm", "depth_mm", "radius_mm", "dmin_mm", "scale", "solid_fraction"):
        _positive(args, name)
    if args.seed is None or args.seed < 0:
        raise _Bad(f"--seed: must be a non-negative integer, got {args.seed}")
    if args.solid_fraction is not None and not args.solid_fraction < 0.9:
        raise _Bad(f"--solid-fraction: must be below 0.9, got {args.solid_fraction}")
    out = os.path.abspath(args.out)
    if args.export_yade and os.path.abspath(args.export_yade) == out:
        raise _Bad("--export-yade: must differ from --out")
    import stageio

    try:
        stageio.check_outputs({"--out": args.out, "--export-yade": args.export_yade},
                              {"--from-yade": args.from_yade, "--gradation": args.gradation})
    except stageio.OutputPathError as exc:
        raise _Bad(str(exc)) from None
    dims_given = any(getattr(args, k) is not None for k in ("length_mm", "width_mm", "depth_mm"))
    dims = [1e-3 * (getattr(args, k) if getattr(args, k) is not None else d)
            for k, d in (("length_mm", 535.0), ("width_mm", 105.0), ("depth_mm", 105.0))]
    box = packing.Box(*dims)
    inputs = []
    if args.from_yade:
        if not os.path.exists(args.from_yade):
            raise _Bad(f"--from-yade: no such file {args.from_yade}")
        try:
            p = yade_io.packing_from_yade(args.from_yade, box if dims_given else None)
        except yade_io.YadeFormatError as exc:
            raise _Bad(f"--from-yade: {exc}") from None
        inputs = [args.from_yade]
    else:
        if args.gradation:
            if not os.path.exists(args.gradation):
                raise _Bad(f"--gradation: no such file {args.gradation}")
            try:
                spec = sizes.graded_from_gradation_file(args.gradation, dmin_mm=args.dmin_mm, scale=args.scale,
                                                     sampling=args.sampling)
            except sizes.SizeSpecError as exc:
                opt = {"dmin_mm": "--dmin-mm", "scale": "--scale", "sampling": "--sampling"}.get(exc.field,
                                                                                                   "--gradation")
                raise _Bad(f"{opt}: {exc}") from None
            except Exception as exc:  # unreadable / wrong stage file
                raise _Bad(f"--gradation: {exc}") from None
            inputs = [args.gradation]
        else:
            r = 5.0 if args.radius_mm is None else args.radius_mm
            spec = sizes.UniformSizes(2e-3 * r)
            if spec.d_max > box.min_extent:
                raise _Bad(f"--radius-mm: {r:g} mm spheres (diameter {2 * r:g} mm) do not fit in the "
                           f"{min(dims) * 1e3:g} mm box dimension")
        if spec.d_max > box.min_extent:
            raise _Bad(f"--gradation: the largest resolved diameter {spec.d_max * 1e3:g} mm exceeds the "
                       f"smallest box dimension {box.min_extent * 1e3:g} mm")
        try:
            p = packing.pack(box, spec, args.seed, solid_fraction=args.solid_fraction)
        except packing.PackingError as exc:
            msg = str(exc)
            if "max_spheres" in msg:
                graded = isinstance(spec, sizes.GradedSizes)
                opt = "--dmin-mm" if graded else "--radius-mm"
                if not graded:
                    msg = msg.replace("raise the cut-off diameter or the scale", "give larger spheres")
            else:
                opt = "--seed" if msg.startswith("seed") else "--solid-fraction"
            raise _Bad(f"{opt}: {msg}") from None
        if isinstance(spec, sizes.GradedSizes):
            p.params["gradation_file"] = args.gradation
    with stageio.outputs_together():  # both outputs written, or none
        packing.write_packing(out, p, inputs=inputs)
        if args.export_yade:
            yade_io.export_yade(args.export_yade, p)
    return p


def handler(args) -> int:
    """Run ``pack`` for parsed arguments; returns the exit status."""
    try:
        p = _run(args)
    except _Bad as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    m = p.metrics
    if args.json:
        d = {k: m[k] for k in JSON_KEYS if k in m}
        d["out"] = args.out
        d["shape"] = p.shape.to_dict()
        d["seed"] = p.seed
        print(json.dumps(d, sort_keys=True))
    else:
        sh = p.shape
        dims = " x ".join(f"{v * 1e3:g}" for v in (sh.length, sh.width, sh.depth)) if sh.kind == "box" else str(sh.to_dict())
        print(f"packing: {m['n_spheres']} spheres in {dims} mm, solid fraction {m['solid_fraction']:.4f}")
        print(f"  max overlap {m['max_overlap_rel']:.2e} of the smaller radius; "
              f"{m['mean_bonds_per_sphere']:.2f} CPM bonds per sphere (1.5 (r1+r2)); {m.get('seconds', 0):.1f} s")
        if "ks_distance" in m:
            print(f"  size distribution KS distance {m['ks_distance']:.4f}; mass fraction resolved "
                  f"{m['mass_fraction_resolved']:.3f}; diameters {m['d_min_m'] * 1e3:.2f}-{m['d_max_m'] * 1e3:.2f} mm")
        ss = p.params.get("size_summary")
        if ss:
            print(f"  target solid fraction {ss['solid_fraction']:.3f} implies {ss['expected_count']:.0f} spheres "
                  f"(mean volume {ss['mean_particle_volume_m3'] * 1e9:.1f} mm3)")
        if m.get("n_removed"):
            print(f"  {m['n_removed']} spheres removed to reach the overlap bound (target was above jamming)")
        print(f"  wrote {args.out}" + (f" and {args.export_yade}" if args.export_yade else ""))
    return 0


def main(argv=None) -> int:  # standalone use: python -m dem.cli.pack ...
    args = build_parser().parse_args(argv)
    return handler(args)


if __name__ == "__main__":
    raise SystemExit(main())

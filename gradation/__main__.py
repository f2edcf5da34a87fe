"""Command line: ``python -m gradation analyze|combine ...`` (see --help)."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import stageio

from . import stage
from .report import format_text
from .sieve import FM_MISSING_MODES, GradationInputError
from .standards import C33_COARSE


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m gradation",
        description="ASTM C136 sieve analysis: percent retained/passing, 0.3 %% mass check, "
                    "fineness modulus, maximum and nominal maximum size (C125), ASTM C33 and "
                    "IS 383 limits; combined gradation of a mix.")
    sub = p.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("analyze", help="analyse one sieve table (CSV: sieve_mm,retained_g; last row pan)",
                       description="Analyse FILE.csv (columns sieve_mm,retained_g; last row 'pan'); "
                                   "metadata from FILE.yaml beside it when present.")
    a.add_argument("csv", metavar="FILE.csv")
    a.add_argument("--original-mass-g", type=float, metavar="M",
                   help="original dry sample mass, g (overrides the metadata's original_mass_g)")
    a.add_argument("--accept-mass-loss", action="store_true",
                   help="report a mass difference above 0.3 %% (ASTM C136 §8.7) instead of refusing")
    a.add_argument("--fm-missing", choices=FM_MISSING_MODES + ("as-next-coarser", "as-next-finer"),
                   metavar="MODE", help="count FM sieves missing from the table: "
                   + ", ".join(FM_MISSING_MODES) + " (default: refuse the FM)")
    a.add_argument("--c33", metavar="SPEC", help="ASTM C33 grading to check: 'fine' or a size number ("
                   + ", ".join(C33_COARSE) + ")")
    a.add_argument("--kind", choices=("fine", "coarse"), help="aggregate kind (default: metadata or inferred)")
    a.add_argument("--basis", choices=("auto", "original", "sieved"),
                   help="mass the percentages refer to (default auto: original dry mass if known, C136 §9.1)")
    a.add_argument("--crushed", action="store_true", default=None,
                   help="crushed-stone sand (IS 383 150 µm limit 20 %%)")
    a.add_argument("--json", action="store_true", help="print the JSON summary instead of the table")
    a.add_argument("--plot", metavar="PNG", help="write the gradation curve to PNG")
    a.add_argument("--out", metavar="H5", help="write the gradation stage file (HDF5)")
    c = sub.add_parser("combine", help="combined gradation of a mix from gradation stage files",
                       description="Combine gradation stage files (from 'analyze --out') in mix "
                                   "proportions given in kg per m³ of concrete.")
    c.add_argument("h5", nargs="+", metavar="A.h5")
    c.add_argument("--mass-kg-m3", type=float, nargs="+", required=True, metavar="M",
                   help="aggregate content of each file, kg/m³ (same order)")
    c.add_argument("--name", default="combined")
    c.add_argument("--out", metavar="H5", help="write the combined stage file (HDF5)")
    c.add_argument("--plot", metavar="PNG", help="write the combined curve to PNG")
    c.add_argument("--json", action="store_true", help="print the JSON summary instead of the table")
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)

    try:
        if args.cmd == "analyze":
            stageio.check_outputs({"--out": args.out, "--plot": args.plot},
                                  {"FILE.csv": args.csv, "its metadata": Path(args.csv).with_suffix(".yaml")})
        else:
            stageio.check_outputs({"--out": args.out, "--plot": args.plot},
                                  {f"input {i + 1}": p for i, p in enumerate(args.h5)})
        with stageio.outputs_together():
            res = _run(args)
    except (GradationInputError, stageio.StageFileError, ValueError, OSError) as exc:
        msg = " ".join(str(exc).split())
        print(f"error: {msg}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(res.summary(), indent=2))
    else:
        print(format_text(res))
    return 0


def _run(args):
    """The command's work; every output is written through stageio (renamed together at the end)."""
    if args.cmd == "analyze":
        params = {k: v for k, v in dict(original_mass_g=args.original_mass_g,
                                        fm_missing=args.fm_missing, c33=args.c33,
                                        kind=args.kind, basis=args.basis,
                                        crushed=args.crushed).items() if v is not None}
        params["accept_mass_loss"] = args.accept_mass_loss
        return stage.run_stage(args.csv, args.out, plot_png=args.plot, **params)
    return stage.run_combined_stage(args.h5, args.mass_kg_m3, args.out, plot_png=args.plot, name=args.name)


if __name__ == "__main__":
    sys.exit(main())

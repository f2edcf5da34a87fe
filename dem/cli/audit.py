"""``python -m dem audit``: check the experimental records before they are used."""
from __future__ import annotations

import sys


def register(sub) -> None:
    p = sub.add_parser(
        "audit",
        help="audit the seed's experimental tables (recomputed strengths, averages, mix, dimensions)",
        description="Recompute every reported value of the experimental records (flexural strength from "
        "load and dimensions, averages, mix mass and volume, specimen size rules) and list each "
        "inconsistency with the numbers on both sides.",
    )
    p.add_argument("data_dir", nargs="?", default="data/seed", help="folder with mix.csv, flexure_tests.csv/.yaml, material.yaml")
    p.add_argument("--coarse-csv", help="coarse-aggregate sieve table (nominal max size for the 3x rule)")
    p.add_argument("--out", help="write the findings as an 'audit' stage file (HDF5)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=_run)


def _run(args) -> int:
    from dem.lab import audit

    try:
        if args.out:
            findings = audit.write_audit_stage(args.data_dir, args.out, coarse_csv=args.coarse_csv)
        else:
            findings = audit.audit_seed(args.data_dir, coarse_csv=args.coarse_csv)
    except (ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(audit.findings_to_json(findings) if args.json else audit.render_findings_markdown(findings))
    return 0

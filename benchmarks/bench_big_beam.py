"""A 40,000-sphere beam to failure: the speed issue's "≤ 60 s on 2 cores" figure.

The beam of the issue: ``python -m dem pack --length-mm 535 --width-mm 105 --depth-mm 105
--radius-mm 2.75`` (39,271 spheres, 265,809 bonds, seed 1), then ``python -m dem flexure`` with the
default four-point set-up (rollers, ASTM C78 span) to failure.  Both commands run as
subprocesses, as a user would run them; the packing is kept in ``--workdir`` and reused.  Prints
the flexure's stepping time (its ``wall_s``: set-up and file writing excluded), the command's
whole wall time, steps, bond-steps per second, the peak and failure mode, and the ratio to the
60 s target.

Run:  python benchmarks/bench_big_beam.py [--threads 2] [--workdir results/benchmarks/big_beam] [--json]
"""
import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

TARGET_S = 60.0
PACK = ["--length-mm", "535", "--width-mm", "105", "--depth-mm", "105", "--radius-mm", "2.75", "--seed", "1"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--workdir", default="results/benchmarks/big_beam")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    wd = Path(a.workdir)
    wd.mkdir(parents=True, exist_ok=True)
    pack = wd / "pack_r2.75mm_seed1.h5"
    env = dict(os.environ, NUMBA_NUM_THREADS=str(a.threads))
    if not pack.is_file():
        subprocess.run([sys.executable, "-m", "dem", "pack", *PACK, "--out", str(pack), "--json"], check=True,
                       env=env, stdout=subprocess.DEVNULL)
    cfg = wd / "flexure.yaml"
    cfg.write_text(f"flexure:\n  threads: {a.threads}\n")
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "dem", "flexure", "--packing", str(pack), "--config", str(cfg),
                           "--out", str(wd / "flexure.h5"), "--json"], check=True, env=env,
                          capture_output=True, text=True)
    command_s = time.perf_counter() - t0
    s = json.loads(proc.stdout)
    out = dict(threads=a.threads, n_spheres=s["n_spheres"], n_bonds=s["n_bonds"], steps=s["steps"],
               stepping_s=s["wall_s"], command_s=command_s,
               bond_steps_per_s=s["n_bonds"] * s["steps"] / s["wall_s"], peak_load_N=s["peak_load_N"],
               failure_mode=s["failure_mode"], valid=s["valid"], target_s=TARGET_S,
               ratio_to_target=s["wall_s"] / TARGET_S)
    if a.json:
        print(json.dumps(out, indent=1))
    else:
        print(f"{out['n_spheres']:,} spheres, {out['n_bonds']:,} bonds, {out['threads']} threads: {out['steps']:,} steps "
              f"in {out['stepping_s']:.1f} s stepping ({out['command_s']:.1f} s the whole command), "
              f"{out['bond_steps_per_s'] / 1e6:.1f} M bond-steps/s; peak {out['peak_load_N']:.1f} N, "
              f"{out['failure_mode']}, valid {out['valid']}; {out['ratio_to_target']:.2f} × the {TARGET_S:.0f} s target")
    return 0


if __name__ == "__main__":
    sys.exit(main())

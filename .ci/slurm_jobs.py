#!/usr/bin/env python3
"""Check a workflow run on SLURM against slurm's own job records (used by .ci/slurm-smoke).

    python .ci/slurm_jobs.py JOBCOMP_TXT WORKDIR PROFILE_YAML SNAKEMAKE_LOG

JOBCOMP_TXT is slurm's job completion file (jobcomp/filetxt: one line per finished job);
WORKDIR the run's working directory (the plugin keeps one log per job under
.snakemake/slurm_logs/rule_NAME/[WILDCARDS/]JOBID.log, the header of which gives the job's
threads and resources); PROFILE_YAML the slurm profile; SNAKEMAKE_LOG the run's output.

Each job must have completed, with exactly its threads as CPUs (ProcCnt) and its mem_mb as
memory (Tres mem=), and those must be the profile's for the rules that the profile names.
The job ids snakemake reports submitting, the jobs the plugin logged and the jobs slurm ran
must be the same set.  The jobs snakemake ran on the host itself ("localrule NAME:") must be of
rules that workflow/resources.yaml (beside the profiles' folder) marks ``local: true``, and every
other rule's jobs must have gone to SLURM.  Prints one line per job; exits 1 on any mismatch.
"""
import re
import sys
from pathlib import Path

import yaml


def mem_mb_of(tres_mem: str) -> int:
    unit = tres_mem[-1]
    if unit in "KMGT":
        return int(round(float(tres_mem[:-1]) * {"K": 1 / 1024, "M": 1, "G": 1024, "T": 1024 ** 2}[unit]))
    return int(tres_mem)


def main(jobcomp: str, wd: str, profile: str, log: str) -> int:
    prof = yaml.safe_load(Path(profile).read_text())
    set_threads = prof.get("set-threads", {})
    set_res = prof.get("set-resources", {})
    records = {}
    for line in Path(jobcomp).read_text().splitlines():
        f = dict(kv.split("=", 1) for kv in line.split() if "=" in kv)
        if "JobId" in f:
            records[f["JobId"]] = f
    logs = Path(wd, ".snakemake", "slurm_logs")
    jobs = {}
    for p in logs.rglob("*.log"):
        text = p.read_text(errors="replace")
        threads = re.search(r"^\s+threads: (\d+)$", text, re.M)
        mem = re.search(r"^\s+resources: .*\bmem_mb=(\d+)", text, re.M)
        jobs[p.stem] = dict(rule=p.relative_to(logs).parts[0][len("rule_"):],
                            threads=int(threads.group(1)) if threads else 1,
                            mem_mb=int(mem.group(1)) if mem else None)
    # "Job 3 has been submitted with SLURM jobid 7 (log: ...)."
    log_text = Path(log).read_text()
    submitted = set(re.findall(r"has been submitted with SLURM jobid (\d+)", log_text))
    table = yaml.safe_load((Path(profile).resolve().parents[2] / "resources.yaml").read_text())
    local_ok = {n for n, row in table.items() if row.get("local")} | {"all"}
    on_host = re.findall(r"^local(?:rule|checkpoint) (\w+):$", log_text, re.M)
    bad = [f"rule {r} ran on the host, but resources.yaml does not mark it local"
           for r in sorted(set(on_host) - local_ok)]
    bad += [f"rule {j['rule']} (local: true) went to SLURM" for j in jobs.values() if j["rule"] in local_ok]
    for jid, j in sorted(jobs.items(), key=lambda kv: int(kv[0])):
        rule, r = j["rule"], records.get(jid)
        if r is None:
            bad.append(f"job {jid} ({rule}): no completion record")
            continue
        tres = dict(kv.split("=", 1) for kv in r.get("Tres", "").split(",") if "=" in kv)
        mem_mb = mem_mb_of(tres.get("mem", "0M"))
        why = []
        if r.get("JobState") != "COMPLETED":
            why.append(r.get("JobState", "no state"))
        if int(r.get("ProcCnt", -1)) != j["threads"]:
            why.append(f"{r.get('ProcCnt')} CPUs for {j['threads']} threads")
        if mem_mb != j["mem_mb"]:
            why.append(f"{mem_mb} MB for mem_mb={j['mem_mb']}")
        if rule in set_threads and set_threads[rule] != j["threads"]:
            why.append(f"threads {j['threads']}, the profile says {set_threads[rule]}")
        pm = set_res.get(rule, {}).get("mem_mb")
        if pm is not None and pm != j["mem_mb"]:
            why.append(f"mem_mb {j['mem_mb']}, the profile says {pm}")
        print(f"slurm job {jid:>3} {rule:<20} {r.get('JobState', '?'):<10} {r.get('ProcCnt')} CPUs, {mem_mb} MB"
              + (f"  <-- {'; '.join(why)}" if why else ""))
        if why:
            bad.append(f"job {jid} ({rule}): {'; '.join(why)}")
    if not jobs:
        bad.append(f"no job logs under {logs}")
    if submitted != set(jobs):
        bad.append(f"snakemake's submitted job ids {sorted(submitted, key=int)} "
                   f"!= the plugin's job logs {sorted(jobs, key=int)}")
    extra = sorted(set(records) - set(jobs), key=int)
    if extra:
        bad.append(f"slurm ran jobs that the workflow did not submit: {extra}")
    for b in bad:
        print("BAD", b)
    multi = sum(j["threads"] > 1 for j in jobs.values())
    print(f"{len(jobs)} jobs checked against slurm's records ({multi} multi-threaded), "
          f"{sum(r != 'all' for r in on_host)} light jobs on the host (local rules): "
          + ("MISMATCH" if bad else "each completed, with its rule's CPUs and memory"))
    return 1 if bad else 0


if __name__ == "__main__":
    if len(sys.argv) != 5:
        sys.exit(__doc__.strip().splitlines()[2].strip())
    sys.exit(main(*sys.argv[1:]))

# Audit of the experimental records (seed Tables 1-2, material data) before they are used.

SEED_DIR = repo_path(config.get("seed_dir", "data/seed"))


def audit_outputs():
    return [f"{RESULTS}/audit/seed.h5", f"{RESULTS}/audit/seed.md"]


rule audit:
    input:
        tables=[os.path.join(SEED_DIR, f) for f in ("mix.csv", "flexure_tests.csv", "flexure_tests.yaml", "material.yaml")],
        coarse=repo_path(config["aggregates"]["coarse"]),
        code=code_inputs("run_audit.py"),
    output:
        h5=f"{RESULTS}/audit/seed.h5",
        md=report(f"{RESULTS}/audit/seed.md", caption="../report/audit.rst", category="Audit"),
    threads: threads_of("audit")
    resources:
        **resources_of("audit"),
    benchmark:
        benchmark_of('audit'),
    log:
        f"{RESULTS}/logs/audit.log",
    conda:
        "../envs/concrete-dem.yaml"
    script:
        "../scripts/run_audit.py"

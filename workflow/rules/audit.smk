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
    log:
        f"{RESULTS}/logs/audit.log",
    script:
        "../scripts/run_audit.py"

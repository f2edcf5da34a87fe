# The run's self-contained HTML report (also usable through `snakemake --report`).


def report_inputs():
    return dict(
        gradation=expand(f"{RESULTS}/gradation/{{agg}}.h5", agg=AGGREGATES + ["combined"]),
        packing=packing_outputs(),
        flexure=[p for p in flexure_outputs() if p.endswith(".h5")],
        audit=f"{RESULTS}/audit/seed.h5",
        calibration=calibration_outputs(),
        predictions=prediction_outputs(),
        fitted=fitted_outputs(),
        experiments=os.path.join(SEED_DIR, "flexure_tests.csv"),
        mix_sweep=[p for p in mix_outputs() if p.endswith((".h5", ".png"))],
        record_predictions=predict_outputs(),
    )


rule report:
    input:
        unpack(lambda w: report_inputs()),
        figures=lambda w: [p for p in gradation_outputs() + flexure_outputs() if p.endswith(".png")],
        code=code_inputs("run_report.py"),
    output:
        html=report(f"{RESULTS}/report/report.html", caption="../report/report.rst", category="Report"),
    params:
        config=config,
    log:
        f"{RESULTS}/logs/report.log",
    script:
        "../scripts/run_report.py"

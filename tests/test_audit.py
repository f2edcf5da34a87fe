"""dem.lab.audit finds each known inconsistency of the seed's tables, with hand-computed numbers,
and stays quiet on a consistent synthetic table."""
import json
from pathlib import Path

import pandas as pd
import pytest

from dem.lab import audit

SEED = str(Path(__file__).resolve().parents[1] / "data" / "seed")


def _by_item(findings, text):
    hits = [f for f in findings if text in f.item]
    assert hits, f"no finding with {text!r} in {[f.item for f in findings]}"
    return hits


@pytest.fixture(scope="module")
def seed_findings():
    return audit.audit_seed(SEED)


def test_modulus_of_rupture_by_hand():
    # ASTM C78: R = P L / (b d^2)
    assert audit.modulus_of_rupture_MPa(14800, 450, 100, 105) == pytest.approx(14800 * 450 / (100 * 105**2))
    assert audit.modulus_of_rupture_MPa(14800, 450, 100, 105) == pytest.approx(6.0408, abs=1e-4)


def test_recomputed_flexural_strengths(seed_findings):
    (l1,) = _by_item(seed_findings, "flexural strength L1")[:1]
    assert l1.severity == "info" and l1.recomputed == pytest.approx(14660 * 450 / (105 * 105**2))  # 5.699
    (l2,) = [f for f in seed_findings if f.item == "flexural strength L2"]
    assert l2.severity == "error"
    assert l2.reported == 7.12 and l2.recomputed == pytest.approx(6.0408, abs=1e-4)
    assert l2.rel_diff == pytest.approx(7.12 / 6.0408 - 1, abs=1e-4)
    assert "14800" in l2.note and "6.041" in l2.note


def test_reported_averages(seed_findings):
    (exp,) = [f for f in seed_findings if f.item == "average experimental flexural strength"]
    assert exp.severity == "error" and exp.reported == 6.75 and exp.recomputed == pytest.approx((5.70 + 7.12) / 2)
    (dem,) = [f for f in seed_findings if f.item == "average DEM flexural strength"]
    assert dem.severity == "info" and dem.recomputed == pytest.approx(5.895)  # 5.89 is its rounding
    (rec,) = _by_item(seed_findings, "recomputed from loads")
    assert rec.recomputed == pytest.approx((14660 * 450 / 105**3 + 14800 * 450 / (100 * 105**2)) / 2)  # 5.870
    assert rec.severity == "error"


def test_difference_claim_not_reproduced(seed_findings):
    (f,) = _by_item(seed_findings, "difference claim")
    assert f.reported == 2.13 and f.severity == "error"
    # |6.75 - 5.89| / 6.75 = 12.74 % is among the readings listed
    assert "12.74 %" in f.note
    # the closest reading is beam L2 recomputed: |6.0408 - 6.11| / 6.0408 = 1.145 %
    assert f.recomputed == pytest.approx(abs(6.0408 - 6.11) / 6.0408 * 100, abs=2e-3)


def test_difference_claim_found_when_it_exists():
    df = pd.DataFrame({"code": ["A"], "height_mm": [100], "width_mm": [100], "span_mm": [300],
                       "load_N": [20000], "flexural_strength_MPa": [6.0], "dem_flexural_strength_MPa": [6.3]})
    (f,) = audit.audit_difference_claim(df, 5.0)  # |6.0 - 6.3| / 6.0 = 5.00 %
    assert f.severity == "info" and "reproduced by" in f.note


def test_mix_mass_sum_unit_weight_and_volume(seed_findings):
    (dens,) = _by_item(seed_findings, "mix mass sum vs stated density")
    assert dens.reported == 396 + 744 + 1707 + 181 == 3028 and dens.recomputed == 2500 and dens.severity == "error"
    uw = {f.item: f for f in _by_item(seed_findings, "mix mass sum vs unit weight")}
    # L1: 12.9 kg / (0.504 * 0.105 * 0.105 m3) = 2321.6 kg/m3
    assert uw["mix mass sum vs unit weight of L1"].recomputed == pytest.approx(12.9 / (0.504 * 0.105 * 0.105))
    assert uw["mix mass sum vs unit weight of L1"].recomputed == pytest.approx(2321.6, abs=0.1)
    assert all(f.severity == "error" for f in uw.values())
    (vol,) = _by_item(seed_findings, "mix absolute volume")
    assert vol.reported == pytest.approx(396 / 3150 + 744 / 2650 + 1707 / 2650 + 181 / 1000)  # 1.2316
    assert vol.severity == "error" and "ASSUMED" in vol.note
    (wc,) = _by_item(seed_findings, "water/cement")
    assert wc.recomputed == pytest.approx(181 / 396)


def test_dimensions_in_different_places(seed_findings):
    lengths = _by_item(seed_findings, "beam length")
    text = [f for f in lengths if "text" in f.item]
    assert {f.reported for f in text} == {785} and {f.recomputed for f in text} == {504, 505}
    assert all(f.severity == "error" for f in text)
    dem = [f for f in lengths if "DEM" in f.item]
    # 535 vs 504: +6.2 %, a modelling choice (overhang) rather than a contradiction -> warning
    assert {f.reported for f in dem} == {535} and all(f.severity == "warning" for f in dem)
    (w2,) = _by_item(seed_findings, "beam width L2")
    assert (w2.reported, w2.recomputed, w2.severity) == (105, 100, "error")
    (w1,) = _by_item(seed_findings, "beam width L1")
    assert w1.severity == "info"


def test_dem_load_capacity_and_particles(seed_findings):
    cap = _by_item(seed_findings, "vs DEM load capacity")
    # 8763.4 * 450 / (105 * 105^2) = 3.4066 MPa against 5.68 and 6.11
    assert all(f.recomputed == pytest.approx(8763.4 * 450 / 105**3) for f in cap)
    assert cap[0].recomputed == pytest.approx(3.4066, abs=1e-4)
    assert {f.reported for f in cap} == {5.68, 6.11} and all(f.severity == "error" for f in cap)
    (p,) = _by_item(seed_findings, "particle count")
    # 10000 * pi/6 * 10^3 mm3 / (105*105*535 mm3) = 5.23599e6 / 5.898375e6 = 0.8877
    assert p.reported == pytest.approx(0.8877, abs=1e-4) and p.severity == "error"


def _consistent_table():
    rows = []
    for code, b, d, L, P in (("A", 100, 100, 300, 20000), ("B", 150, 150, 450, 45000)):
        R = P * L / (b * d * d)
        rows.append({"code": code, "height_mm": d, "width_mm": b, "length_mm": L + 50, "span_mm": L, "load_N": P,
                     "mass_kg": 2350 * (L + 50) * b * d * 1e-9, "flexural_strength_MPa": round(R, 2),
                     "dem_flexural_strength_MPa": round(R * 1.02, 2)})
    return pd.DataFrame(rows)


def test_consistent_synthetic_table_has_no_errors():
    df = _consistent_table()
    averages = {c: round(df[c].mean(), 2) for c in ("flexural_strength_MPa", "dem_flexural_strength_MPa")}
    findings = audit.audit_flexure_table(df, averages)
    findings += audit.audit_dimensions(df, {"beam_section_mm_text": None})
    # proportioned mix: 350/3150 + 175/1000 + 700/2650 + 1138.81/2650 + 2 % air = 1.000 m3, mass 2363.8 kg
    mix = pd.DataFrame({"material": ["cement", "water", "fine", "coarse"], "kg_per_m3": [350, 175, 700, 1138.81],
                        "specific_gravity": [3.15, 1.0, 2.65, 2.65]})
    findings += audit.audit_mix(mix, df, stated_density_kg_m3=2360, air_percent=2.0)
    errors = [f for f in findings if f.severity == "error"]
    assert not errors, audit.render_findings_markdown(errors)
    assert [f for f in findings if f.item == "mix absolute volume"][0].severity == "info"


def test_render_and_json(seed_findings):
    md = audit.render_findings_markdown(seed_findings)
    assert md.splitlines()[0].startswith("| severity | item |")
    assert md.splitlines()[2].startswith("| error")  # errors first
    data = json.loads(audit.findings_to_json(seed_findings))
    assert len(data) == len(seed_findings)
    assert set(data[0]) == {"item", "reported", "recomputed", "unit", "rel_diff", "severity", "note", "source"}


def test_bad_inputs_name_the_problem(tmp_path):
    with pytest.raises(audit.AuditInputError, match="flexure_tests.csv: file not found"):
        audit.audit_seed(tmp_path)
    with pytest.raises(audit.AuditInputError, match="load_N"):
        audit.audit_flexure_table(pd.DataFrame({"code": ["A"], "height_mm": [1], "width_mm": [1], "span_mm": [1],
                                                "flexural_strength_MPa": [1]}))


def test_recomputed_table_and_stage_file(tmp_path):
    import stageio

    t = audit.recomputed_flexure_table(pd.read_csv(f"{SEED}/flexure_tests.csv"))
    assert list(t["flexural_strength_recomputed_MPa"].round(3)) == [5.699, 6.041]
    out = tmp_path / "audit.h5"
    findings = audit.write_audit_stage(SEED, out)
    with stageio.read_stage(out, stage="audit") as f:
        data = json.loads(f["findings_json"][()])
        assert len(data) == len(findings)
        assert f.attrs["n_error"] == sum(x.severity == "error" for x in findings) > 0
        assert "flexural_strength_recomputed_MPa" in f["flexure_table_csv"][()].decode()
    # the seed files plus the coarse sieve table (and its yaml) the specimen-size check read
    coarse = audit.default_coarse_csv(SEED)
    assert set(stageio.stage_attrs(out)["input_hashes"]) == (
        {f"{SEED}/{n}" for n in audit.SEED_FILES} | {str(coarse), str(coarse.with_suffix(".yaml"))})
    with pytest.raises(audit.AuditInputError):
        audit.write_audit_stage(tmp_path / "nothing", tmp_path / "x.h5")
    assert not (tmp_path / "x.h5").exists()


# --- specimen geometry: ASTM C31/C192 beam rules, C78 span rule ------------------------------------

def test_seed_beams_too_small_for_their_aggregate(seed_findings):
    # data/aggregates/coarse.csv: nothing on 37.5 mm, 2637.6 g of 15000 g = 17.58 % (> 5 %) on
    # 25 mm -> nominal maximum size 37.5 mm; 3 x 37.5 = 112.5 mm needed
    sec = {f.item: f for f in _by_item(seed_findings, "beam section vs aggregate size")}
    l1, l2 = sec["beam section vs aggregate size L1"], sec["beam section vs aggregate size L2"]
    assert (l1.reported, l1.recomputed, l1.severity) == (105, 112.5, "error")
    assert l1.rel_diff == pytest.approx(105 / 112.5 - 1)
    # L2 is 100 mm wide: the smaller dimension counts
    assert (l2.reported, l2.recomputed, l2.severity) == (100, 112.5, "error")
    assert "37.5" in l1.note and "coarse.csv" in l1.note


def test_seed_beam_lengths_and_span(seed_findings):
    lengths = {f.item: f for f in _by_item(seed_findings, "beam length vs depth")}
    # 3 x 105 + 50 = 365 mm <= 504, 505 mm
    assert {f.recomputed for f in lengths.values()} == {365}
    assert {f.reported for f in lengths.values()} == {504, 505} and all(f.severity == "info" for f in lengths.values())
    spans = _by_item(seed_findings, "span/depth")
    # 450 / 105 = 4.286, 42.9 % above 3 (C78: within 2 %)
    assert len(spans) == 2 and all(f.severity == "warning" for f in spans)
    assert spans[0].reported == pytest.approx(450 / 105) and spans[0].rel_diff == pytest.approx(450 / 315 - 1)
    assert "315" in spans[0].note


@pytest.mark.parametrize("span, warned", [(315.0, False), (321.3, False), (308.7, False),
                                          (321.5, True), (308.5, True), (450.0, True)])
def test_c78_span_within_two_percent(span, warned):
    # d = 105 mm: 3d = 315 mm, 2 % = 6.3 mm -> 308.7 ... 321.3 mm conform
    df = pd.DataFrame({"code": ["A"], "height_mm": [105.0], "width_mm": [105.0], "span_mm": [span]})
    found = [f for f in audit.audit_dimensions(df, {"beam_section_mm_text": None}) if f.item.startswith("span/depth")]
    assert bool(found) == warned


def test_specimen_geometry_given_nms_and_length_rule():
    df = pd.DataFrame({"code": ["A", "B"], "height_mm": [100.0, 150.0], "width_mm": [100.0, 150.0],
                       "length_mm": [349.0, 500.0]})
    f = {x.item: x for x in audit.audit_specimen_geometry(df, 25.0)}
    # 3 x 25 = 75 mm <= 100 and 150 mm
    assert f["beam section vs aggregate size A"].severity == "info"
    assert f["beam section vs aggregate size A"].recomputed == 75
    # A: 3 x 100 + 50 = 350 mm > 349 mm -> error; B: 3 x 150 + 50 = 500 mm = 500 mm -> info
    assert (f["beam length vs depth A"].recomputed, f["beam length vs depth A"].severity) == (350, "error")
    assert (f["beam length vs depth B"].recomputed, f["beam length vs depth B"].severity) == (500, "info")
    # NMS 37.5: 150 mm >= 112.5 (the standard beam), 100 mm < 112.5
    g = {x.item: x.severity for x in audit.audit_specimen_geometry(df, 37.5)}
    assert g["beam section vs aggregate size A"] == "error" and g["beam section vs aggregate size B"] == "info"


def test_specimen_geometry_reads_the_coarse_table(tmp_path):
    df = pd.DataFrame({"code": ["A"], "height_mm": [100.0], "width_mm": [100.0]})
    # 19 mm sieve holds 3 % (<= 5 %), 12.5 mm holds 40 % cumulative -> nominal maximum size 19 mm
    p = tmp_path / "c.csv"
    p.write_text("sieve_mm,retained_g\n25,0\n19,300\n12.5,3700\n9.5,3000\n4.75,2900\npan,100\n")
    assert audit.coarse_nominal_max_size_mm(p) == 19.0
    (f,) = audit.audit_specimen_geometry(df, coarse_csv=p)
    assert f.recomputed == 57.0 and f.severity == "info"  # 3 x 19 = 57 <= 100


def test_specimen_geometry_bad_inputs(tmp_path):
    df = pd.DataFrame({"code": ["A"], "height_mm": [100.0], "width_mm": [100.0]})
    with pytest.raises(audit.AuditInputError, match="nominal_max_size_mm or coarse_csv"):
        audit.audit_specimen_geometry(df)
    for bad in (0.0, -5.0, float("nan"), "abc"):
        with pytest.raises(audit.AuditInputError, match="positive"):
            audit.audit_specimen_geometry(df, bad)
    with pytest.raises(audit.AuditInputError, match="nothing.csv: file not found"):
        audit.audit_specimen_geometry(df, coarse_csv=tmp_path / "nothing.csv")
    with pytest.raises(audit.AuditInputError, match="width_mm"):
        audit.audit_specimen_geometry(pd.DataFrame({"code": ["A"], "height_mm": [1.0]}), 10.0)
    # the top sieve retains 60 %: no nominal maximum size
    p = tmp_path / "c.csv"
    p.write_text("sieve_mm,retained_g\n25,600\n19,400\npan,0\n")
    with pytest.raises(audit.AuditInputError, match="no nominal maximum size"):
        audit.coarse_nominal_max_size_mm(p)


def test_audit_seed_without_coarse_table_says_not_checked(tmp_path):
    import shutil

    d = tmp_path / "seed"
    d.mkdir()
    for n in audit.SEED_FILES:
        shutil.copy(f"{SEED}/{n}", d / n)
    (f,) = _by_item(audit.audit_seed(d), "beam section vs aggregate size")
    assert f.severity == "warning" and f.note.startswith("not checked")
    # an explicit nominal maximum size needs no table: 3 x 30 = 90 <= 100, 105 mm
    sec = _by_item(audit.audit_seed(d, nominal_max_size_mm=30.0), "beam section vs aggregate size")
    assert len(sec) == 2 and all(x.severity == "info" and x.recomputed == 90 for x in sec)
    with pytest.raises(audit.AuditInputError, match="file not found"):
        audit.audit_seed(d, coarse_csv=d / "missing.csv")

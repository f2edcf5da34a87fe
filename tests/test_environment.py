"""The declared environment (workflow/envs/concrete-dem.yaml, for `snakemake --use-conda`) lists
what pyproject.toml lists, and every rule with a script runs in it."""
import re
import tomllib
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
ENV = REPO / "workflow" / "envs" / "concrete-dem.yaml"


def _split(req: str) -> tuple[str, str]:
    """(normalised name, version spec without spaces) of a requirement such as 'numpy>=1.26'."""
    m = re.match(r"\s*([A-Za-z0-9_.\-]+)\s*(.*)$", req)
    return m.group(1).lower().replace("_", "-"), m.group(2).replace(" ", "")


def _differences(pyproject: dict, env: dict) -> list[str]:
    want = dict(_split(r) for r in pyproject["project"]["dependencies"])
    want["python"] = pyproject["project"]["requires-python"].replace(" ", "")
    got = dict(_split(d) for d in env["dependencies"] if isinstance(d, str))
    out = [f"{n}: in pyproject ({want[n]}), not in the environment" for n in sorted(set(want) - set(got))]
    out += [f"{n}: in the environment ({got[n]}), not in pyproject" for n in sorted(set(got) - set(want))]
    out += [f"{n}: pyproject {want[n]!r}, environment {got[n]!r}" for n in sorted(set(want) & set(got))
            if want[n] != got[n]]
    return out


def test_environment_lists_what_pyproject_lists():
    pyproject = tomllib.loads((REPO / "pyproject.toml").read_text())
    env = yaml.safe_load(ENV.read_text())
    assert "conda-forge" in env["channels"]
    assert _differences(pyproject, env) == []
    # the comparison does fail: a dependency dropped, another bound
    dropped = {**env, "dependencies": [d for d in env["dependencies"] if not d.startswith("numba")]}
    assert _differences(pyproject, dropped) == ["numba: in pyproject (>=0.59), not in the environment"]
    other = {**env, "dependencies": [("h5py>=3.0" if d.startswith("h5py") else d) for d in env["dependencies"]]}
    assert _differences(pyproject, other) == ["h5py: pyproject '>=3.9', environment '>=3.0'"]


def test_every_rule_with_a_script_declares_the_environment():
    for smk in sorted((REPO / "workflow" / "rules").glob("*.smk")):
        text = smk.read_text()
        blocks = re.split(r"\n(?=(?:rule|checkpoint) \w+:)", text)
        for b in blocks:
            m = re.match(r"(?:rule|checkpoint) (\w+):", b)
            if m and "\n    script:" in b:
                assert '\n    conda:\n        "../envs/concrete-dem.yaml"' in b, (smk.name, m.group(1))

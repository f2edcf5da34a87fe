"""The package's layers: a module may import only from its own layer or the layers below it.

Each subpackage of ``dem`` is one layer (its ``__init__`` docstring says what it holds and what it
may import).  The ranks below are the README's layout map; this test reads every module's imports
(top-level and inside functions) with :mod:`ast` and fails on an import of a higher layer, of a
sibling layer of the same rank, on a private name taken from another layer (the kernels excepted:
they are private to the package by design, and the model calls them), and on an import cycle.
"""
from __future__ import annotations

import ast
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1] / "dem"

#: layer -> rank; a module may import layers of a lower rank, and its own layer
RANKS = {"kernels": 0, "model": 1, "io": 1, "geometry": 2, "experiments": 3, "lab": 4, "calibration": 5,
         "mix": 6, "diagnosis": 7, "report": 8, "cli": 9}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(path: Path):
    """(imported module, imported names, line) of every import in ``path``, relative ones resolved."""
    tree = ast.parse(path.read_text(), filename=str(path))
    me = _module_name(path)
    pkg = me if path.name == "__init__.py" else me.rsplit(".", 1)[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, (), node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            yield mod, tuple(a.name for a in node.names), node.lineno


def _layer(module: str) -> str | None:
    parts = module.split(".")
    if parts[0] != "dem":
        return None
    return parts[1] if len(parts) > 1 and parts[1] in RANKS else "dem"


MODULES = sorted(ROOT.rglob("*.py"))


def test_every_module_is_in_a_layer():
    loose = [p.name for p in ROOT.glob("*.py") if p.name not in ("__init__.py", "__main__.py")]
    assert loose == [], f"modules outside the layers: {loose}"
    assert {p.name for p in ROOT.iterdir() if p.is_dir() and (p / "__init__.py").exists()} == set(RANKS)
    for layer in RANKS:
        doc = ast.get_docstring(ast.parse((ROOT / layer / "__init__.py").read_text()))
        assert doc and "May import" in doc, f"dem/{layer}/__init__.py: no docstring saying what it may import"


def _violations():
    out = []
    for path in MODULES:
        me = _module_name(path)
        mine = _layer(me)
        if mine == "dem":
            continue  # dem/__init__.py, dem/__main__.py: the top
        for mod, names, line in _imports(path):
            # "from dem import experiments" / "from dem.kernels import bond": the names may be modules
            targets = [mod + "." + n for n in names if _layer(mod + "." + n) not in (None, "dem")] or [mod]
            for t in targets:
                theirs = _layer(t)
                if theirs is None or theirs == mine:
                    continue
                where = f"{path.relative_to(ROOT.parent)}:{line} imports {t}"
                if theirs == "dem":
                    out.append(f"{where} (the top-level package)")
                elif RANKS[theirs] > RANKS[mine]:
                    out.append(f"{where} (layer {theirs}, rank {RANKS[theirs]} > {mine}, rank {RANKS[mine]})")
                elif RANKS[theirs] == RANKS[mine]:
                    out.append(f"{where} (sibling layer {theirs} of the same rank)")
                elif theirs != "kernels" and any(n.startswith("_") for n in names):
                    out.append(f"{where}: private name(s) {[n for n in names if n.startswith('_')]} of layer {theirs}")
    return out


def test_no_module_imports_a_higher_layer_or_a_private_name():
    assert _violations() == []


def test_no_import_cycle_between_modules():
    graph = {}
    known = {_module_name(p) for p in MODULES}
    for path in MODULES:
        me = _module_name(path)
        deps = set()
        for mod, names, _ in _imports(path):
            for t in [mod + "." + n for n in names] + [mod]:
                if t in known and t != me:
                    deps.add(t)
                    break
        graph[me] = deps - {m for m in deps if me.startswith(m + ".") or m == "dem"}  # a package's __init__
    seen, stack, cycles = set(), [], []

    def visit(m):
        if m in stack:
            cycles.append(stack[stack.index(m):] + [m])
            return
        if m in seen:
            return
        seen.add(m)
        stack.append(m)
        for d in sorted(graph.get(m, ())):
            visit(d)
        stack.pop()

    for m in sorted(graph):
        visit(m)
    # a package __init__ re-exporting its own modules is not a cycle
    real = [c for c in cycles if not all(x == c[0] or x.startswith(c[0] + ".") or c[0].startswith(x + ".") for x in c)]
    assert real == []


def test_the_check_catches_a_higher_import():
    """The layer check is able to fail: a kernel that imports an experiment is reported."""
    global MODULES
    bad = ROOT / "kernels" / "_layer_probe.py"
    bad.write_text("from dem.experiments import flexure\nfrom dem.model.cpm import _f64\n")
    try:
        MODULES = sorted(ROOT.rglob("*.py"))
        v = _violations()
    finally:
        bad.unlink()
        MODULES = sorted(ROOT.rglob("*.py"))
    assert any("_layer_probe.py:1 imports dem.experiments.flexure" in x for x in v), v
    assert any("_layer_probe.py:2 imports dem.model.cpm" in x for x in v), v

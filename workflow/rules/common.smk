# Helpers shared by the rules: paths, and the package code as an input so code changes rerun stages.
import glob as _glob

RESULTS = config["results_dir"]
BASE = workflow.basedir


#: threads and resources of every rule, one table (workflow/resources.yaml)
RESOURCES_YAML = os.path.normpath(os.path.join(str(workflow.current_basedir), "..", "resources.yaml"))  # beside rules/


def _resource_table():
    import pathlib

    import stageio

    table = stageio.load_yaml(pathlib.Path(RESOURCES_YAML)) or {}
    for name, row in table.items():
        if not isinstance(row, dict) or not {"threads", "mem_mb", "runtime"} <= set(row):
            raise ValueError(f"{RESOURCES_YAML}: rule {name!r}: needs threads, mem_mb and runtime")
        if not isinstance(row.get("local", False), bool) or set(row) - {"threads", "mem_mb", "runtime", "local"}:
            raise ValueError(f"{RESOURCES_YAML}: rule {name!r}: keys threads, mem_mb, runtime and local "
                             "(true or false) only")
    return table


RESOURCES = _resource_table()
#: rules that a cluster executor runs on the submitting host, not as a cluster job: the light
#: stages whose job would cost more in submission and start-up than in work (``local: true``)
LOCAL_RULES = sorted(name for name, row in RESOURCES.items() if row.get("local"))
workflow.localrules(*LOCAL_RULES)


def _resource_row(rule):
    if rule not in RESOURCES:
        raise ValueError(f"{RESOURCES_YAML}: no row for rule {rule!r} (threads, mem_mb, runtime)")
    return RESOURCES[rule]


def threads_of(rule):
    """The threads of ``rule`` (workflow/resources.yaml)."""
    return int(_resource_row(rule)["threads"])


def resources_of(rule):
    """The resources of ``rule`` but its threads (workflow/resources.yaml): mem_mb, runtime (minutes)."""
    return {k: v for k, v in _resource_row(rule).items() if k not in ("threads", "local")}


def benchmark_of(rule, *wildcards):
    """The benchmark file of a job of ``rule``: results/benchmarks/{rule}/{wildcards}.tsv (the
    wildcards' values joined by '_'; 'all' for a rule without wildcards)."""
    stem = "_".join("{%s}" % w for w in wildcards) or "all"
    return f"{RESULTS}/benchmarks/{rule}/{stem}.tsv"


def repo_path(p):
    """A config path: absolute as given, else relative to the repository (the Snakefile's folder)."""
    return p if os.path.isabs(p) else os.path.join(BASE, p)


#: our packages: a rule's code inputs are the modules of these its script imports, transitively
_OWN_PACKAGES = ("dem", "gradation", "stageio")


def _module_files(name):
    """Files run by ``import name`` of one of our packages: the module (or package __init__) and
    the __init__ of every package above it; [] for a name that is not a module of ours."""
    parts = name.split(".")
    if parts[0] not in _OWN_PACKAGES:
        return []
    out = []
    for k in range(1, len(parts) + 1):
        base = os.path.join(BASE, *parts[:k])
        if os.path.isfile(os.path.join(base, "__init__.py")):
            out.append(os.path.join(base, "__init__.py"))
        elif os.path.isfile(base + ".py"):
            out.append(base + ".py")
        else:
            return out if k > 1 else []
    return out


_NAMES_CACHE = {}


def _imported_names(path):
    """Dotted names a Python file imports (top level and inside functions; relative ones resolved),
    parsed once per file (every rule's closure walks the same modules)."""
    if path not in _NAMES_CACHE:
        _NAMES_CACHE[path] = list(_parse_imports(path))
    return _NAMES_CACHE[path]


def _parse_imports(path):
    import ast

    rel = os.path.relpath(path, BASE)
    pkg = os.path.dirname(rel).replace(os.sep, ".")
    tree = ast.parse(open(path, encoding="utf-8").read(), filename=path)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")[: len(pkg.split(".")) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            yield mod
            yield from (f"{mod}.{a.name}" for a in node.names)  # "from dem.lab import records"


_CODE_CACHE = {}
#: the rules' scripts (beside this file's folder, as the rules' `script:` paths say)
_SCRIPTS = os.path.normpath(os.path.join(str(workflow.current_basedir), "..", "scripts"))


def code_inputs(script):
    """The code a rule runs, as inputs: its script's helpers in workflow/scripts/ and every module
    of our packages the script imports, followed through their imports (the import graph, not a
    hand-kept list), so that editing any of them reruns the rule, and editing another does not."""
    if script in _CODE_CACHE:
        return _CODE_CACHE[script]
    scripts = _SCRIPTS
    todo, seen = [os.path.join(scripts, script)], set()
    while todo:
        f = todo.pop()
        if f in seen:
            continue
        seen.add(f)
        for name in _imported_names(f):
            local = os.path.join(scripts, name + ".py")
            files = [local] if "." not in name and os.path.isfile(local) else _module_files(name)
            todo.extend(x for x in files if x not in seen)
    out = sorted(seen - {os.path.join(scripts, script)})
    _CODE_CACHE[script] = out
    return out


def companion(csv):
    """The metadata YAML beside a sieve table, when present."""
    y = os.path.splitext(repo_path(csv))[0] + ".yaml"
    return [y] if os.path.exists(y) else []

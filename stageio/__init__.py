"""HDF5 stage files: one atomic writer and one checking reader for every stage.

Every stage of the pipeline (gradation, packing, flexure, ...) stores its result
in one HDF5 file.  The file's root attributes carry its provenance:

``stage``            name of the stage that wrote it (e.g. ``"gradation"``)
``format_version``   integer layout version of stage files (see ``FORMAT_VERSION``)
``package_version``  version of the installed ``concrete-dem`` package
``params``           JSON text of the stage's parameters
``input_hashes``     JSON text ``{input path: sha256}``
``created_utc``      ISO time stamp

Writing goes to a temporary file in the destination folder which is renamed
over the target only after it has been closed successfully, so an existing
result is never lost or half-written when a stage fails.

Example::

    with stageio.write_stage("results/x.h5", "gradation", params={...},
                             inputs=["data/fine.csv"]) as f:
        f["percent_passing"] = arr
    with stageio.read_stage("results/x.h5", stage="gradation") as f:
        arr = f["percent_passing"][...]
"""
from __future__ import annotations

import contextlib
import contextvars
import datetime as _dt
import hashlib
import json
import os
import socket
import tempfile
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping

import h5py
import numpy as np

__all__ = [
    "FORMAT_VERSION",
    "StageFileError",
    "package_version",
    "file_sha256",
    "write_stage",
    "read_stage",
    "stage_attrs",
    "atomic_write_bytes",
    "atomic_path",
    "outputs_together",
    "YamlError",
    "load_yaml",
    "read_text",
    "check_outputs",
    "OutputPathError",
]

from .yamlsafe import YamlError, load_yaml, read_text  # noqa: E402

#: Layout version of stage files.  Bump when a reader can no longer read old files.
FORMAT_VERSION = 1


class StageFileError(RuntimeError):
    """A stage file is missing, of the wrong stage, or written by an incompatible version."""


def package_version() -> str:
    """Version of the installed ``concrete-dem`` distribution ("0+unknown" when not installed)."""
    try:
        from importlib.metadata import version

        return version("concrete-dem")
    except Exception:  # pragma: no cover - running from a bare checkout
        return "0+unknown"


def file_sha256(path: str | os.PathLike, chunk: int = 1 << 20) -> str:
    """Hex SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        while True:
            b = fh.read(chunk)
            if not b:
                break
            h.update(b)
    return h.hexdigest()


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    return obj


class OutputPathError(ValueError):
    """An output path that cannot be written, or that is one of the command's inputs."""


class _Group:
    """Outputs written together: renamed onto their targets at the end, all or none."""

    def __init__(self):
        self.pending: list[tuple[Path, Path]] = []  # (temporary, target)
        self.made_dirs: list[Path] = []


_GROUP: contextvars.ContextVar[_Group | None] = contextvars.ContextVar("stageio_group", default=None)


@contextlib.contextmanager
def outputs_together() -> Iterator[None]:
    """Inside this block every :func:`atomic_path` (every stage file, plot and VTK file written
    through stageio) defers its rename to the end of the block: when the block raises, no target
    is written or changed and the folders the block created are removed again."""
    if _GROUP.get() is not None:  # nested: the outer block decides
        yield
        return
    g = _Group()
    token = _GROUP.set(g)
    try:
        yield
    except BaseException:
        for tmp, _ in g.pending:
            with contextlib.suppress(OSError):
                tmp.unlink()
        for d in reversed(g.made_dirs):
            with contextlib.suppress(OSError):
                d.rmdir()
        raise
    else:
        for tmp, target in g.pending:
            os.replace(tmp, target)
    finally:
        _GROUP.reset(token)


_HOST = "".join(c if c.isalnum() or c in "-_" else "-" for c in socket.gethostname()) or "host"


def _remove_stale_temps(target: Path) -> None:
    """Remove temporary files of ``target`` left by a write on this host whose process is gone
    (killed): ``.NAME.HOST.PID.*`` with no live process PID."""
    prefix = f".{target.name}.{_HOST}."
    try:
        names = [n for n in os.listdir(target.parent) if n.startswith(prefix)]
    except OSError:
        return
    for n in names:
        pid = n[len(prefix):].split(".", 1)[0]
        if not pid.isdigit() or int(pid) == os.getpid():
            continue
        try:
            os.kill(int(pid), 0)
            continue  # that writer is still running
        except ProcessLookupError:
            pass
        except PermissionError:  # alive, another user's
            continue
        with contextlib.suppress(OSError):
            os.unlink(target.parent / n)


def _mkdirs(d: Path, group: _Group | None) -> None:
    missing = []
    p = d
    while not p.exists():
        missing.append(p)
        if p.parent == p:
            break
        p = p.parent
    d.mkdir(parents=True, exist_ok=True)
    if group is not None:
        group.made_dirs.extend(reversed(missing))


@contextlib.contextmanager
def atomic_path(target: str | os.PathLike, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``target``; rename it onto ``target`` on success.

    On any exception the temporary file is removed and ``target`` is untouched.  Inside
    :func:`outputs_together` the rename waits for the end of that block.  Temporary files of
    ``target`` left behind by a killed write are removed first.
    """
    target = Path(target)
    group = _GROUP.get()
    _mkdirs(target.parent, group)
    _remove_stale_temps(target)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.{_HOST}.{os.getpid()}.", suffix=suffix or ".tmp",
                               dir=target.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        # mkstemp makes 0600 files; give the result the mode a plain open() would have
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp_path, 0o666 & ~umask)
        if group is not None:
            group.pending.append((tmp_path, target))
        else:
            os.replace(tmp_path, target)
    except OSError as exc:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()
        # name the target the user gave, not the temporary file
        text = " ".join((exc.strerror or str(exc)).replace(str(tmp_path), str(target)).split())
        raise OSError(exc.errno, text, str(target)) from None
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()
        raise


def check_outputs(outputs: Mapping[str, str | os.PathLike | None],
                  inputs: Mapping[str, str | os.PathLike | None] = {}, directory: Iterable[str] = ()) -> None:
    """Check output paths before any work; raise :class:`OutputPathError` with one line naming the
    option and the path the user gave when one would overwrite an input (same file after
    resolving links), is (or is under) something that is not a folder, is an existing folder
    (a file is expected; for the options in ``directory`` a folder is, and an existing file is
    refused), or lies in a folder that cannot be written.  ``None`` entries are skipped."""
    ins = {}
    for opt, p in inputs.items():
        if p is None:
            continue
        with contextlib.suppress(OSError, RuntimeError):
            ins[os.path.realpath(p)] = (opt, p)
    seen = {}
    for opt, p in outputs.items():
        if p is None:
            continue
        path = Path(p)
        try:
            real = os.path.realpath(path)
        except (OSError, RuntimeError):
            raise OutputPathError(f"{opt} {p}: cannot be resolved (a symlink loop?)") from None
        if real in ins:
            iopt, ip = ins[real]
            raise OutputPathError(f"{opt} {p}: is the input {iopt} {ip}; refusing to overwrite an input")
        if real in seen:
            raise OutputPathError(f"{opt} {p}: is also {seen[real]}; give each output its own path")
        seen[real] = f"{opt} {p}"
        want_dir = opt in directory
        if path.is_dir() and not want_dir:
            raise OutputPathError(f"{opt} {p}: is a directory; give a file name")
        if want_dir and path.exists() and not path.is_dir():
            raise OutputPathError(f"{opt} {p}: is a file, not a folder")
        anc = path if want_dir else path.parent
        while not anc.exists() and not anc.is_symlink() and anc != anc.parent:
            anc = anc.parent
        if anc.exists() and not anc.is_dir():
            raise OutputPathError(f"{opt} {p}: {anc} is not a folder")
        if not os.access(anc if str(anc) else ".", os.W_OK | os.X_OK):
            raise OutputPathError(f"{opt} {p}: folder {anc} cannot be written")


def atomic_write_bytes(target: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``target`` atomically (temp file + rename)."""
    with atomic_path(target) as tmp:
        tmp.write_bytes(data)


@contextlib.contextmanager
def write_stage(
    target: str | os.PathLike,
    stage: str,
    params: Mapping[str, Any] | None = None,
    inputs: Iterable[str | os.PathLike] | Mapping[str, str] = (),
) -> Iterator[h5py.File]:
    """Open a new stage file for writing; it appears at ``target`` only if the block succeeds.

    Parameters
    ----------
    target : path of the final ``.h5`` file.
    stage : stage name stored in the ``stage`` attribute.
    params : the stage's parameters (JSON-serialisable; numpy scalars allowed).
    inputs : input file paths (hashed here) or a ready ``{name: sha256}`` mapping.
    """
    if isinstance(inputs, Mapping):
        hashes = {str(k): str(v) for k, v in inputs.items()}
    else:
        hashes = {str(p): file_sha256(p) for p in inputs}
    with atomic_path(target, suffix=".h5.tmp") as tmp:
        with h5py.File(tmp, "w") as f:
            f.attrs["stage"] = stage
            f.attrs["format_version"] = FORMAT_VERSION
            f.attrs["package_version"] = package_version()
            f.attrs["params"] = json.dumps(_jsonable(params or {}), sort_keys=True)
            f.attrs["input_hashes"] = json.dumps(hashes, sort_keys=True)
            f.attrs["created_utc"] = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
            yield f


def _check(f: h5py.File, path: Path, stage: str | None) -> None:
    if "format_version" not in f.attrs or "stage" not in f.attrs:
        raise StageFileError(f"{path}: not a stage file (no 'stage'/'format_version' attributes)")
    raw = f.attrs["format_version"]
    if isinstance(raw, (bool, np.bool_)) or not isinstance(raw, (int, np.integer)):
        raise StageFileError(f"{path}: attribute 'format_version' must be an integer, got {raw!r}; "
                             "not a stage file written by concrete-dem")
    fv = int(raw)
    if fv != FORMAT_VERSION:
        raise StageFileError(
            f"{path}: written with stage-file format {fv} by concrete-dem "
            f"{f.attrs.get('package_version', '?')}, this is concrete-dem {package_version()} "
            f"which reads format {FORMAT_VERSION}; rerun the stage that made it"
        )
    got = str(f.attrs["stage"])
    if stage is not None and got != stage:
        raise StageFileError(f"{path}: is a '{got}' stage file, expected a '{stage}' stage file")


@contextlib.contextmanager
def read_stage(path: str | os.PathLike, stage: str | None = None) -> Iterator[h5py.File]:
    """Open a stage file read-only after checking its format version and stage name."""
    path = Path(path)
    if not path.exists():
        raise StageFileError(f"{path}: no such stage file")
    if path.is_dir():
        raise StageFileError(f"{path}: is a directory, not a stage file")
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise StageFileError(f"{path}: not a readable HDF5 file ({' '.join(str(exc).split())})") from None
    try:
        _check(f, path, stage)
        yield f
    finally:
        f.close()


def stage_attrs(path: str | os.PathLike, stage: str | None = None) -> dict[str, Any]:
    """Provenance attributes of a stage file, with ``params``/``input_hashes`` decoded."""
    with read_stage(path, stage) as f:
        out = {k: (v.item() if isinstance(v, np.generic) else v) for k, v in f.attrs.items()}
    for k in ("params", "input_hashes"):
        if k in out:
            out[k] = json.loads(out[k])
    return out

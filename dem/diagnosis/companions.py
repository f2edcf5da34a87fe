"""Companion (reference) records found by name: ``--reference auto`` and the workflow's default
when the records folder has no ``companions.yaml``.

A companion is a normal specimen of the same batch, taken as the baseline's calibration and
tolerance (:func:`dem.diagnosis.core.calibrate_references`).  A lab names its control specimens;
this module takes that naming at its word and nothing more:

* a sibling record folder (same parent folder, with a ``record.yaml``) is a companion of RECORD
  when its folder name or its ``id`` has a reference token — ``ref``, ``reference``, ``control``,
  ``ctrl``, ``companion``, ``normal`` — as a word of the name (split at ``_ - . space`` and
  between letters and digits: ``batch_A_ref1``, ``ctrl-2``, ``Reference 3``; not ``preform``);
* and its ``material`` block states the same values as RECORD's (every key either states, equal
  within 1e-9 relative): the same batch of concrete.  The specimen's size may differ (companions
  are often the standard 100 × 100 × 400 mm prisms of a batch whose test beam is another size);
* RECORD itself is never its own companion; a reference record gets the other references.

Nothing else is guessed: with no folder so named, a record has no companions and the diagnosis
says so in its notes (and asks for ``--reference``).  A record folder that cannot be read is
skipped here (its own diagnosis reports the error)."""
from __future__ import annotations

import math
import os
import re
from pathlib import Path

__all__ = ["REFERENCE_TOKENS", "is_reference_name", "find_companions"]

#: words that mark a control specimen in a folder name or record id
REFERENCE_TOKENS = ("ref", "reference", "references", "control", "controls", "ctrl", "companion",
                    "companions", "normal")
_SPLIT = re.compile(r"[_\-.\s]+|(?<=[A-Za-z])(?=\d)|(?<=\d)(?=[A-Za-z])")


def is_reference_name(name: str) -> bool:
    """Whether a folder name or record id has a reference token as one of its words."""
    return any(w.lower() in REFERENCE_TOKENS for w in _SPLIT.split(str(name)) if w)


def _head(folder: Path) -> tuple[str, dict] | None:
    """(id, material dict) of a record folder's record.yaml, None when it cannot be read."""
    import yaml
    try:
        with open(folder / "record.yaml", encoding="utf-8-sig") as fh:
            d = yaml.safe_load(fh)
    except (OSError, yaml.YAMLError):
        return None
    if not isinstance(d, dict):
        return None
    mat = d.get("material")
    if not isinstance(mat, dict):
        return None
    out = {}
    for k, v in mat.items():
        try:
            out[str(k)] = float(v)
        except (TypeError, ValueError):
            return None
    return str(d.get("id", folder.name)), out


def _same_material(a: dict, b: dict) -> bool:
    if set(a) != set(b):
        return False
    return all(math.isclose(a[k], b[k], rel_tol=1e-9, abs_tol=0.0) for k in a)


def find_companions(record_dir: str | os.PathLike) -> list[Path]:
    """Companion record folders of ``record_dir`` by the rule of the module docstring, sorted by
    folder name.  Empty when none (or when the record's own record.yaml cannot be read)."""
    rec = Path(record_dir)
    me = _head(rec)
    if me is None:
        return []
    out = []
    parent = rec.resolve().parent
    for sib in sorted(parent.iterdir()):
        if not sib.is_dir() or sib.resolve() == rec.resolve() or not (sib / "record.yaml").is_file():
            continue
        head = _head(sib)
        if head is None:
            continue
        rid, mat = head
        if (is_reference_name(sib.name) or is_reference_name(rid)) and _same_material(me[1], mat):
            out.append(rec.parent / sib.name)
    return out

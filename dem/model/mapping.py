"""Parameter records from mappings (a YAML block, a stage file's JSON): one rule for every record.

A dataclass is built from a mapping by field name; a key that is not a field is refused by name,
with the known names listed, before anything runs (a misspelt key must not fall back to a default
silently).  The dataclass's own ``__post_init__`` then checks the values.
"""
from __future__ import annotations

from dataclasses import fields


def dataclass_from_mapping(cls, d, error: type[Exception], what: str, noun: str = "key(s)"):
    """``cls(**d)`` for a dataclass ``cls``; an unknown key raises ``error`` naming ``what`` (where the
    mapping came from), the unknown keys and the known ones.  ``d`` None: every default."""
    d = dict(d or {})
    known = {f.name for f in fields(cls)}
    bad = sorted(set(d) - known)
    if bad:
        raise error(f"{what}: unknown {noun} {', '.join(bad)}; known: {', '.join(sorted(known))}")
    return cls(**d)

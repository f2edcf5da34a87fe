"""One YAML loader for every reader of the project: safe, bounded, strict.

``load_yaml(source, where)`` parses with PyYAML's SafeLoader and refuses, with a one-line
:class:`YamlError` (a ValueError) naming ``where``:

* a document larger than ``MAX_BYTES`` (a record's or a table's metadata is a few kB);
* more than ``MAX_ALIASES`` aliases (``*name``): a "billion laughs" document expands a few
  lines into an exponentially large structure, which hangs whatever walks it;
* nesting deeper than ``MAX_DEPTH``;
* a key given twice in one mapping (YAML 1.2 forbids it; PyYAML keeps the last value);
* a file that is not UTF-8, a directory, a symlink loop or unreadable.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import yaml

__all__ = ["YamlError", "load_yaml", "read_text", "MAX_BYTES", "MAX_ALIASES", "MAX_DEPTH"]

#: largest YAML document read, bytes
MAX_BYTES = 1 << 20
#: most aliases (``*name``) in one document
MAX_ALIASES = 16
#: deepest nesting of collections
MAX_DEPTH = 64


class YamlError(ValueError):
    """A YAML document that is malformed, too large, alias-expanding or has a duplicate key."""


def read_text(path: str | os.PathLike, max_bytes: int | None = None, what: str = "file") -> str:
    """The text of ``path`` (UTF-8, a BOM dropped), or a one-line ValueError naming ``path``: not
    found, a directory, a symlink loop, unreadable, larger than ``max_bytes``, not UTF-8."""
    p = Path(path)
    try:
        if p.is_symlink() and not p.exists():
            try:
                p.resolve(strict=True)
            except RuntimeError:
                raise YamlError(f"{p}: a symlink loop, not a {what}") from None
            except OSError:
                raise YamlError(f"{p}: a broken symlink, not a {what}") from None
        if p.is_dir():
            raise YamlError(f"{p}: is a directory, not a {what}")
        if not p.exists():
            raise YamlError(f"{p}: file not found")
        size = p.stat().st_size
        if max_bytes is not None and size > max_bytes:
            raise YamlError(f"{p}: {size} bytes, larger than the {max_bytes} bytes a {what} may have")
        data = p.read_bytes()
    except RuntimeError:  # pathlib's symlink-loop error on older Pythons
        raise YamlError(f"{p}: a symlink loop, not a {what}") from None
    except OSError as exc:
        if exc.errno == 40:  # ELOOP
            raise YamlError(f"{p}: a symlink loop, not a {what}") from None
        raise YamlError(f"{p}: cannot be read ({exc.strerror or exc})") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise YamlError(f"{p}: line {line}: not a UTF-8 text {what} (byte 0x{data[exc.start]:02x} at offset {exc.start})") from None
    return text[1:] if text.startswith("\ufeff") else text


class _Loader(yaml.SafeLoader):
    """SafeLoader counting aliases and depth, refusing duplicate keys."""

    def __init__(self, stream):
        super().__init__(stream)
        self._aliases = 0
        self._depth = 0

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            self._aliases += 1
            if self._aliases > MAX_ALIASES:
                mark = self.peek_event().start_mark
                raise yaml.YAMLError(f"line {mark.line + 1}: more than {MAX_ALIASES} aliases (*name): "
                                     "refused (an alias-expansion document)")
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                mark = self.peek_event().start_mark
                raise yaml.YAMLError(f"line {mark.line + 1}: nested deeper than {MAX_DEPTH} levels")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            self.flatten_mapping(node)
            seen = set()
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=True)
                try:
                    dup = key in seen
                    seen.add(key)
                except TypeError:
                    raise yaml.YAMLError(f"line {key_node.start_mark.line + 1}: a key that is not a plain value") from None
                if dup:
                    raise yaml.YAMLError(f"line {key_node.start_mark.line + 1}: key {key!r} given twice")
        return super().construct_mapping(node, deep=deep)


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _Loader.construct_mapping)


def load_yaml(source: str | bytes | os.PathLike, where: str | os.PathLike | None = None,
              max_bytes: int = MAX_BYTES) -> Any:
    """Parse one YAML document: ``source`` is a path (read with :func:`read_text`) or the text
    itself (then ``where`` names it in messages).  Returns the document (None when empty);
    raises :class:`YamlError` with one line ``WHERE: line N: what`` (see the module docstring)."""
    if isinstance(source, (os.PathLike,)):
        where = where or source
        text = read_text(source, max_bytes=max_bytes, what="YAML file")
    else:
        text = source.decode("utf-8", errors="strict") if isinstance(source, bytes) else source
        if len(text.encode("utf-8", errors="surrogatepass")) > max_bytes:
            raise YamlError(f"{where or '<yaml>'}: larger than the {max_bytes} bytes a YAML document may have")
    where = where or "<yaml>"
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - _Loader is a SafeLoader
    except yaml.MarkedYAMLError as exc:
        line = f"line {exc.problem_mark.line + 1}: " if exc.problem_mark is not None else ""
        msg = " ".join(f"{exc.context or ''} {exc.problem or ''}".split())
        raise YamlError(f"{where}: {line}not valid YAML ({msg})") from None
    except yaml.YAMLError as exc:
        raise YamlError(f"{where}: {' '.join(str(exc).split())}") from None
    except RecursionError:
        raise YamlError(f"{where}: nested too deeply") from None

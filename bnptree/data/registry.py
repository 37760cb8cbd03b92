"""The registry of file formats: a reader is one decorated function, and ``load`` and the
command line find every format here.

>>> from bnptree.data import formats
>>> sorted(formats())[:3]
['bvh', 'c3d', 'csv']
"""

from __future__ import annotations

import dataclasses
import inspect
import os
from collections.abc import Callable, Mapping
from types import MappingProxyType

__all__ = ["Format", "format_of", "formats", "load", "reader"]


@dataclasses.dataclass(frozen=True)
class Format:
    """A registered reader: its name, the file extensions it claims, a one-line summary,
    and the function ``reader(path, **options) -> MarkerData``."""

    name: str
    reader: Callable
    extensions: tuple[str, ...]
    summary: str

    def options(self) -> dict[str, inspect.Parameter]:
        """The reader's keyword options (every parameter after the path)."""
        params = list(inspect.signature(self.reader).parameters.values())[1:]
        return {p.name: p for p in params
                if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}

    def check_options(self, options: Mapping) -> None:
        """A ValueError naming the format and its valid options for an option it does not
        take, or one whose value is not of its default's type (bool, int, float, str)."""
        valid = self.options()
        for key, value in options.items():
            if key not in valid:
                raise ValueError(f"format {self.name!r} has no option {key!r}; its options: "
                                 f"{', '.join(valid) or 'none'}")
            default = valid[key].default
            annotation = str(valid[key].annotation)
            takes_str = "str" in annotation
            if value is None and "None" in annotation:
                continue
            if isinstance(default, bool):
                ok = isinstance(value, bool)
            elif isinstance(default, int | float):
                ok = ((isinstance(value, int | float) and not isinstance(value, bool))
                      or (takes_str and isinstance(value, str)))
            else:
                ok = True  # None or a str default: the reader checks the value itself
            if not ok:
                kind = {"bool": "true or false", "int": "an integer",
                        "float": "a number"}[type(default).__name__]
                raise ValueError(f"format {self.name!r}: option {key!r} takes {kind} "
                                 f"(default {default!r}), got {value!r}")


_FORMATS: dict[str, Format] = {}


def reader(name: str, extensions: tuple[str, ...] = (), summary: str = ""):
    """Decorator registering ``fn(path, **options) -> MarkerData`` as the reader of format
    ``name`` for files ending in ``extensions`` (lower case, with the dot)."""
    if not isinstance(name, str) or not name:
        raise ValueError("a format's name must be a non-empty string")

    def deco(fn):
        exts = tuple(e.lower() for e in extensions)
        taken = {e: f.name for f in _FORMATS.values() for e in f.extensions if f.name != name}
        clash = [e for e in exts if e in taken]
        if clash:
            raise ValueError(f"extension {clash[0]!r} is already read by format "
                             f"{taken[clash[0]]!r}")
        doc = (fn.__doc__ or "").strip().splitlines()
        _FORMATS[name] = Format(name, fn, exts, summary or (doc[0] if doc else ""))
        return fn

    return deco


def formats() -> Mapping[str, Format]:
    """Every registered format by name (read-only)."""
    return MappingProxyType(dict(sorted(_FORMATS.items())))


def format_of(path, format: str | None = None) -> Format:
    """The format named ``format``, or the one that claims ``path``'s extension."""
    if format is not None:
        if format not in _FORMATS:
            raise ValueError(f"unknown format {format!r}; supported: {', '.join(formats())}")
        return _FORMATS[format]
    ext = os.path.splitext(str(path))[1].lower()
    for f in _FORMATS.values():
        if ext in f.extensions:
            return f
    raise ValueError(f"cannot tell the format of {str(path)!r} from its extension; choose "
                     f"one of {', '.join(formats())} (--format in the command line, "
                     f"format= in load)")


def load(path, format: str | None = None, **options):
    """Read a file into MarkerData with the reader of ``format`` (default: chosen by the
    file's extension), passing it ``options``.

    Raises FileNotFoundError for a missing file and ValueError for an unknown format, an
    option the reader does not take, or a malformed file.
    """
    if not os.path.exists(path):
        raise FileNotFoundError(f"no such file: {path}")
    if os.path.isdir(path):
        raise ValueError(f"{path} is a folder, not a data file")
    fmt = format_of(path, format)
    fmt.check_options(options)
    return fmt.reader(path, **options)

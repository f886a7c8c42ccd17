"""The reproduction's sentences, kept apart from its logic: one text file per experiment.

Each ``hrisafe/thesis/text/<name>.txt`` holds named templates::

    [template_name]
    Words with {fields} in braces, wrapped over as many lines as reads well;
    the lines are joined with single spaces.

Fields use :meth:`str.format` syntax and two extra format specs: ``{x:mm}`` prints a length
given in metres as millimetres ("2.8 mm", "-" when missing) and ``{x:N}`` a force ("35 N").
Lines starting with ``#`` are comments.
"""

from __future__ import annotations

import functools
import math
import string
from importlib import resources

from hrisafe.errors import UnknownNameError


def mm(x) -> str:
    """A length [m] as millimetres, 3 significant digits ("-" when missing or not finite)."""
    return "-" if x is None or not math.isfinite(x) else f"{1e3 * float(x):.3g} mm"


def newton(x) -> str:
    """A force [N], 3 significant digits ("-" when missing or not finite)."""
    return "-" if x is None or not math.isfinite(x) else f"{float(x):.3g} N"


class _Formatter(string.Formatter):
    def format_field(self, value, format_spec: str) -> str:
        if format_spec == "mm":
            return mm(value)
        if format_spec == "N":
            return newton(value)
        return super().format_field(value, format_spec)


_FORMATTER = _Formatter()


def parse(text: str) -> dict[str, str]:
    """Templates by name from a text file's contents (the format in the module docstring)."""
    templates: dict[str, list[str]] = {}
    current: list[str] | None = None
    for raw in text.splitlines():
        line = raw.strip()
        if line.startswith("#"):
            continue
        if line.startswith("[") and line.endswith("]"):
            current = templates.setdefault(line[1:-1], [])
        elif line and current is not None:
            current.append(line)
    return {name: " ".join(lines) for name, lines in templates.items()}


class Templates:
    """The templates of one text file; ``templates(name, **fields)`` fills one in."""

    def __init__(self, source: str, templates: dict[str, str]):
        self.source = source
        self._templates = templates

    def __call__(self, name: str, **fields) -> str:
        if name not in self._templates:
            raise UnknownNameError(f"template of {self.source}", name, sorted(self._templates))
        return _FORMATTER.format(self._templates[name], **fields)


@functools.cache
def templates(name: str) -> Templates:
    """The templates of ``text/<name>.txt`` (read once)."""
    text = resources.files("hrisafe.thesis").joinpath("text", f"{name}.txt").read_text("utf-8")
    return Templates(f"text/{name}.txt", parse(text))

"""What produced a result: the versions of the packages behind it.

``design.json`` records them and the report's title page lists them beside its own, so a reader
sees whether a design and its report came from the same software.
"""

from __future__ import annotations

from importlib import metadata

from hrisafe import __version__

#: Distribution names of the packages whose versions are recorded.
VERSIONED = ("hrisafe", "drake", "casadi", "cvxpy", "clarabel", "numpy")


def versions() -> dict[str, str | None]:
    """``{package: version}`` of :data:`VERSIONED` (None when one is not installed).

    hrisafe's own is the version of the source that runs (``hrisafe.__version__``), not that of
    whatever distribution metadata an older install left behind.
    """
    out: dict[str, str | None] = {}
    for name in VERSIONED:
        if name == "hrisafe":
            out[name] = __version__
            continue
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out

"""The report's number formatter: :mod:`hrisafe.formatting` (the one formatter), re-exported."""

from hrisafe.formatting import FIXED_MAX, FIXED_MIN, SIGNIFICANT, fmt, verdict

__all__ = ["FIXED_MAX", "FIXED_MIN", "SIGNIFICANT", "fmt", "verdict"]

"""The thesis the project corrects, re-run in simulation, and the one copy of its numbers.

:mod:`hrisafe.thesis.constants` holds the thesis's poses, gains, speeds and printed tables; it
imports nothing from hrisafe, so every layer may use it. The other modules reproduce the thesis's
experiments (chapters 5.3.1 and 6) and sit above the analysis layer; this file imports none of
them, so importing the constants never pulls in the reproduction.
"""

from __future__ import annotations

#: The experiments ``hrisafe reproduce`` runs (its ``--only`` names), in report order; the
#: runner maps each to its module (``hrisafe.thesis.runner.EXPERIMENTS``).
EXPERIMENT_NAMES = ("table7", "figures25_27", "b0", "k0", "table8", "table9", "table10")

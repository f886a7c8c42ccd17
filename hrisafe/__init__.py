"""hrisafe: safe physical human-robot interaction for the Kinova Gen3 7-DoF arm.

The Python front door: design gains for a request, apply them to a scenario, run it in Drake,
and turn the runs into one verdict::

    import hrisafe
    design = hrisafe.design_gains(hrisafe.DesignSpec(force_limit=35.0, speed=0.03))
    cfg = design.apply_to(hrisafe.load_scenario("clamping"))  # gains, region, stop, push
    run = hrisafe.run_scenario(cfg)

The names below are loaded on first use (module ``__getattr__``), so ``import hrisafe`` and the
command line's ``--help`` do not import Drake, CasADi or cvxpy.

Layers import downward only: models <- systems <- diagrams <- analysis <- optimization
<- reports <- commands.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

#: Public name -> the module that defines it.
_EXPORTS = {
    "load_scenario": "hrisafe.config",
    "ScenarioConfig": "hrisafe.config",
    "build_station": "hrisafe.diagrams.station",
    "run_scenario": "hrisafe.diagrams.simulate",
    "DesignSpec": "hrisafe.optimization.design.design_spec",
    "GainDesign": "hrisafe.optimization.design.design_spec",
    "design_gains": "hrisafe.optimization.design.gain_design",
    "confirm_design": "hrisafe.optimization.confirmation.confirm",
    "run_sweep": "hrisafe.analysis.sweep",
    "assess": "hrisafe.analysis.assessment",
    "HrisafeError": "hrisafe.errors",
}

__all__ = [*_EXPORTS, "__version__"]


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'hrisafe' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))

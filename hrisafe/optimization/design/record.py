"""The design record: a gain design with its certificates and confirmation, as design.json has it.

:func:`design_record` makes the record (keys
:data:`~hrisafe.optimization.design.design_io.JSON_KEYS` first, then extras) that
:func:`hrisafe.assess` judges and ``hrisafe optimize`` writes; :func:`python_record` makes it for
a design made in Python (``GainDesign.record``, ``Confirmation.record``). This module imports no
design type: ``design_spec`` imports it.
"""

from __future__ import annotations

from hrisafe.optimization.certificates import certify_design, design_loop
from hrisafe.optimization.design.prediction import prediction
from hrisafe.optimization.model import reduced_model as rm
from hrisafe.optimization.model import stiffness_boundary as sb
from hrisafe.optimization.model.stability_margins import stability_margins
from hrisafe.provenance import versions


def design_record(design, certificates: dict, confirmation, timing: dict) -> dict:
    """The design.json object, without ``config_hash`` and ``assessment`` (added on writing).

    Args:
        design: the design (the re-designed one after a confirmation that re-designed).
        certificates: name -> ``certificates.Certificate`` of this design.
        confirmation: the ``confirm.Confirmation``, or None (not confirmed).
        timing: ``ipopt_total_s`` and ``design_s`` [s].
    """
    if confirmation is not None:
        predicted, confirmed = confirmation.predicted, confirmation.confirmed
        limits = dict(confirmation.force_limits)
        within = confirmation.within_limit
        redesigns, margin = confirmation.redesigns, confirmation.margin
        confirm_time, history = confirmation.confirm_time_s, confirmation.history
        notes = list(design.notes) + list(confirmation.notes)
    else:
        predicted, confirmed = prediction(design), None
        limits = {
            "clamping": design.force_limit_clamping,
            "collision": design.force_limit_collision,
        }
        within = (
            design.peak_force_clamping <= limits["clamping"]
            and design.peak_force_collision <= limits["collision"]
        )
        redesigns, margin, confirm_time, history = 0, 0.0, None, []
        notes = list(design.notes) + ["not confirmed in Drake"]
    return {
        "gains": {
            "mass": [design.mass] * 3,
            "damping": design.damping_axes(),
            "stiffness": [design.stiffness] * 3,
        },
        "predicted": predicted,
        "confirmed": confirmed,
        "force_limit_N": limits.get("clamping", design.force_limit_clamping),
        "within_limit": bool(within),
        "certificates": {
            name: {"holds": c.holds, "margin": c.margin, "detail": c.detail}
            | ({} if c.stiffness_max is None else {"stiffness_max_N_per_m": c.stiffness_max})
            for name, c in certificates.items()
        },
        "solve_time_s": timing["ipopt_total_s"],
        "confirm_time_s": confirm_time,
        "iterations": design.iterations,
        "region": design.region,
        "table": design.table,
        "law": design.law,
        "speed_m_s": design.speed,
        "redesigns": redesigns,
        "versions": versions(),
        # Extras (after the contract's keys).
        "force_limits_N": limits,
        "force_limit_given": design.spec.force_limit is not None,
        "stop_threshold_N": design.stop_threshold,
        "period_s": design.period,
        "stability_margins": design_margins(design),
        "transverse_axes": transverse_record(design),
        "rely_on_stop": design.rely_on_stop,
        "single_layer": design.single_layer,
        "force_cap_N": design.force_cap,
        "max_tool_speed_m_s": design.max_tool_speed,
        "layers": design.layers,
        "push_stiffness_N_per_mm": None
        if design.push_stiffness is None
        else 1e-3 * design.push_stiffness,
        "admittance_compliance_share_pct": None
        if design.admittance_share is None
        else 100.0 * design.admittance_share,
        "disturbance_N": design.disturbance,
        "path_length_m": design_path_length(design),
        "margin": margin,
        "design_time_s": timing["design_s"],
        "ipopt_solves": len(design.solve_times),
        "ipopt_last_solve_s": design.solve_time,
        "solver_status": design.solver_status,
        "damping_ratio": design.damping_ratio,
        "natural_frequency_rad_s": design.natural_frequency,
        "spectral_radius": design.spectral_radius,
        "history": history,
        "robustness": design.robustness,
        "notes": notes,
    }


def design_path_length(design) -> float:
    """Length of the task's path [m] the design was made for."""
    overrides = design.spec.loop_overrides or {}
    return float(overrides.get("path_length", rm.PATH_LENGTH))


def python_record(design, confirmation=None, certificates: dict | None = None) -> dict:
    """The record of a design made in Python (no wall time of its design step).

    Args:
        design: a :class:`~hrisafe.optimization.design.design_spec.GainDesign`.
        confirmation: its ``confirm.Confirmation`` (its design is then ``design``), or None.
        certificates: name -> certificate; computed (``certify_design``) when None.
    """
    if certificates is None:
        certificates = certify_design(design)
    timing = {"ipopt_total_s": float(sum(design.solve_times)), "design_s": None}
    return design_record(design, certificates, confirmation, timing)


def design_margins(design) -> dict:
    """:func:`~hrisafe.optimization.model.stability_margins.stability_margins` of ``design``:
    its reduced loop along the motion axis (:func:`certificates.design_loop`) over the
    latencies of its uncertainty set (0-2 samples without one)."""
    return stability_margins(design_loop(design), _latencies(design))


def transverse_record(design) -> dict:
    """design.json ``transverse_axes``: the damping across the motion [N s/m], whether both
    axes there hold every margin case in contact
    (:func:`~hrisafe.optimization.model.stiffness_boundary.transverse_cases`), and whether the PD
    alone does (``pd_holds``: if not, no admittance gains do), over the latencies of the
    design's uncertainty set (0-2 samples without one)."""
    latencies = _latencies(design)
    loop = design_loop(design)
    cases = sb.transverse_cases(loop, design.mass, latencies)
    return {
        "damping_N_s_per_m": design.transverse_damping,
        "stable": sb.cases_hold(cases, design.mass, design.transverse_damping, design.stiffness),
        "pd_holds": sb.pd_holds(sb.other_axes(loop, latencies), design.mass),
    }


def _latencies(design) -> tuple[int, ...]:
    """The extra measurement latencies [samples] a design holds over: 0 to its uncertainty
    set's ``latency_steps`` (0-2 without a set)."""
    steps = int((design.robustness or {}).get("latency_steps", 2))
    return tuple(range(steps + 1))

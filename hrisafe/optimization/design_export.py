"""A design's gains where integrators use them: ros2_controllers' admittance_controller, or plain.

:func:`export_design` writes the parameter file of ros2_controllers' ``admittance_controller``
(``admittance.selected_axes``, ``mass``, ``damping_ratio`` with zeta = D / (2 sqrt(K M)),
``stiffness``: six entries each, x y z rx ry rz; key names from its
``admittance_controller_parameters.yaml``) with a comment block naming the design, its verdict
and what the file cannot carry (the stop threshold, the admittance law), or the plain design
(:func:`plain_design`) as YAML or JSON. A gain schedule exports as its plain table
(:func:`plain_schedule`), or as its fallback region's ros2 parameters with the schedule listed
in the comment block (:func:`export_schedule`).
"""

from __future__ import annotations

import json

from pydrake.common.yaml import yaml_dump

from hrisafe.defaults import CONTROL_PERIOD
from hrisafe.errors import ConfigError, UnknownNameError
from hrisafe.formatting import fmt
from hrisafe.optimization.design_io import DesignFolder
from hrisafe.systems.admittance_law import AdmittanceLaw

#: Formats of :func:`export_design`.
EXPORT_FORMATS = ("ros2-admittance", "yaml", "json")
#: Node name of the ros2_controllers parameter file.
ROS2_CONTROLLER = "admittance_controller"
#: Entries of the rotational axes rx, ry, rz in the ros2 file (mass [kg m^2], damping ratio
#: [-], stiffness [N m/rad]): placeholders within the controller's bounds. The design has no
#: rotational admittance (the orientation is held by the Cartesian PD), so these axes are left
#: out of ``selected_axes`` and their values are not used.
ROTATIONAL_PLACEHOLDER = {"mass": 1.0, "damping_ratio": 1.0, "stiffness": 1.0}


def record_law(record: dict) -> AdmittanceLaw:
    """The admittance law of a design.json or schedule entry: its ``gains`` (mass, damping,
    stiffness), ``law`` and ``period_s`` [s] (the default period where it states none)."""
    g = record["gains"]
    period = record.get("period_s", CONTROL_PERIOD)
    return AdmittanceLaw(g["mass"], g["damping"], g["stiffness"], record["law"], period)


def damping_ratios(law: AdmittanceLaw) -> list[float]:
    """zeta = D / (2 sqrt(K M)) per translational axis (the ros2 admittance_controller's zeta).

    Raises:
        ConfigError: an axis with K = 0 (no damping ratio is defined).
    """
    zeta = law.damping_ratio()
    for axis, k in enumerate(law.stiffness):
        if not k > 0.0:
            raise ConfigError(
                f"gains of axis {'xyz'[axis]}: the damping ratio D / (2 sqrt(K M)) needs K > 0; "
                f"got K = {k!r} N/m"
            )
    return [float(z) for z in zeta]


def plain_design(folder: DesignFolder, verdict: str | None = None) -> dict:
    """The design itself: name, verdict, request, gains (SI), stop threshold and law.

    ``verdict`` is the folder's as its report gives it (``hrisafe export`` passes it); None:
    the one design.json recorded when it was written.
    """
    d = folder.design
    law = record_law(d)
    if verdict is None:
        verdict = _recorded_verdict(d)
    return {
        "design": folder.name,
        "verdict": verdict,
        "region": d.get("region"),
        "table": d.get("table"),
        "force_limit_N": d.get("force_limit_N"),
        "speed_m_s": d.get("speed_m_s"),
        "law": law.law,
        "period_s": law.period,
        "stop_threshold_N": d.get("stop_threshold_N"),
        "mass_kg": list(law.mass),
        "damping_N_s_per_m": list(law.damping),
        "stiffness_N_per_m": list(law.stiffness),
        "damping_ratio": damping_ratios(law),
    }


def ros2_admittance_parameters(folder: DesignFolder) -> dict:
    """The ``admittance`` block of ros2_controllers' admittance_controller for this design.

    Six entries each (x, y, z, rx, ry, rz): the design's M [kg] and K [N/m] on x, y, z with the
    damping ratio zeta = D / (2 sqrt(K M)) that the controller turns back into D; the
    rotational axes not selected (:data:`ROTATIONAL_PLACEHOLDER`).
    """
    law = record_law(folder.design)
    rot = ROTATIONAL_PLACEHOLDER
    return {
        "selected_axes": [True, True, True, False, False, False],
        "mass": list(law.mass) + [rot["mass"]] * 3,
        "damping_ratio": damping_ratios(law) + [rot["damping_ratio"]] * 3,
        "stiffness": list(law.stiffness) + [rot["stiffness"]] * 3,
    }


def _recorded_verdict(record: dict) -> str:
    return (record.get("assessment") or {}).get("verdict", "not assessed")


def _ros2_comment(folder: DesignFolder, verdict: str | None) -> str:
    d = plain_design(folder, verdict)
    threshold = d["stop_threshold_N"]
    stop = "none (the design assumes it fails)" if threshold is None else fmt(threshold, "N")
    lines = [
        f"hrisafe design {d['design']!r}: verdict {d['verdict']}"
        + ("" if folder.design.get("verified") else " (not verified in Drake: --no-verify)"),
        f"request: {d['region']} ({d['table']}), force limit {fmt(d['force_limit_N'], 'N')}, "
        f"speed {fmt(d['speed_m_s'], 'm/s')}",
        f"update rate {fmt(1.0 / d['period_s'], 'Hz')} (period {fmt(d['period_s'], 's')}): the "
        "rate the gains were designed and verified at; run the controller at it.",
        "axes x, y, z (base frame): the design's M [kg], K [N/m] and zeta = D / (2 sqrt(K M))",
        f"[-] (D = {fmt(d['damping_N_s_per_m'][1], 'N s/m')}); rx, ry, rz are not admittance",
        "axes in this design (the orientation is held by the Cartesian PD): not selected,",
        "their entries are placeholders.",
        "What this file cannot carry (set it up elsewhere, or the loop is not the one verified):",
        f"- the safety stop: a latched hold once the estimated contact force exceeds {stop};",
        f"- the admittance law {d['law']!r} ('thesis' damps the admittance velocity itself,",
        "  'tracking' its difference to the reference velocity);",
        "- the Cartesian PD, the wrench estimator and the disturbance the design assumed.",
    ]
    return "".join(f"# {line}\n" for line in lines)


def export_design(folder: DesignFolder, fmt: str, verdict: str | None = None) -> str:
    """The design as text in ``fmt`` (:data:`EXPORT_FORMATS`), stating ``verdict``
    (:func:`plain_design`)."""
    if fmt == "ros2-admittance":
        params = {
            ROS2_CONTROLLER: {"ros__parameters": {"admittance": ros2_admittance_parameters(folder)}}
        }
        return _ros2_comment(folder, verdict) + yaml_dump(params)
    if fmt == "yaml":
        return yaml_dump(plain_design(folder, verdict))
    if fmt == "json":
        return json.dumps(plain_design(folder, verdict), indent=2) + "\n"
    raise UnknownNameError("--format", fmt, EXPORT_FORMATS)


# ----------------------------------------------------------------------------------------------
# A gain schedule


def plain_schedule(record: dict, name: str) -> dict:
    """The schedule itself: name, verdict, request, per region its gains (SI) and stop
    threshold or its protective stop, the fallback region and the smallest switch interval."""
    regions = {}
    for e in record["regions"]:
        item = {"action": e["action"], "status": e["status"]}
        if e.get("gains") is not None:
            law = record_law(e)
            item.update(
                mass_kg=list(law.mass),
                damping_N_s_per_m=list(law.damping),
                stiffness_N_per_m=list(law.stiffness),
                damping_ratio=damping_ratios(law),
                stop_threshold_N=e["stop_threshold_N"],
                law=law.law,
            )
        else:
            item["reason"] = e["reason"]
        regions[e["region"]] = item
    return {
        "schedule": name,
        "verdict": _recorded_verdict(record),
        "table": record["table"],
        "speed_m_s": record["speed_m_s"],
        "fallback": record["conservative"]["region"],
        "min_switch_interval_s": record["min_switch_interval_s"],
        "switching": (record.get("switching") or {}).get("kind"),
        "regions": regions,
    }


def export_schedule(record: dict, name: str, fallback: DesignFolder | None, form: str) -> str:
    """A schedule as text in format ``form`` (:data:`EXPORT_FORMATS`); ``ros2-admittance``
    carries the fallback region's gains (the controller has one gain set) and lists the
    schedule in its comment block."""
    plain = plain_schedule(record, name)
    if form == "yaml":
        return yaml_dump(plain)
    if form == "json":
        return json.dumps(plain, indent=2) + "\n"
    if form != "ros2-admittance":
        raise UnknownNameError("--format", form, EXPORT_FORMATS)
    if fallback is None:
        raise ConfigError(f"schedule {name!r} has no designed region: no gains to export")
    lines = [
        f"hrisafe gain schedule {name!r}: verdict {plain['verdict']}; these are the gains of the",
        f"fallback region {plain['fallback']!r} (used while the perception is uncertain).",
        "The schedule (switch the gains with the perceived region, keeping each set at least",
        f"{fmt(plain['min_switch_interval_s'])} s): region: K [N/m], B [N s/m], stop [N]",
    ]
    for region, item in plain["regions"].items():
        if "stiffness_N_per_m" in item:
            lines.append(
                f"  {region}: {item['stiffness_N_per_m'][1]:.1f}, "
                f"{item['damping_N_s_per_m'][1]:.2f}, {fmt(item['stop_threshold_N'])}"
            )
        else:
            lines.append(f"  {region}: {item['action']} ({item['status']})")
    comment = "".join(f"# {line}\n" for line in lines)
    return comment + export_design(fallback, "ros2-admittance")

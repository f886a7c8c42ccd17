"""A design's gains where integrators use them: ros2_controllers' admittance_controller, or plain.

:func:`export_design` writes a controller_manager parameter file for ros2_controllers'
``admittance_controller`` on the Gen3 (:func:`ros2_parameters`: the controller's ``type`` and
``update_rate`` = 1 / the confirmed loop period, the joints and frames of the model file, the
interfaces, the KDL kinematics plugin, the wrench's name and frame, gravity compensation and
the ``admittance`` block, zeta = D / (2 sqrt(K M)); key names, types and bounds from the
controller's ``admittance_controller_parameters.yaml``) with a comment block naming the design,
its verdict and what ROS's controller does differently from the loop hrisafe confirmed (a wrist
force/torque sensor instead of the estimated wrench, no stop, its own inner loop, its law), or
the plain design (:func:`plain_design`) as YAML or JSON. A gain schedule exports as its plain table
(:func:`plain_schedule`), or as its fallback region's ros2 parameters with the schedule listed
in the comment block (:func:`export_schedule`).
"""

from __future__ import annotations

import json
import math
import textwrap

from pydrake.common.yaml import yaml_dump, yaml_load

from hrisafe.defaults import CONTROL_PERIOD
from hrisafe.errors import ConfigError, UnknownNameError
from hrisafe.formatting import fmt
from hrisafe.models.gen3 import kinematic_chain
from hrisafe.optimization.design.design_io import DesignFolder

#: Formats of :func:`export_design`.
EXPORT_FORMATS = ("ros2-admittance", "yaml", "json")
#: The file each format is written to in ``hrisafe export``'s default folder.
EXPORT_FILES = {
    "ros2-admittance": "admittance_controller.yaml",
    "yaml": "design_export.yaml",
    "json": "design_export.json",
}
#: Width of the comment block's lines (after "# ").
COMMENT_WIDTH = 94
#: Node name of the ros2_controllers parameter file.
ROS2_CONTROLLER = "admittance_controller"
#: The controller's plugin class (ros2_controllers, admittance_controller.xml).
ROS2_CONTROLLER_TYPE = "admittance_controller/AdmittanceController"
#: The kinematics plugin the controller loads: KDL from ros-controls' kinematics_interface.
ROS2_KINEMATICS = {
    "plugin_name": "kinematics_interface_kdl/KinematicsInterfaceKDL",
    "plugin_package": "kinematics_interface",
}
#: The name the controller reads the tool wrench under (``<name>/force.x`` ... ``torque.z``).
#: The Gen3 has no wrist force/torque sensor: whatever provides the wrench estimated from the
#: joint torques must export these state interfaces (the comment block says so).
ROS2_WRENCH_NAME = "gen3_estimated_wrench"
#: Interfaces claimed (the controller allows position, velocity and acceleration, and needs
#: the position state): joint positions commanded to the arm's own joint loop.
ROS2_COMMAND_INTERFACES = ["position"]
ROS2_STATE_INTERFACES = ["position", "velocity"]
ROS2_CHAINABLE_INTERFACES = ["position", "velocity"]
#: ``admittance.joint_damping`` [1/s] (ROS subtracts joint_damping x joint velocity from the
#: joint accelerations it integrates; its default is 5). hrisafe's confirmed admittance has no
#: joint-space damping term, so the file sets none.
ROS2_JOINT_DAMPING = 0.0
#: Entries of the rotational axes rx, ry, rz in the ros2 file (mass [kg m^2], damping ratio
#: [-], stiffness [N m/rad]): placeholders within the controller's bounds. The design has no
#: rotational admittance (the orientation is held by the Cartesian PD), so these axes are left
#: out of ``selected_axes`` and their values are not used.
ROTATIONAL_PLACEHOLDER = {"mass": 1.0, "damping_ratio": 1.0, "stiffness": 1.0}


def control_period(folder: DesignFolder) -> float:
    """The loop period [s] the design was confirmed at: design.yaml's ``controller.period``, or
    the package's :data:`hrisafe.defaults.CONTROL_PERIOD` when the file sets none."""
    doc = yaml_load(data=folder.design_yaml) or {}
    period = (doc.get("controller") or {}).get("period")
    return CONTROL_PERIOD if period is None else float(period)


def update_rate(period: float) -> int:
    """The controller_manager's ``update_rate`` [Hz] (an integer) running a loop of ``period``.

    Raises:
        ConfigError: 1 / period is not a whole number of hertz (the rate would not be the
            period the gains were confirmed at).
    """
    rate = round(1.0 / period)
    if rate < 1 or abs(1.0 / rate - period) > 1e-12:
        raise ConfigError(
            f"controller.period [s]: ros2's update_rate is a whole number of Hz and "
            f"1 / period must be one; got period = {period!r} s"
        )
    return rate


def damping_ratios(gains: dict) -> list[float]:
    """zeta = D / (2 sqrt(K M)) per translational axis (the ros2 admittance_controller's zeta).

    Raises:
        ConfigError: an axis with K M <= 0 (no damping ratio is defined).
    """
    out = []
    triples = zip(gains["mass"], gains["damping"], gains["stiffness"], strict=True)
    for axis, (m, d, k) in enumerate(triples):
        if not (m > 0.0 and k > 0.0):
            raise ConfigError(
                f"gains of axis {'xyz'[axis]}: the damping ratio D / (2 sqrt(K M)) needs K > 0 "
                f"and M > 0; got K = {k!r} N/m, M = {m!r} kg"
            )
        out.append(float(d) / (2.0 * math.sqrt(float(k) * float(m))))
    return out


def plain_design(folder: DesignFolder, verdict: str | None = None) -> dict:
    """The design itself: name, verdict, request, gains (SI), stop threshold and law.

    ``verdict`` is the folder's as its report gives it (``hrisafe export`` passes it); None:
    the one design.json recorded when it was written.
    """
    d = folder.design
    if verdict is None:
        verdict = _recorded_verdict(d)
    return {
        "design": folder.name,
        "verdict": verdict,
        "region": d.get("region"),
        "table": d.get("table"),
        "force_limit_N": d.get("force_limit_N"),
        "speed_m_s": d.get("speed_m_s"),
        "law": d.get("law"),
        "stop_threshold_N": d.get("stop_threshold_N"),
        "mass_kg": list(d["gains"]["mass"]),
        "damping_N_s_per_m": list(d["gains"]["damping"]),
        "stiffness_N_per_m": list(d["gains"]["stiffness"]),
        "damping_ratio": damping_ratios(d["gains"]),
    }


def ros2_admittance_parameters(folder: DesignFolder) -> dict:
    """The ``admittance`` block of ros2_controllers' admittance_controller for this design.

    Six entries each (x, y, z, rx, ry, rz): the design's M [kg] and K [N/m] on x, y, z with the
    damping ratio zeta = D / (2 sqrt(K M)) that the controller turns back into D; the
    rotational axes not selected (:data:`ROTATIONAL_PLACEHOLDER`).
    """
    g = folder.design["gains"]
    rot = ROTATIONAL_PLACEHOLDER
    return {
        "selected_axes": [True, True, True, False, False, False],
        "mass": [float(v) for v in g["mass"]] + [rot["mass"]] * 3,
        "damping_ratio": damping_ratios(g) + [rot["damping_ratio"]] * 3,
        "stiffness": [float(v) for v in g["stiffness"]] + [rot["stiffness"]] * 3,
        "joint_damping": ROS2_JOINT_DAMPING,
    }


def ros2_parameters(folder: DesignFolder) -> dict:
    """The whole controller_manager parameter file for the Gen3 (as a mapping).

    ``controller_manager``: ``update_rate`` [Hz] = 1 / :func:`control_period` and the
    controller's ``type``; the controller's own parameters: the Gen3's joints and its base and
    tool frames read from the model file (:func:`hrisafe.models.gen3.kinematic_chain`), the
    interfaces, the KDL kinematics plugin, the wrench's name and frame (the flange), control
    and world frames (the base, where hrisafe's admittance axes x, y, z lie; gravity along its
    -z), gravity compensation of a massless tool (hrisafe's model has no payload) and the
    ``admittance`` block (:func:`ros2_admittance_parameters`).
    """
    chain = kinematic_chain()
    rate = update_rate(control_period(folder))
    params = {
        "update_rate": rate,
        "joints": list(chain.joints),
        "command_interfaces": list(ROS2_COMMAND_INTERFACES),
        "state_interfaces": list(ROS2_STATE_INTERFACES),
        "chainable_command_interfaces": list(ROS2_CHAINABLE_INTERFACES),
        "kinematics": {**ROS2_KINEMATICS, "base": chain.base, "tip": chain.tip},
        "ft_sensor": {"name": ROS2_WRENCH_NAME, "frame": {"id": chain.tip}},
        "control": {"frame": {"id": chain.base}},
        "fixed_world_frame": {"frame": {"id": chain.base}},
        "gravity_compensation": {
            "frame": {"id": chain.tip},
            "CoG": {"pos": [0.0, 0.0, 0.0], "force": 0.0},
        },
        "admittance": ros2_admittance_parameters(folder),
    }
    return {
        "controller_manager": {
            "ros__parameters": {
                "update_rate": rate,
                ROS2_CONTROLLER: {"type": ROS2_CONTROLLER_TYPE},
            }
        },
        ROS2_CONTROLLER: {"ros__parameters": params},
    }


def _recorded_verdict(record: dict) -> str:
    return (record.get("assessment") or {}).get("verdict", "not assessed")


def _ros2_comment(folder: DesignFolder, verdict: str | None, campaign: bool | None) -> str:
    d = plain_design(folder, verdict)
    period = control_period(folder)
    threshold = d["stop_threshold_N"]
    relies = bool(folder.design.get("rely_on_stop"))
    layers = [x["name"] for x in folder.design.get("layers") or [] if x.get("holds")]
    if threshold is None:
        stop = "this design assumes no stop (it holds the limit with the stop failed)"
    elif relies and folder.design.get("single_layer"):
        stop = (
            f"this design RELIES on a latched stop at an estimated {fmt(threshold, 'N')}: "
            f"without one the {fmt(d['force_limit_N'], 'N')} limit is not held "
            "(--single-layer)"
        )
    elif relies:
        # design.json ``layers``: each named layer alone holds the limit (single-fault rule).
        stop = (
            f"the latched stop at an estimated {fmt(threshold, 'N')} is one of this design's "
            f"protective layers ({', '.join(layers)}), each of which alone holds the "
            f"{fmt(d['force_limit_N'], 'N')} limit in hrisafe's worst world"
        )
    else:
        stop = f"the confirmed loop also latched a stop at an estimated {fmt(threshold, 'N')}"
    law = (
        "the same law"
        if d["law"] == "tracking"
        else f"not this design's law {d['law']!r}, which damps the admittance velocity itself"
    )
    rate = update_rate(period)
    head = [
        f"hrisafe design {d['design']!r}: verdict {d['verdict']}"
        + ("" if folder.design.get("confirmed") else " (not confirmed in Drake: --no-confirm)")
        + (
            "; no campaign in DESIGN_DIR/campaign (hrisafe verify not run)"
            if campaign is False and str(d["verdict"]).startswith("PASS")
            else ""
        ),
        f"request: {d['region']} ({d['table']}), force limit {fmt(d['force_limit_N'], 'N')}, "
        f"speed {fmt(d['speed_m_s'], 'm/s')}.",
        f"update_rate {rate} Hz: the loop period {fmt(period, 's')} the gains were confirmed "
        "at; at another rate they are not confirmed.",
        "admittance: axes x, y, z in the base frame (control.frame.id): the design's M [kg], "
        "K [N/m] and zeta = D / (2 sqrt(K M)) [-] "
        f"(D = {fmt(d['damping_N_s_per_m'][1], 'N s/m')}); rx, ry, rz are not admittance axes "
        "in this design (the Cartesian PD holds the orientation): not selected, their "
        "entries placeholders.",
        f"joint_damping {ROS2_JOINT_DAMPING:g}: hrisafe's admittance has no joint-space "
        "damping (ROS's default, 5 [1/s], was never confirmed).",
        "gravity_compensation: a massless tool, as hrisafe modelled it; set your tool's CoG "
        "and weight.",
        "What ROS's admittance_controller does differently from the loop hrisafe confirmed:",
    ]
    bullets = [
        "it reads the wrench from a wrist force/torque sensor's state interfaces "
        f"{ROS2_WRENCH_NAME}/force.x ... torque.z, filtered by its own exponential filter "
        "(ft_sensor.filter_coefficient). The Gen3 has no such sensor: hrisafe estimated the "
        "wrench from the joint torques (momentum observer, low-pass, deadband). Something must "
        "export that estimate under this name, and the verdict holds only for an estimate as "
        "good as the one confirmed;",
        f"it has no force stop: {stop};",
        "it integrates the admittance in joint space (KDL Jacobian pseudo-inverse) and "
        "commands joint positions to the arm's own joint loop; hrisafe confirmed a Cartesian PD "
        "through J^T with gravity compensation, commanding joint torques;",
        "its damping acts on the velocity of the admittance offset (hrisafe's 'tracking' "
        f"law): {law}.",
    ]
    lines = [ln for par in head for ln in textwrap.wrap(par, COMMENT_WIDTH)]
    for par in bullets:
        lines += textwrap.wrap(par, COMMENT_WIDTH, initial_indent="- ", subsequent_indent="  ")
    return "".join(f"# {line}\n" for line in lines)


def export_design(
    folder: DesignFolder, fmt: str, verdict: str | None = None, campaign: bool | None = None
) -> str:
    """The design as text in ``fmt`` (:data:`EXPORT_FORMATS`), stating ``verdict``
    (:func:`plain_design`); with ``campaign`` False the ROS 2 file's header also says beside a
    PASS that the folder holds no campaign (None: says nothing of one)."""
    if fmt == "ros2-admittance":
        return _ros2_comment(folder, verdict, campaign) + yaml_dump(ros2_parameters(folder))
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
            item.update(
                mass_kg=list(e["gains"]["mass"]),
                damping_N_s_per_m=list(e["gains"]["damping"]),
                stiffness_N_per_m=list(e["gains"]["stiffness"]),
                damping_ratio=damping_ratios(e["gains"]),
                stop_threshold_N=e["stop_threshold_N"],
                law=e["law"],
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

"""`make bench`: speed of the full scenario stacks against a C++-only floor, measured in one run.

Printed, never asserted (issue 3). For each of ``move_to_position`` and ``clamping`` the whole
stack runs as ``hrisafe simulate`` runs it (``run_scenario``: plant, human model, trajectory,
admittance LinearSystem, Cartesian PD, wrench estimator, stop latch, every logger), for the
scenario's full duration. The floor is the same plant (1 ms SAP, point contact, the Gen3 with its
ActuatorModel) held at home by Drake's C++ ``JointStiffnessController``, no Python in the loop;
it is timed before and after the stacks and the faster (less disturbed) of the two is used.

Also printed: the floor with one clamped SAP contact (what the contact itself costs), the
``move_to_position`` stack with the PD's update and the estimator's Python wrench map idle (the
station's own wiring, loggers, the estimator's C++ chain and dispatch), the stack with the
Python ``ContactSafetyMonitor`` in the loop instead of the C++ stop latch, the per-tick work of
each Python system of the loop (its callback called directly on a live context, without the
framework's dispatch cost), and the
controller-loop breakdown of ``benchmarks/controller_loop.py`` (the PD engineer's).

Targets (issue 3): each stack >= 12x real time, and >= half the floor's realtime factor
(per-tick ratio stack / floor <= 2).

Each stack runs ``--repeats`` times (default 3), interleaved; the median is printed with the runs.

Usage: ``python benchmarks/run.py [--quick] [--repeats N]`` (``--quick``: 3 s windows instead of
full runs).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import JointStiffnessController
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from hrisafe.config import TIME_STEP, load_scenario
from hrisafe.diagrams.simulate import run_scenario, simulate_station
from hrisafe.diagrams.station import JOINT_KD, JOINT_KP, build_station
from hrisafe.models.gen3 import HOME_Q, NUM_JOINTS, ActuatorModel, add_gen3, make_gen3_plant

STACKS = ("move_to_position", "clamping")
TARGET_RTF = 12.0  # [-] issue 3
TARGET_FLOOR_FRACTION = 0.5  # [-] issue 3


def floor_seconds_per_tick(seconds: float = 5.0, pressed: bool = False) -> float:
    """Wall time per 1 ms tick of the floor [s]: the station's plant held at HOME_Q in C++.

    With ``pressed`` the plant also holds the clamping scenario's region (thesis_table_1
    neck_front_larynx, k = 10 N/mm) with its face 2 mm inside the tool tip: the same C++-only
    loop with one SAP contact, to show what the contact itself costs.
    """
    actuator = ActuatorModel()
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=TIME_STEP, contact_model="point"), builder
    )
    gen3 = add_gen3(plant, actuator)
    if pressed:
        from hrisafe.diagrams.human import HumanRegionSpec, add_human
        from hrisafe.diagrams.ik import flange_pose
        from hrisafe.models.gen3 import TOOL_TIP_OFFSET, TOOL_TIP_RADIUS

        p, R = flange_pose(HOME_Q, actuator)
        u = np.array([0.0, -1.0, 0.0])
        face = p + R @ [0.0, 0.0, TOOL_TIP_OFFSET] + (TOOL_TIP_RADIUS - 0.002) * u
        spec = HumanRegionSpec(
            "neck_front_larynx", "thesis_table_1", 10e3, 1.2, "clamping", tuple(face), tuple(u)
        )
        add_human(plant, scene_graph, gen3, spec)
    plant.Finalize()
    plant.SetDefaultPositions(gen3.model_instance, HOME_Q)
    control_plant, _ = make_gen3_plant(actuator)
    holder = builder.AddSystem(JointStiffnessController(control_plant, JOINT_KP, JOINT_KD))
    builder.Connect(
        plant.get_state_output_port(gen3.model_instance), holder.get_input_port_estimated_state()
    )
    builder.Connect(
        holder.get_output_port_actuation(), plant.get_actuation_input_port(gen3.model_instance)
    )
    desired = builder.AddSystem(ConstantVectorSource(np.r_[HOME_Q, np.zeros(NUM_JOINTS)]))
    builder.Connect(desired.get_output_port(), holder.get_input_port_desired_state())
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    simulator.AdvanceTo(0.05)
    t0 = time.perf_counter()
    simulator.AdvanceTo(0.05 + seconds)
    return (time.perf_counter() - t0) / (seconds / TIME_STEP)


def stack_seconds_per_tick(name: str, duration: float | None) -> tuple[float, float, dict]:
    """(wall per tick [s], simulated time [s], summary) of a full ``run_scenario`` run."""
    overrides = [] if duration is None else [f"duration={duration}"]
    result = run_scenario(load_scenario(name, overrides=overrides))
    s = result.summary
    return s["wall_time_s"] / (s["sim_time_s"] / TIME_STEP), s["sim_time_s"], s


def online_monitor_seconds_per_tick(name: str, seconds: float) -> float:
    """The same stack with the Python ContactSafetyMonitor in the loop (not the C++ latch)."""
    cfg = load_scenario(name, overrides=[f"duration={seconds}"])
    station = build_station(cfg, online_monitor=True)
    _, info = simulate_station(station)
    return info["wall_time_s"] / (info["sim_time_s"] / TIME_STEP)


def wiring_seconds_per_tick(name: str, seconds: float = 2.0) -> float:
    """The stack with the Python work removed: the PD's update returns at once and the
    estimator's Python wrench map writes zeros (ports, events and every C++ system, the
    estimator's C++ chain included, stay): the station's own wiring and dispatch cost.
    """
    import hrisafe.systems.cartesian_pd_controller as pd_module
    import hrisafe.systems.external_wrench_estimator as est_module

    pd_update = pd_module.CartesianPdController._update
    map_calc = est_module._WrenchMap._calc
    zeros = np.zeros(6)

    def idle_update(self, context, discrete_state):
        return None

    def idle_calc(self, context, output):
        output.SetFromVector(zeros)

    pd_module.CartesianPdController._update = idle_update
    est_module._WrenchMap._calc = idle_calc
    try:
        cfg = load_scenario(name, overrides=[f"duration={seconds}"])
        _, info = simulate_station(build_station(cfg))
    finally:
        pd_module.CartesianPdController._update = pd_update
        est_module._WrenchMap._calc = map_calc
    return info["wall_time_s"] / (info["sim_time_s"] / TIME_STEP)


def python_work_per_tick(name: str = "clamping", repeats: int = 2000) -> dict[str, float]:
    """Work of each Python callback of the loop [s per call], called directly on a live context:
    the PD's and the monitor's update, the estimator's wrench-map output."""
    from pydrake.systems.framework import BasicVector

    cfg = load_scenario(name, overrides=["duration=1.0"])
    station = build_station(cfg, online_monitor=True)
    simulator = Simulator(station.diagram)
    simulator.Initialize()
    simulator.AdvanceTo(0.5)
    context = simulator.get_context()
    calls = {}
    for key in ("controller", "monitor"):
        system = station.systems[key]
        sub = system.GetMyContextFromRoot(context)
        state = sub.get_discrete_state().Clone()
        calls[f"{type(system).__name__}._update"] = (system._update, sub, state)
    wrench_map = station.systems["estimator"].GetSubsystemByName("wrench_map")
    calls["ExternalWrenchEstimator map"] = (
        wrench_map._calc,
        wrench_map.GetMyContextFromRoot(context),
        BasicVector(6),
    )
    out = {}
    for label, (fn, sub, arg) in calls.items():
        fn(sub, arg)
        t0 = time.perf_counter()
        for _ in range(repeats):
            fn(sub, arg)
        out[label] = (time.perf_counter() - t0) / repeats
    return out


def ipopt_solve_seconds() -> list[float]:
    """Wall time of every IPOPT solve of the thesis request's failed-stop design [s]."""
    from hrisafe.optimization.gain_design import DesignSpec, design_gains

    design_gains(DesignSpec(rely_on_stop=False))  # build the NLP once (CasADi code generation)
    return design_gains(DesignSpec(rely_on_stop=False)).solve_times


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 s windows instead of full runs")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each stack (median)")
    args = parser.parse_args(argv)
    duration = 3.0 if args.quick else None

    floors = [floor_seconds_per_tick()]
    runs: dict[str, list] = {name: [] for name in STACKS}
    for _ in range(args.repeats):
        for name in STACKS:
            runs[name].append(stack_seconds_per_tick(name, duration))
    floors.append(floor_seconds_per_tick())
    floor = min(floors)
    stacks = {}
    for name, rows in runs.items():
        per_ticks = [r[0] for r in rows]
        stacks[name] = (float(np.median(per_ticks)), rows[0][1], per_ticks)

    print("hrisafe bench: 1 ms SAP plant, one process (figures printed, not asserted)")
    print(
        f"floor (plant + C++ JointStiffnessController at home): {floor * 1e6:6.1f} us/tick, "
        f"{TIME_STEP / floor:5.1f}x real time (runs: "
        + ", ".join(f"{f * 1e6:.1f}" for f in floors)
        + " us/tick)"
    )
    print(
        f"{'stack':<18}{'sim [s]':>8}{'us/tick':>9}{'x real':>8}{'/floor':>8}"
        f"{'>=12x':>7}{'>=floor/2':>11}"
    )
    for name, (per_tick, sim, all_runs) in stacks.items():
        rtf = TIME_STEP / per_tick
        ratio = per_tick / floor
        print(
            f"{name:<18}{sim:8.2f}{per_tick * 1e6:9.1f}{rtf:8.1f}{ratio:8.2f}"
            f"{'yes' if rtf >= TARGET_RTF else 'no':>7}"
            f"{'yes' if ratio <= 1 / TARGET_FLOOR_FRACTION else 'no':>11}"
            f"   (median of {len(all_runs)}: " + ", ".join(f"{t * 1e6:.1f}" for t in all_runs) + ")"
        )

    pressed = floor_seconds_per_tick(3.0, pressed=True)
    print(
        f"floor with one clamped SAP contact (C++ only, region pressed 2 mm): "
        f"{pressed * 1e6:.1f} us/tick ({TIME_STEP / pressed:.1f}x real time): the contact "
        f"alone costs {(pressed - floor) * 1e6:.0f} us/tick"
    )
    idle = wiring_seconds_per_tick("move_to_position")
    print(
        f"move_to_position wiring alone (PD update and wrench map idle, 2 s): "
        f"{idle * 1e6:.1f} us/tick = floor + {(idle - floor) * 1e6:.0f} us/tick"
    )
    online = online_monitor_seconds_per_tick("clamping", 3.0)
    print(
        f"clamping with the Python ContactSafetyMonitor in the loop (3 s): "
        f"{online * 1e6:.1f} us/tick ({TIME_STEP / online:.1f}x real time)"
    )
    work = python_work_per_tick()
    print("Python update work per tick (direct calls, no framework dispatch):")
    for key, seconds in work.items():
        print(f"  {key:<28}{seconds * 1e6:7.1f} us")
    solves = ipopt_solve_seconds()
    print(
        f"gain design (failed-stop bound, thesis request): median IPOPT solve "
        f"{np.median(solves) * 1e3:.2f} ms over {len(solves)} solves (target < 1 s)"
    )

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    try:
        import controller_loop
    except ImportError:
        return 0
    print("controller loop at home (benchmarks/controller_loop.py, median of 3 x 2 s):")
    rows = controller_loop.measure(seconds=2.0, repeats=3)
    for config, row in rows.items():
        print(
            f"  {config:<16}{row['us_per_tick']:7.1f} us/tick {row['realtime_factor']:6.1f}x "
            f"real time, {row['ratio_to_floor']:.2f} x its floor"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())

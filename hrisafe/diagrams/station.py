"""The simulation station: Gen3 plant, human contact model, controllers and loggers in one Diagram.

:func:`build_station` turns a :class:`~hrisafe.config.ScenarioConfig` into a Drake ``Diagram``.
The plant is the scenario's ``plant`` section (Drake's ``MultibodyPlantConfig``); the
controllers run at ``controller.period`` (default 1 ms, the arm's 1 kHz loop).

* Cartesian task (``task: cartesian``; thesis sections 6.1-6.2): the admittance filter, the
  Cartesian PD, the wrench estimator and the stop latch, as one compiled kernel
  (:class:`~hrisafe.systems.loop_kernels.CartesianLoop`, ``kernels="auto"`` with a C compiler)
  or as their Drake systems (``kernels="off"``), with the same laws, states and update times.
  The stop is :func:`~hrisafe.diagrams.cartesian_loop.stop_latch` (latched the first tick
  |F_hat| > ``safety.stop_threshold``), or the Python ``ContactSafetyMonitor`` with
  ``online_monitor=True``.
* Joint task (``task: joint_admittance``; thesis section 5.1): Drake's C++
  ``JointStiffnessController`` tracks the :class:`JointAdmittanceController`'s desired state
  (joint 6 compliant, the others held), fed the estimated external joint torque.
* Ground truth (the contact force, the person's push, the body region's own force) comes from
  C++ ports only; every signal is logged at ``cfg.log_period`` through one shared sink
  (:attr:`Station.loggers`).

The data flow per tick is in docs/design.md, section "The station"; the logged signals, their
sizes and units in docs/outputs.md, section "Logged signals".
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.systems.framework import DiagramBuilder, OutputPort

from hrisafe.codegen import kernels_enabled
from hrisafe.config import ScenarioConfig
from hrisafe.diagrams.cartesian_loop import add_push, wire_cartesian
from hrisafe.diagrams.human import HumanRegionSpec, add_contact_force_output, add_human
from hrisafe.diagrams.ik import flange_pose, solve_flange_position
from hrisafe.diagrams.joint_task import wire_joint_task
from hrisafe.diagrams.link_placement import place_link_region
from hrisafe.diagrams.placement import (
    approach_direction,
    check_region_on_path,
    face_point,
    region_spec,
    tip_start,
)
from hrisafe.diagrams.station_parts import (
    Station,
    apply_generalized_forces,
    log_signal,
    sum_forces,
)
from hrisafe.models.gen3 import HOME_Q
from hrisafe.models.gen3.links import TOOL
from hrisafe.models.world import add_world_gen3


def _placed_region(cfg: ScenarioConfig, q0, R0, u) -> HumanRegionSpec:
    """The region of ``cfg.human`` on the tool's path, or across its link point's path."""
    if cfg.human.link == TOOL:
        check_region_on_path(cfg, R0, u)
        return region_spec(cfg, u, face_point(cfg, u, tip_start(cfg, R0)))
    if cfg.task != "cartesian":
        check_region_on_path(cfg, R0, u)  # the same error: the arm must move to meet it
    placed = place_link_region(cfg, q0, R0)
    return region_spec(cfg, placed.approach, placed.face_point, placed.box_size)


def build_station(
    cfg: ScenarioConfig,
    *,
    meshcat=None,
    online_monitor: bool = False,
    kernels: str | None = None,
    prebuild: Callable[[DiagramBuilder, Station], None] | None = None,
    build: bool = True,
) -> Station:
    """Build the scenario's diagram (see the module docstring).

    Runs no Drake simulation: it builds the Drake diagram (plant, controllers, loggers); a
    simulator advances it (:func:`hrisafe.run_scenario`).

    The station is open to extension before ``Build()``: ``prebuild(builder, station)`` is
    called with every system added and wired (add loggers or systems, connect them to
    ``station.ports`` / ``station.systems``); or ``build=False`` returns the station open,
    with ``station.builder``, and ``station.build()`` finishes it. The command line uses the
    closed form.

    Args:
        cfg: a validated scenario (``hrisafe.config.load_scenario``).
        meshcat: optional ``pydrake.geometry.Meshcat``; adds a ``MeshcatVisualizer`` (for replays).
        online_monitor: put the Python ``ContactSafetyMonitor`` in the loop (its online
            ``contact_type`` / ``within_limit`` are then logged too). Default: the C++
            :func:`stop_latch` with the same stop law (measured ~15 us/tick cheaper); the run's
            contact classification is then made from the log by ``classify_contact``.
        kernels: ``auto``, ``on`` or ``off`` (default ``$HRISAFE_KERNELS`` or ``auto``): run the
            Cartesian PD and the estimator as one compiled kernel (:class:`CartesianLoop`)
            instead of their Python systems; same results to rounding (``hrisafe.codegen``).
        prebuild: called as ``prebuild(builder, station)`` just before ``Build()``.
        build: False returns the station open (``station.diagram`` None until
            ``station.build()``).

    Returns:
        The :class:`Station`.

    Raises:
        ParameterError: an unreachable start (or goal), a region off the tool's path, a region
            without an effective mass.
    """
    cfg.validate()
    R_home = flange_pose(HOME_Q, cfg.actuator)[1]
    if cfg.task == "cartesian":
        q0 = solve_flange_position(cfg.trajectory.start, seed=HOME_Q, R_target=R_home)
        if np.linalg.norm(np.subtract(cfg.trajectory.goal, cfg.trajectory.start)) > 1e-9:
            solve_flange_position(
                cfg.trajectory.goal, seed=q0, R_target=R_home, key="trajectory.goal"
            )
    else:
        q0 = HOME_Q.copy()
    p0, R0 = flange_pose(q0, cfg.actuator)
    u = approach_direction(cfg)

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(cfg.plant.multibody_plant_config(), builder)
    gen3 = add_world_gen3(plant, cfg.actuator, cfg.world)  # the true arm; controllers: the model
    human = None
    if cfg.human.mode != "none":
        human = add_human(plant, scene_graph, gen3, _placed_region(cfg, q0, R0, u))
        if cfg.human.link != TOOL:
            u = human.approach  # the link point's direction of motion
    plant.Finalize()
    plant.SetDefaultPositions(gen3.model_instance, q0)
    station = Station(cfg, None, plant, scene_graph, gen3, q0, human, approach=u, start_position=p0)

    truth_sources: list[OutputPort] = []
    if human is not None:
        body_force = add_contact_force_output(builder, plant, human)
        truth_sources.append(body_force)
        log_signal(builder, station, "body_force", body_force)
        log_signal(
            builder, station, "human_state", plant.get_state_output_port(human.model_instance)
        )
    if cfg.task == "cartesian":
        push = add_push(builder, station)
        if push is not None:
            truth_sources.append(push.force_output)
        wire_cartesian(builder, station, R0, online_monitor, kernels_enabled(kernels))
    else:
        wire_joint_task(builder, station)
    apply_generalized_forces(builder, station)
    truth = sum_forces(builder, truth_sources)
    log_signal(builder, station, "contact_force", truth)
    log_signal(
        builder,
        station,
        "contact_joint_torque",
        plant.get_generalized_contact_forces_output_port(gen3.model_instance),
    )
    log_signal(builder, station, "robot_state", plant.get_state_output_port(gen3.model_instance))
    if meshcat is not None:
        params = MeshcatVisualizerParams()
        params.publish_period = 1.0 / 32.0
        station.systems["visualizer"] = MeshcatVisualizer.AddToBuilder(
            builder, scene_graph, meshcat, params
        )
    station.builder = builder
    if prebuild is not None:
        prebuild(builder, station)
    return station.build() if build else station

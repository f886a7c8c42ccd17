"""The simulation station: Gen3 plant, human contact model, controllers and loggers in one Diagram.

:func:`build_station` turns a :class:`~hrisafe.config.ScenarioConfig` into a Drake ``Diagram``.
The plant is the scenario's ``plant`` section (Drake's ``MultibodyPlantConfig``; default discrete
at 1 ms with SAP's ``lagged`` approximation and point contact); the controllers run at
``TIME_STEP`` = 1 ms, the arm's 1 kHz loop.

Cartesian task (``task: cartesian``; thesis sections 6.1-6.2). With a C compiler (the default
``kernels="auto"``) the admittance filter, the PD, the estimator and the stop latch below run as
one compiled kernel, :class:`~hrisafe.systems.loop_kernels.CartesianLoop`, with the same laws,
states and update times; without one (or with ``kernels="off"``) as these systems, the
reference. Data flow per tick::

    TrajectorySource (C++) --[p_d; v_d]--> Mux --> admittance LinearSystem (C++) --> Demux
          ^ cartesian_line                  ^ F_hat                   p_adm, v_adm |
          |                                 |                                      v
    ExternalWrenchEstimator (C++, Py map) <--bus-- CartesianPdController (Py) --tau--> plant
          | F_hat                              ^ stop                             |
          +--> stop latch (C++) ---------------+            q, v <----------------+

* The PD controller computes the kinematics once per tick and publishes the robot sample bus
  from discrete state; the estimator reads it (no second kinematics pass); the estimator's
  dynamics are Drake C++ systems (``InverseDynamics`` residual, hold and filter), only its map
  to the tool wrench is Python.
* The admittance filter runs as the C++ ``LinearSystem`` of
  :meth:`AdmittanceFilter.as_linear_system`.
* Ground truth comes from C++ ports only: the region's generalized contact force (times -u, see
  :mod:`hrisafe.diagrams.human`), the person's push (:class:`HumanPush` output, plus a C++
  ``Adder``), and the arm's generalized contact forces (external joint torque of the contact).
* Loggers are C++ ``VectorLogSink`` s at ``cfg.log_period``.
* The 35 N stop is :func:`stop_latch`, a C++ ``SymbolicVectorSystem`` with the stop law of
  ``ContactSafetyMonitor`` (latched the first tick |F_hat| > ``safety.stop_threshold``); the Python
  monitor itself costs ~14 us/tick of work (``make bench``) and can be put in the loop with
  ``build_station(..., online_monitor=True)``. Contact classification (transient /
  quasi-static) is made from the log with ``classify_contact``
  (:mod:`hrisafe.models.contact_classification`).

Joint task (``task: joint_admittance``; thesis section 5.1): Drake's C++
``JointStiffnessController`` tracks the desired state of the :class:`JointAdmittanceController`
(joint 6 compliant, the others held); a person's torque on the joint enters the plant's applied
generalized force (C++ ``TrajectorySource``); a :class:`RobotSampler` and the estimator give the
controller the external joint torque, as the arm's joint torque sensors would.

Signals logged (:attr:`Station.loggers`, all at ``cfg.log_period``; a logger at t shows what
its input holds just before the updates at t):

==============================  ====  ==============================================
``desired_position``            3     trajectory p_d [m]
``admittance_position``         3     admittance reference p_adm [m]
``actual_position``             3     flange p_WE [m], from the bus (sampled at t - dt)
``contact_force``               3     ground-truth force on the tool, W [N]
``estimated_force``             3     estimator's force on the tool, W [N]
``joint_torque``                7     torque command [N m]
``robot_state``                 14    [q; v] [rad; rad/s]
``contact_joint_torque``        7     ground-truth joint torque of the contact [N m]
``estimated_joint_torque``      7     estimator's external joint torque [N m]
``stop``                        1     latched safety stop (0/1)
``push_force``                  3     the person's push [N] (when a push is configured)
``body_force``                  3     the body region's force on the tool alone, W [N] (with a
                                      region): what ISO/TS 15066 limits (contact_force minus
                                      the push)
``human_state``                 2     region displacement s [m], rate [m/s] (with a region)
``joint_desired_state``         14    joint task: desired [q; v]
``joint_stiffness``             1     joint task: K(t) [N m/rad]
``push_torque``                 7     joint task: the person's torque on the joints [N m]
==============================  ====  ==============================================
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.math import RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.symbolic import MakeVectorVariable, if_then_else
from pydrake.symbolic import max as symbolic_max
from pydrake.systems.controllers import JointStiffnessController
from pydrake.systems.framework import Diagram, DiagramBuilder, InputPort, OutputPort
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    Demultiplexer,
    MatrixGain,
    Multiplexer,
    SymbolicVectorSystem,
    TrajectorySource,
    VectorLogSink,
    ZeroOrderHold,
)
from pydrake.trajectories import PiecewisePolynomial

from hrisafe.codegen import kernels_enabled
from hrisafe.config import ScenarioConfig
from hrisafe.diagrams.human import Human, HumanRegionSpec, add_contact_force_output, add_human
from hrisafe.diagrams.ik import flange_pose, solve_flange_position
from hrisafe.diagrams.sensing import (
    add_joint_friction,
    encoder_sensor,
    measured_signal,
    torque_sensor,
)
from hrisafe.errors import ParameterError
from hrisafe.models.gen3 import (
    HOME_Q,
    NUM_JOINTS,
    TOOL_TIP_OFFSET,
    TOOL_TIP_RADIUS,
    Gen3,
    make_gen3_plant,
)
from hrisafe.models.world import add_world_gen3
from hrisafe.thesis.constants import TIME_STEP

#: Approach direction used when the task does not move the tool (thesis: the person and the
#: motion are along Y; the tool moves along -y in section 6.2).
DEFAULT_APPROACH = (0.0, -1.0, 0.0)

#: Joint task: gains of Drake's JointStiffnessController [N m/rad] and [N m s/rad].
#: ASSUMPTION: a stiff joint-space position loop (the thesis's "high-gain position controller"
#: of section 5.1); kd gives a damping ratio near 1 for the link inertias at home.
JOINT_KP = np.array([1000.0, 1000.0, 1000.0, 1000.0, 200.0, 200.0, 200.0])
JOINT_KD = np.array([40.0, 40.0, 40.0, 40.0, 5.0, 5.0, 5.0])


@dataclass
class Station:
    """A built scenario diagram and handles into it.

    Attributes:
        config: the scenario it was built from.
        diagram: the Diagram.
        plant, scene_graph: the MultibodyPlant and its SceneGraph.
        gen3: the arm's handles; ``q0`` [rad] its initial configuration (also the plant's default).
        human: the body-region handles, or ``None``.
        systems: the loop's systems by name. Cartesian task: ``trajectory``, ``admittance``
            (the C++ LinearSystem), ``controller``, ``estimator``, ``monitor`` (the stop latch,
            or the ContactSafetyMonitor with ``online_monitor``), ``push`` (with a push); also
            ``admittance_filter``, the ``AdmittanceFilter`` whose matrices the LinearSystem
            runs (not itself in the diagram). Joint task: ``joint_controller``,
            ``joint_admittance``, ``sampler``, ``estimator``, ``push_torque``.
        loggers: ``VectorLogSink`` s by signal name (module docstring).
        ports: the output port each logged signal comes from, by the same names (connect
            your own systems to them before the diagram is built).
        approach: unit approach direction u [-].
        start_position: flange p_WE at ``q0`` [m].
        builder: the ``DiagramBuilder`` while the station is open (``build_station(...,
            build=False)``); None once :meth:`build` has made ``diagram``.
    """

    config: ScenarioConfig
    diagram: Diagram
    plant: MultibodyPlant
    scene_graph: SceneGraph
    gen3: Gen3
    q0: np.ndarray
    human: Human | None
    systems: dict = field(default_factory=dict)
    loggers: dict = field(default_factory=dict)
    ports: dict = field(default_factory=dict)
    approach: np.ndarray = field(default_factory=lambda: np.array(DEFAULT_APPROACH))
    start_position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    generalized_forces: list = field(default_factory=list)  # joint-torque sources [N m]
    builder: DiagramBuilder | None = None

    def log_names(self) -> list[str]:
        """Names of the logged signals."""
        return list(self.loggers)

    def build(self) -> Station:
        """Build the open station's diagram (after adding your own systems); returns self."""
        if self.builder is None:
            raise ParameterError("the station is already built (build_station(..., build=True))")
        self.diagram = self.builder.Build()
        self.diagram.set_name(f"station_{self.config.name}")
        self.builder = None
        return self


def approach_direction(cfg: ScenarioConfig) -> np.ndarray:
    """Unit direction of the tool's motion: goal - start, or -y when the tool does not move."""
    d = np.asarray(cfg.trajectory.goal, dtype=float) - np.asarray(cfg.trajectory.start)
    n = float(np.linalg.norm(d))
    if cfg.task != "cartesian" or n < 1e-9:
        return np.array(DEFAULT_APPROACH)
    return d / n


def region_spec(cfg: ScenarioConfig, approach: np.ndarray) -> HumanRegionSpec:
    """The body region of ``cfg.human`` as a :class:`HumanRegionSpec` (table values in SI)."""
    from hrisafe.models.body_regions import load_region

    h = cfg.human
    region = load_region(h.region, h.table)
    if region.effective_mass is None:
        raise ParameterError(
            f"human.region {h.region!r} ({h.table}) has no effective mass; choose a region "
            "with one (ISO/TS 15066 Table A.3)"
        )
    return HumanRegionSpec(
        name=region.name,
        table=region.table,
        stiffness=region.spring_constant * h.stiffness_scale,
        mass=region.effective_mass * h.mass_scale,
        mode=h.mode,
        surface_point=tuple(face_point(cfg)),
        approach=tuple(_tilted(approach, h.approach_angle)),
    )


def face_point(cfg: ScenarioConfig) -> np.ndarray:
    """The point of the face the tool meets: ``human.position`` + ``contact_offset`` [m]."""
    return np.add(cfg.human.position, cfg.human.contact_offset)


def _tilted(u: np.ndarray, angle: float) -> np.ndarray:
    """``u`` turned by ``angle`` [rad] about the world z axis (the face's approach angle)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ np.asarray(u, dtype=float)


def _check_region_on_path(cfg: ScenarioConfig, R_WE: np.ndarray, u: np.ndarray) -> None:
    """The tool tip must start clear of the region's face and meet it on its way (or at rest)."""
    from hrisafe.diagrams.human import BOX_SIZE

    if cfg.task != "cartesian":
        raise ParameterError(
            f"human.mode {cfg.human.mode!r} needs task 'cartesian' (the tool must move to meet "
            f"the region); got task {cfg.task!r}"
        )
    tip = R_WE @ np.array([0.0, 0.0, TOOL_TIP_OFFSET])  # [m] flange -> tool-tip centre, in W
    start = np.asarray(cfg.trajectory.start) + tip
    goal = np.asarray(cfg.trajectory.goal) + tip
    face = face_point(cfg)
    gap = float((face - start) @ u) - TOOL_TIP_RADIUS  # [m] along u, before contact
    if gap <= 0.0:
        raise ParameterError(
            f"human.position {face.tolist()} must lie ahead of the tool tip along the approach "
            f"direction {np.round(u, 3).tolist()}; the tool tip starts {-gap:.4f} m inside it"
        )
    travel = float((goal - start) @ u)  # [m]
    lateral = (start + gap * u) - face
    lateral -= (lateral @ u) * u
    half = 0.5 * min(BOX_SIZE[1], BOX_SIZE[2])
    if travel < gap or float(np.linalg.norm(lateral)) > half:
        raise ParameterError(
            f"human.position {face.tolist()} is not on the tool's path: the tool tip travels "
            f"{travel:.4f} m along {np.round(u, 3).tolist()} and would need {gap:.4f} m, "
            f"{float(np.linalg.norm(lateral)):.4f} m beside the face centre (face half-width "
            f"{half:g} m)"
        )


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
        _check_region_on_path(cfg, R0, u)
        human = add_human(plant, scene_graph, gen3, region_spec(cfg, u))
    plant.Finalize()
    plant.SetDefaultPositions(gen3.model_instance, q0)
    station = Station(cfg, None, plant, scene_graph, gen3, q0, human, approach=u, start_position=p0)

    truth_sources: list[OutputPort] = []
    if human is not None:
        body_force = add_contact_force_output(builder, plant, human)
        truth_sources.append(body_force)
        _log(builder, station, "body_force", body_force)
        _log(builder, station, "human_state", plant.get_state_output_port(human.model_instance))
    if cfg.task == "cartesian":
        push = _add_push(builder, station)
        if push is not None:
            truth_sources.append(push.force_output)
        _wire_cartesian(builder, station, R0, online_monitor, kernels_enabled(kernels))
    else:
        _wire_joint_task(builder, station)
    _apply_generalized_forces(builder, station)
    truth = _sum(builder, truth_sources)
    _log(builder, station, "contact_force", truth)
    _log(
        builder,
        station,
        "contact_joint_torque",
        plant.get_generalized_contact_forces_output_port(gen3.model_instance),
    )
    _log(builder, station, "robot_state", plant.get_state_output_port(gen3.model_instance))
    if meshcat is not None:
        from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams

        params = MeshcatVisualizerParams()
        params.publish_period = 1.0 / 32.0
        station.systems["visualizer"] = MeshcatVisualizer.AddToBuilder(
            builder, scene_graph, meshcat, params
        )
    station.builder = builder
    if prebuild is not None:
        prebuild(builder, station)
    return station.build() if build else station


# ----------------------------------------------------------------------------------------------
# Pieces


def _log(builder: DiagramBuilder, station: Station, name: str, port: OutputPort) -> VectorLogSink:
    sink = builder.AddNamedSystem(
        f"log_{name}", VectorLogSink(port.size(), station.config.log_period)
    )
    builder.Connect(port, sink.get_input_port())
    station.loggers[name] = sink
    station.ports[name] = port
    return sink


def _sum(builder: DiagramBuilder, ports: list[OutputPort]) -> OutputPort:
    if not ports:
        return builder.AddNamedSystem(
            "no_contact", ConstantVectorSource(np.zeros(3))
        ).get_output_port()
    if len(ports) == 1:
        return ports[0]
    adder = builder.AddNamedSystem("contact_force_sum", Adder(len(ports), 3))
    for i, p in enumerate(ports):
        builder.Connect(p, adder.get_input_port(i))
    return adder.get_output_port()


def _add_push(builder: DiagramBuilder, station: Station):
    from hrisafe.systems.human_push import HumanPush

    p = station.config.push
    if p.profile == "none":
        return None
    ee_body = station.gen3.end_effector_frame.body()
    push = builder.AddNamedSystem(
        "push",
        HumanPush(
            p.profile,
            p.force,
            p.start,
            p.duration,
            ee_body.index(),
            p_BoBq_B=[0.0, 0.0, TOOL_TIP_OFFSET],
            time_step=TIME_STEP,
        ),
    )
    builder.Connect(
        push.spatial_forces_output, station.plant.get_applied_spatial_force_input_port()
    )
    station.systems["push"] = push
    _log(builder, station, "push_force", push.force_output)
    return push


def _apply_generalized_forces(builder: DiagramBuilder, station: Station) -> None:
    """Sum what acts on the joints besides the actuators (a person's joint torque, the world's
    joint friction) into the plant's applied generalized force input."""
    sources = list(station.generalized_forces)
    if station.config.world.has_coulomb_friction():
        sources.append(add_joint_friction(builder, station.gen3, station.config.world))
    if not sources:
        return
    port = sources[0]
    if len(sources) > 1:
        adder = builder.AddNamedSystem("generalized_force_sum", Adder(len(sources), port.size()))
        for i, source in enumerate(sources):
            builder.Connect(source, adder.get_input_port(i))
        port = adder.get_output_port()
    builder.Connect(port, station.plant.get_applied_generalized_force_input_port())


def _measured_state(builder: DiagramBuilder, station: Station) -> OutputPort:
    """The joint state [q; v] as the arm's encoders report it (``sensing``)."""
    cfg = station.config
    return measured_signal(
        builder,
        station.plant.get_state_output_port(station.gen3.model_instance),
        name="state",
        initial=np.concatenate([station.q0, np.zeros(NUM_JOINTS)]),
        sensing=cfg.sensing,
        sensor=encoder_sensor(cfg.sensing),
        seed=cfg.seed,
        time_step=TIME_STEP,
    )


def _measured_torque(
    builder: DiagramBuilder, station: Station, applied: OutputPort, initial=None
) -> OutputPort:
    """The applied joint torque as the joint torque sensors report it (``sensing``); before
    the first sample the latency line holds ``initial`` (default: the value of ``applied`` in
    its system's default context, the command the controller starts with)."""
    cfg = station.config
    if initial is None and cfg.sensing.latency_steps > 0:
        initial = applied.Eval(applied.get_system().CreateDefaultContext())
    return measured_signal(
        builder,
        applied,
        name="torque",
        initial=initial,
        sensing=cfg.sensing,
        sensor=torque_sensor(cfg.sensing),
        seed=cfg.seed,
        time_step=TIME_STEP,
    )


def _selector(rows: slice, size: int) -> np.ndarray:
    S = np.zeros((rows.stop - rows.start, size))
    S[np.arange(rows.stop - rows.start), np.arange(rows.start, rows.stop)] = 1.0
    return S


def _make_estimator(cfg: ScenarioConfig, initial_state: np.ndarray, initial_torque=None):
    """The estimator of ``cfg``, its sample hold starting from the initial (state, torque)."""
    from hrisafe.systems.external_wrench_estimator import ExternalWrenchEstimator

    return ExternalWrenchEstimator(
        actuator=cfg.actuator,
        initial_state=initial_state,
        initial_torque=initial_torque,
        **_estimator_settings(cfg),
    )


def _estimator_settings(cfg: ScenarioConfig) -> dict:
    e = cfg.estimator
    return dict(
        gain=e.gain,
        noise_std=e.noise_std,
        bias=e.bias,
        cutoff_hz=e.cutoff_hz,
        deadband=e.deadband,
        seed=cfg.seed,
    )


def stop_latch(force_limit: float, time_step: float = TIME_STEP) -> SymbolicVectorSystem:
    """The thesis's force stop as a C++ system: s_{k+1} = max(s_k, [|F_k| > force_limit]).

    The same law as ``ContactSafetyMonitor``'s ``stop`` output (latched 0/1 the first tick the
    force magnitude passes ``force_limit`` [N], served from discrete state), without a Python
    callback on the 1 kHz loop. Input: the force (3) [N]; output: stop (1).
    """
    stop = MakeVectorVariable(1, "stop")
    force = MakeVectorVariable(3, "force")
    limit2 = float(force_limit) ** 2  # [N^2]
    norm2 = force[0] * force[0] + force[1] * force[1] + force[2] * force[2]  # [N^2]
    latch = symbolic_max(stop[0], if_then_else(norm2 > limit2, 1.0, 0.0))
    return SymbolicVectorSystem(
        state=stop, input=force, dynamics=[latch], output=stop, time_period=time_step
    )


@dataclass(frozen=True)
class _CartesianLoop:
    """The ports of the Cartesian loop (admittance filter, PD, estimator, stop latch), whichever
    systems compute them.

    Attributes:
        robot_state: the measured [q; v] input.
        stop: the PD's stop input still to be wired (``None`` when it obeys the latch inside).
        joint_torque, robot_sample: the PD's command and bus.
        external_force, external_joint_torque: the estimator's outputs.
        admittance_position: the admittance filter's p [m].
        latch: the stop latch's output (0/1).
        systems: handles for :attr:`Station.systems`.
    """

    robot_state: InputPort
    stop: InputPort | None
    joint_torque: OutputPort
    robot_sample: OutputPort
    external_force: OutputPort
    external_joint_torque: OutputPort
    admittance_position: OutputPort
    latch: OutputPort
    systems: dict


@dataclass(frozen=True)
class _LoopInputs:
    """What the loop tracks: the trajectory's [p_d; v_d], the desired orientation, the filter,
    the initial state (14), and whether the PD obeys the stop latch."""

    reference: OutputPort
    orientation: OutputPort
    admittance: object  # AdmittanceFilter
    x0: np.ndarray
    obey_latch: bool


def _pd_gains(cfg: ScenarioConfig, q_posture: np.ndarray) -> dict:
    pd_cfg = cfg.cartesian_pd
    return dict(
        kp_position=pd_cfg.kp_position,
        kp_orientation=pd_cfg.kp_orientation,
        kd_position=pd_cfg.kd_position,
        kd_orientation=pd_cfg.kd_orientation,
        nullspace=pd_cfg.nullspace,
        q_posture=q_posture,
    )


def _add_python_loop(
    builder: DiagramBuilder, station: Station, inputs: _LoopInputs
) -> _CartesianLoop:
    """The reference: the admittance ``LinearSystem``, the Python ``CartesianPdController``,
    the ``ExternalWrenchEstimator`` (its dynamics in C++; it reads the PD's command as its
    measured torque) and the C++ :func:`stop_latch`."""
    from hrisafe.systems.cartesian_pd_controller import CartesianPdController

    cfg = station.config
    linear = builder.AddNamedSystem("admittance", inputs.admittance.as_linear_system())
    mux = builder.AddNamedSystem("admittance_input", Multiplexer([6, 3]))
    demux = builder.AddNamedSystem("admittance_output", Demultiplexer([3, 3, 3]))
    builder.Connect(inputs.reference, mux.get_input_port(0))
    builder.Connect(mux.get_output_port(0), linear.get_input_port())
    builder.Connect(linear.get_output_port(), demux.get_input_port(0))
    pd = builder.AddNamedSystem(
        "controller",
        CartesianPdController(
            actuator=cfg.actuator,
            time_step=TIME_STEP,
            initial_state=inputs.x0,
            **_pd_gains(cfg, station.q0),
        ),
    )
    builder.Connect(demux.get_output_port(0), pd.GetInputPort("desired_position"))
    builder.Connect(demux.get_output_port(1), pd.GetInputPort("desired_velocity"))
    builder.Connect(inputs.orientation, pd.GetInputPort("desired_orientation"))
    # The PD starts with the gravity compensation at x0, the estimator's default torque.
    estimator = builder.AddNamedSystem("estimator", _make_estimator(cfg, inputs.x0))
    builder.Connect(pd.GetOutputPort("robot_sample"), estimator.GetInputPort("robot_sample"))
    builder.Connect(
        _measured_torque(builder, station, pd.GetOutputPort("joint_torque")),
        estimator.GetInputPort("joint_torque"),
    )
    force_hat = estimator.GetOutputPort("external_force")
    builder.Connect(force_hat, mux.get_input_port(1))
    latch = builder.AddNamedSystem("monitor", stop_latch(cfg.safety.stop_threshold))
    builder.Connect(force_hat, latch.get_input_port())
    stop = pd.GetInputPort("stop")
    if inputs.obey_latch:
        builder.Connect(latch.get_output_port(), stop)
    return _CartesianLoop(
        robot_state=pd.GetInputPort("robot_state"),
        stop=None if inputs.obey_latch else stop,
        joint_torque=pd.GetOutputPort("joint_torque"),
        robot_sample=pd.GetOutputPort("robot_sample"),
        external_force=force_hat,
        external_joint_torque=estimator.GetOutputPort("external_joint_torque"),
        admittance_position=demux.get_output_port(0),
        latch=latch.get_output_port(),
        systems={
            "admittance": linear,
            "controller": pd,
            "estimator": estimator,
            "monitor": latch,
        },
    )


def _add_loop_kernel(
    builder: DiagramBuilder, station: Station, inputs: _LoopInputs
) -> _CartesianLoop:
    """The same laws as :func:`_add_python_loop` in one compiled kernel (``CartesianLoop``);
    its measured joint torque is its own command, as the Python estimator reads it."""
    from hrisafe.systems.cartesian_pd_controller import PdGains
    from hrisafe.systems.loop_kernels import CartesianLoop, EstimatorSettings

    cfg = station.config
    loop = builder.AddNamedSystem(
        "loop",
        CartesianLoop(
            cfg.actuator,
            gains=PdGains.resolve(**_pd_gains(cfg, station.q0)),
            estimator=EstimatorSettings(**_estimator_settings(cfg)),
            admittance=inputs.admittance,
            force_limit=cfg.safety.stop_threshold,
            stop_from_latch=inputs.obey_latch,
            time_step=TIME_STEP,
            initial_state=inputs.x0,
        ),
    )
    builder.Connect(inputs.reference, loop.GetInputPort("reference"))
    builder.Connect(inputs.orientation, loop.GetInputPort("desired_orientation"))
    builder.Connect(
        _measured_torque(builder, station, loop.GetOutputPort("joint_torque")),
        loop.GetInputPort("measured_joint_torque"),
    )
    stop = loop.GetInputPort("stop")
    if inputs.obey_latch:  # the stop input is not read; it still needs a value
        idle = builder.AddNamedSystem("stop_input_unused", ConstantVectorSource(np.zeros(1)))
        builder.Connect(idle.get_output_port(), stop)
    adm = builder.AddNamedSystem("admittance_output", Demultiplexer([3, 3, 3]))
    builder.Connect(loop.GetOutputPort("admittance_output"), adm.get_input_port(0))
    return _CartesianLoop(
        robot_state=loop.GetInputPort("robot_state"),
        stop=None if inputs.obey_latch else stop,
        joint_torque=loop.GetOutputPort("joint_torque"),
        robot_sample=loop.GetOutputPort("robot_sample"),
        external_force=loop.GetOutputPort("external_force"),
        external_joint_torque=loop.GetOutputPort("external_joint_torque"),
        admittance_position=adm.get_output_port(0),
        latch=loop.GetOutputPort("stop"),
        systems={"admittance": loop, "controller": loop, "estimator": loop, "monitor": loop},
    )


def _wire_cartesian(
    builder: DiagramBuilder,
    station: Station,
    R0: np.ndarray,
    online_monitor: bool,
    use_kernels: bool,
) -> None:
    from hrisafe.systems.admittance_filter import AdmittanceFilter
    from hrisafe.systems.contact_safety_monitor import ContactSafetyMonitor
    from hrisafe.systems.robot_sample import SAMPLE
    from hrisafe.systems.trajectories import cartesian_line

    cfg, plant, gen3 = station.config, station.plant, station.gen3
    t = cfg.trajectory
    line = cartesian_line(t.start, t.goal, t.speed, t.start_time)
    traj = builder.AddNamedSystem("trajectory", TrajectorySource(line, output_derivative_order=1))
    a = cfg.admittance
    admittance = AdmittanceFilter(
        a.mass, a.damping, a.stiffness, law=a.law, time_step=TIME_STEP, initial_position=t.start
    )
    quat = RotationMatrix(R0).ToQuaternion()
    orientation = builder.AddNamedSystem(
        "desired_orientation",
        ConstantVectorSource(np.array([quat.w(), quat.x(), quat.y(), quat.z()])),
    )
    inputs = _LoopInputs(
        reference=traj.get_output_port(),
        orientation=orientation.get_output_port(),
        admittance=admittance,
        x0=np.concatenate([station.q0, np.zeros(NUM_JOINTS)]),
        obey_latch=cfg.safety.stop and not online_monitor,
    )
    loop = (_add_loop_kernel if use_kernels else _add_python_loop)(builder, station, inputs)
    builder.Connect(_measured_state(builder, station), loop.robot_state)
    builder.Connect(loop.joint_torque, plant.get_actuation_input_port(gen3.model_instance))
    force_hat = loop.external_force
    station.systems.update(trajectory=traj, admittance_filter=admittance, **loop.systems)

    stop_port = loop.latch
    if online_monitor:
        region = None
        if cfg.human.mode != "none":
            from hrisafe.models.body_regions import load_region

            region = load_region(cfg.human.region, cfg.human.table)
        monitor = builder.AddNamedSystem(
            "monitor_online",
            ContactSafetyMonitor(
                force_limit=cfg.safety.stop_threshold, region=region, time_step=TIME_STEP
            ),
        )
        builder.Connect(force_hat, monitor.GetInputPort("contact_force"))
        stop_port = monitor.GetOutputPort("stop")
        station.systems["monitor"] = monitor
        _log(builder, station, "monitor_contact_type", monitor.GetOutputPort("contact_type"))
        _log(builder, station, "monitor_within_limit", monitor.GetOutputPort("within_limit"))
    if loop.stop is not None:
        if cfg.safety.stop:
            builder.Connect(stop_port, loop.stop)
        else:
            never = builder.AddNamedSystem("no_stop", ConstantVectorSource(np.zeros(1)))
            builder.Connect(never.get_output_port(), loop.stop)

    desired = builder.AddNamedSystem("desired_split", Demultiplexer([3, 3]))
    builder.Connect(traj.get_output_port(), desired.get_input_port(0))
    _log(builder, station, "desired_position", desired.get_output_port(0))
    _log(builder, station, "admittance_position", loop.admittance_position)
    p_WE = builder.AddNamedSystem(
        "actual_position", MatrixGain(_selector(SAMPLE.p_WE, SAMPLE.size))
    )
    builder.Connect(loop.robot_sample, p_WE.get_input_port())
    _log(builder, station, "actual_position", p_WE.get_output_port())
    _log(builder, station, "estimated_force", force_hat)
    _log(builder, station, "estimated_joint_torque", loop.external_joint_torque)
    _log(builder, station, "joint_torque", loop.joint_torque)
    _log(builder, station, "stop", stop_port)


def _wire_joint_task(builder: DiagramBuilder, station: Station) -> None:
    from hrisafe.systems.joint_admittance_controller import JointAdmittanceController
    from hrisafe.systems.robot_sample import SAMPLE, RobotSampler

    cfg, plant, gen3 = station.config, station.plant, station.gen3
    j = cfg.joint_admittance
    control_plant, _ = make_gen3_plant(cfg.actuator)
    station.systems["control_plant"] = control_plant  # keep alive: the controller refers to it
    holder = builder.AddNamedSystem(
        "joint_controller", JointStiffnessController(control_plant, JOINT_KP, JOINT_KD)
    )
    admittance = builder.AddNamedSystem(
        "joint_admittance",
        JointAdmittanceController(
            joint=j.joint,
            q_ref=station.q0,
            inertia=j.inertia,
            damping=j.damping,
            stiffness=j.stiffness,
            min_stiffness=j.min_stiffness,
            softening_torque=j.softening_torque,
            recovery_rate=j.recovery_rate,
            time_step=TIME_STEP,
        ),
    )
    x0 = np.concatenate([station.q0, np.zeros(NUM_JOINTS)])
    sampler = builder.AddNamedSystem(
        "sampler", RobotSampler(cfg.actuator, time_step=TIME_STEP, initial_state=x0)
    )
    # The held joint-controller torque starts at zero (the torque_delay hold's initial value).
    estimator = builder.AddNamedSystem(
        "estimator", _make_estimator(cfg, x0, initial_torque=np.zeros(NUM_JOINTS))
    )
    state = _measured_state(builder, station)
    builder.Connect(state, holder.get_input_port_estimated_state())
    builder.Connect(state, sampler.GetInputPort("robot_state"))
    builder.Connect(
        admittance.GetOutputPort("desired_state"), holder.get_input_port_desired_state()
    )
    # One sample of delay between reading the state and applying the torque, as on the arm (and
    # as the Cartesian PD holds its command): the joint controller's output is held for a tick.
    delay = builder.AddNamedSystem("torque_delay", ZeroOrderHold(TIME_STEP, NUM_JOINTS))
    builder.Connect(holder.get_output_port_actuation(), delay.get_input_port())
    applied = delay.get_output_port()
    builder.Connect(applied, plant.get_actuation_input_port(gen3.model_instance))
    builder.Connect(sampler.GetOutputPort("robot_sample"), estimator.GetInputPort("robot_sample"))
    builder.Connect(
        _measured_torque(builder, station, applied, np.zeros(NUM_JOINTS)),
        estimator.GetInputPort("joint_torque"),
    )
    builder.Connect(
        estimator.GetOutputPort("external_joint_torque"),
        admittance.GetInputPort("external_joint_torque"),
    )
    # The person's torque on the joint: a zero-order-hold profile, C++ TrajectorySource.
    tau = np.zeros((plant.num_velocities(), 4))
    index = gen3.plant.GetJointByName(f"joint_{j.joint}", gen3.model_instance).velocity_start()
    tau[index, 1] = j.push_torque
    t_on, t_off = j.push_start, j.push_start + j.push_duration
    knots = [0.0, max(t_on, 1e-9), max(t_off, 2e-9), max(t_off, 2e-9) + 1.0]
    torque = builder.AddNamedSystem(
        "push_torque", TrajectorySource(PiecewisePolynomial.ZeroOrderHold(knots, tau))
    )
    station.generalized_forces.append(torque.get_output_port())
    station.systems.update(
        joint_controller=holder,
        joint_admittance=admittance,
        sampler=sampler,
        estimator=estimator,
        push_torque=torque,
    )
    p_WE = builder.AddNamedSystem(
        "actual_position", MatrixGain(_selector(SAMPLE.p_WE, SAMPLE.size))
    )
    builder.Connect(sampler.GetOutputPort("robot_sample"), p_WE.get_input_port())
    start = builder.AddNamedSystem("desired_position", ConstantVectorSource(station.start_position))
    _log(builder, station, "desired_position", start.get_output_port())
    _log(builder, station, "actual_position", p_WE.get_output_port())
    _log(builder, station, "estimated_force", estimator.GetOutputPort("external_force"))
    _log(
        builder, station, "estimated_joint_torque", estimator.GetOutputPort("external_joint_torque")
    )
    _log(builder, station, "joint_torque", applied)
    _log(builder, station, "joint_desired_state", admittance.GetOutputPort("desired_state"))
    _log(builder, station, "joint_stiffness", admittance.GetOutputPort("stiffness"))
    _log(builder, station, "push_torque", torque.get_output_port())

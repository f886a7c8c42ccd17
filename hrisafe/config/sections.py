"""The scenario's typed sections: one dataclass per config section, each with ``validate(key)``.

A scenario is one :class:`ScenarioConfig`; its fields are the public config keys, their types
the schema the layers are checked against (:mod:`hrisafe.config.schema`) and merged by
(:mod:`hrisafe.config.layers`). Each section checks its bounds with the ``require_*`` rules of
:mod:`hrisafe.errors`.

Defaults reproduce the thesis's set-up: Cartesian PD gains of section 6 (Kp = 1800 position,
200 orientation; Kd from eqs. 5.9-5.10), virtual mass 2 kg (Table 7), the final admittance design
of section 6.2.3 (B = 25 N s/m, K = 150 N/m), the 35 N stop of section 6.2.2, and the
move-to-position task of section 6.2 (p_home -> p_desired along -y at 3 cm/s).
"""

import dataclasses as dc
import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlantConfig

from hrisafe.defaults import (
    ADMITTANCE_LAWS,
    CONTROL_PERIOD,
    DAMPING,
    ESTIMATE_FAULTS,
    FORCE_LIMIT,
    KP_ORIENTATION,
    KP_POSITION,
    RETRACT_DISTANCE,
    SPEED,
    STIFFNESS,
    THESIS_P_DESIRED,
    THESIS_P_HOME,
    VIRTUAL_MASS,
)
from hrisafe.errors import (
    ParameterError,
    UnknownNameError,
    require_choice,
    require_in_range,
    require_integer,
    require_positive,
    require_vector,
)
from hrisafe.models.body_regions import load_region
from hrisafe.models.clamping import require_wall_gap
from hrisafe.models.gen3 import MAX_REACH, ActuatorModel
from hrisafe.models.gen3.links import CONTACT_PARTS, TOOL
from hrisafe.models.perception import GainScheduleConfig, PerceptionConfig, check_perception
from hrisafe.models.reaction import ReactionConfig
from hrisafe.models.sensing import SensingConfig
from hrisafe.models.world import WorldConfig

#: Centre of joint 2 (the shoulder) in the base frame at any configuration [m]: joint_1 z
#: 0.15643 + joint_2 0.12838 (GEN3_URDF_V12). Reach (902 mm) is measured from here.
SHOULDER_POINT = (0.0, 0.0, 0.15643 + 0.12838)
#: Kinova's maximum Cartesian translation speed [m/s] (thesis Table 2).
MAX_TOOL_SPEED = 0.5
#: Largest discrete plant step accepted [s]: ten default controller periods.
MAX_PLANT_TIME_STEP = 10 * CONTROL_PERIOD
#: Longest controller period accepted [s]: a 100 Hz loop, ten times the Gen3's 1 ms.
MAX_CONTROL_PERIOD = 0.01
#: Longest retraction after a stop [m]. ASSUMPTION: 5 cm, several times the few millimetres a
#: clamped region is compressed at its limit, short enough not to reach into something else.
MAX_RETRACT_DISTANCE = 0.05

#: Largest admittance gains accepted: stiffness [N/m], damping [N s/m], virtual mass [kg].
#: No physical admittance needs more: 1e9 N/m is over 6,000 times the stiffest body region of
#: ISO/TS 15066 Table A.3 (150 N/mm, skull and forehead) and far stiffer than the arm itself, so
#: a larger K changes nothing but the numbers' conditioning (``1e300`` overflows in the filter).
#: ASSUMPTION for damping (the same 1e9) and mass (1e6 kg, a million times the thesis's 2 kg).
MAX_ADMITTANCE = {"stiffness": 1e9, "damping": 1e9, "mass": 1e6}
PUSH_PROFILES = ("none", "impulse", "constant", "hold_release")
HUMAN_MODES = ("none", "collision", "clamping")
TASKS = ("cartesian", "joint_admittance")
#: MultibodyPlantConfig.contact_model values.
CONTACT_MODELS = ("point", "hydroelastic", "hydroelastic_with_fallback")
#: MultibodyPlantConfig.discrete_contact_approximation values solved by SAP (TAMSI, Drake's
#: deprecated solver, is left out on purpose).
SAP_APPROXIMATIONS = ("sap", "similar", "lagged")


def _vec3(x: float, y: float | None = None, z: float | None = None):
    values = [x, x if y is None else y, x if z is None else z]
    return dc.field(default_factory=lambda: list(values))


# ----------------------------------------------------------------------------------------------
# Sections. Each has ``validate(key)``, ``key`` being the section's name in the scenario.


@dc.dataclass
class PlantConfig:
    """The discrete MultibodyPlant: the fields of Drake's ``MultibodyPlantConfig`` we set.

    Defaults: a 1 ms step (the arm's 1 kHz loop), point contact, and Drake's SAP solver with
    its lagged approximation (the default ``MultibodyPlantConfig`` of drake 1.51, written out so
    that a newer Drake with other defaults simulates the same plant).
    """

    time_step: float = CONTROL_PERIOD  # [s] discrete plant period
    contact_model: str = "point"  # point | hydroelastic | hydroelastic_with_fallback
    discrete_contact_approximation: str = "lagged"  # sap | similar | lagged (all solved by SAP)
    penetration_allowance: float = 1e-3  # [m]
    stiction_tolerance: float = 1e-4  # [m/s]

    def validate(self, key: str = "plant") -> None:
        require_in_range(
            f"{key}.time_step [s]",
            self.time_step,
            lower=0.0,
            upper=MAX_PLANT_TIME_STEP,
            lower_inclusive=False,
        )
        require_choice(f"{key}.contact_model", self.contact_model, CONTACT_MODELS)
        require_choice(
            f"{key}.discrete_contact_approximation",
            self.discrete_contact_approximation,
            SAP_APPROXIMATIONS,
        )
        require_positive(f"{key}.penetration_allowance", self.penetration_allowance)
        require_positive(f"{key}.stiction_tolerance", self.stiction_tolerance)

    def multibody_plant_config(self) -> MultibodyPlantConfig:
        """The same settings as Drake's ``MultibodyPlantConfig`` (for ``AddMultibodyPlant``)."""
        return MultibodyPlantConfig(**dc.asdict(self))


@dc.dataclass
class ControllerConfig:
    """The controllers' update period: every controller system (admittance filter, Cartesian PD,
    wrench estimator, stop latch, monitor, joint sensors' sampling, gain scheduler) updates at
    it; the plant steps at its own ``plant.time_step``."""

    period: float = CONTROL_PERIOD  # [s] (the Gen3's 1 kHz low-level loop, thesis section 5.1)

    def validate(self, key: str = "controller") -> None:
        require_in_range(
            f"{key}.period [s]",
            self.period,
            lower=0.0,
            upper=MAX_CONTROL_PERIOD,
            lower_inclusive=False,
        )


@dc.dataclass
class AdmittanceConfig:
    """Virtual dynamics of the admittance filter, per Cartesian axis (x, y, z)."""

    mass: list[float] = _vec3(VIRTUAL_MASS)  # [kg] virtual mass M (thesis Table 7)
    damping: list[float] = _vec3(DAMPING)  # [N s/m] B (thesis section 6.2.3)
    stiffness: list[float] = _vec3(STIFFNESS)  # [N/m] K (thesis section 6.2.3)
    law: str = "thesis"  # "thesis" (section 5.4.5 code) or "tracking" (eq. 6.1)

    def validate(self, key: str = "admittance") -> None:
        require_choice(f"{key}.law", self.law, ADMITTANCE_LAWS)
        require_positive(f"{key}.mass", require_vector(f"{key}.mass", self.mass, 3))
        for name in ("damping", "stiffness"):
            value = require_vector(f"{key}.{name}", getattr(self, name), 3)
            require_positive(f"{key}.{name}", value, allow_zero=True)
        for name, upper in MAX_ADMITTANCE.items():  # MAX_ADMITTANCE says why
            require_in_range(f"{key}.{name}", getattr(self, name), upper=upper)


@dc.dataclass
class CartesianPdConfig:
    """Cartesian PD gains (thesis section 6: kp_pos 1800, kp_ori 200; eqs. 5.9-5.10)."""

    kp_position: float = KP_POSITION  # [N/m]
    kp_orientation: float = KP_ORIENTATION  # [N m/rad]
    kd_position: float | None = None  # [N s/m]; None: 1.6 sqrt(kp_position), eq. 5.9
    kd_orientation: float | None = None  # [N m s/rad]; None: KD_ORIENTATION_FACTOR sqrt(kp_ori)
    nullspace: bool = True  # null-space posture/damping term for the redundant joint
    # [N] bound on the PD's translational force |Kp e_p + Kd e_p_dot|, scaled down (direction
    # kept) before J^T: bounds what the arm can press a person with whatever the wrench
    # estimate says, in the safe hold too. None: no cap (the built-in scenarios).
    force_cap: float | None = None

    def validate(self, key: str = "cartesian_pd") -> None:
        require_positive(f"{key}.kp_position", self.kp_position)
        require_positive(f"{key}.kp_orientation", self.kp_orientation)
        for name in ("kd_position", "kd_orientation"):
            if getattr(self, name) is not None:
                require_positive(f"{key}.{name}", getattr(self, name), allow_zero=True)
        if self.force_cap is not None:
            require_positive(f"{key}.force_cap [N]", self.force_cap)


@dc.dataclass
class TrajectoryConfig:
    """Straight Cartesian line of the tool flange at constant speed (thesis eqs. 6.2-6.3)."""

    start: list[float] = dc.field(default_factory=lambda: list(THESIS_P_HOME))  # [m]
    goal: list[float] = dc.field(default_factory=lambda: list(THESIS_P_DESIRED))  # [m]
    speed: float = SPEED  # [m/s] (thesis section 6.2: 3 cm/s)
    start_time: float = 0.5  # [s] hold at start before moving

    def validate(self, key: str = "trajectory") -> None:
        for name in ("start", "goal"):
            _require_reachable(f"{key}.{name}", getattr(self, name))
        require_in_range(
            f"{key}.speed [m/s] (Kinova's Cartesian limit)",
            self.speed,
            lower=0.0,
            upper=MAX_TOOL_SPEED,
            lower_inclusive=False,
        )
        require_positive(f"{key}.start_time", self.start_time, allow_zero=True)


def _require_reachable(key: str, point) -> None:
    p = require_vector(key, point, 3)
    reach = float(np.linalg.norm(p - np.asarray(SHOULDER_POINT)))
    if reach > MAX_REACH:
        raise ParameterError(
            f"{key} {p.tolist()} is {reach:.3f} m from the shoulder; "
            f"the Gen3 reaches at most {MAX_REACH} m",
            key=key,
        )


@dc.dataclass
class PushConfig:
    """A person pushing the tool (force on the tool, in the world frame)."""

    profile: str = "none"  # none | impulse | constant | hold_release
    force: list[float] = dc.field(default_factory=lambda: [0.0, 10.0, 0.0])  # [N]
    start: float = 0.5  # [s]
    duration: float = 2.0  # [s] how long the force acts (impulse: its width)

    def validate(self, key: str = "push") -> None:
        require_choice(f"{key}.profile", self.profile, PUSH_PROFILES)
        require_vector(f"{key}.force", self.force, 3)
        require_positive(f"{key}.start", self.start, allow_zero=True)
        require_positive(f"{key}.duration", self.duration)


@dc.dataclass
class HumanConfig:
    """The body region the robot may touch (ISO/TS 15066 Annex A two-body model)."""

    mode: str = "none"  # none | collision (free region) | clamping (region backed by a wall)
    region: str = "neck"
    table: str = "iso_ts_15066"  # iso_ts_15066 | thesis_table_1
    position: list[float] = dc.field(
        default_factory=lambda: [0.447, -0.12, 0.431]
    )  # [m] point on the region's surface facing the tool
    # The person as they really are, within bands around the table's values (ISO/TS 15066
    # Annex A gives one value per region; people differ):
    stiffness_scale: float = 1.0  # [-] true / table effective spring constant
    mass_scale: float = 1.0  # [-] true / table effective mass
    contact_offset: list[float] = _vec3(0.0)  # [m] shift of the face point, in W
    # The face turns about the point the tool tip first touches: it meets the tip after the same
    # travel as the square face (hrisafe.diagrams.placement.face_point).
    approach_angle: float = 0.0  # [rad] tilt of the face normal from the approach, about z
    # The clamping gap: clamping only, how far the region moves freely along the approach before
    # its wall stops it (a hand resting near a table, not on it); 0: pinned from the start.
    wall_gap: float = 0.0  # [m]
    # Where on the arm the region is met: the tool tip (at ``position``), or a moving link, the
    # region then placed ``link_gap`` ahead of the link's surface at ``link_point`` (see
    # hrisafe.diagrams.link_placement); ``position`` is then not used.
    link: str = TOOL  # tool | shoulder_link .. bracelet_link
    link_point: list[float] = _vec3(0.0)  # [m] point in the link's frame (onto its capsule axis)
    link_gap: float = 0.03  # [m] link surface to the region's face at the start, along the motion

    def validate(self, key: str = "human") -> None:
        require_choice(f"{key}.mode", self.mode, HUMAN_MODES)
        require_choice(f"{key}.link", self.link, CONTACT_PARTS)
        require_vector(f"{key}.link_point", self.link_point, 3)
        require_positive(f"{key}.link_gap [m]", self.link_gap)
        require_vector(f"{key}.position", self.position, 3)
        require_positive(f"{key}.stiffness_scale", self.stiffness_scale)
        require_positive(f"{key}.mass_scale", self.mass_scale)
        require_vector(f"{key}.contact_offset", self.contact_offset, 3)
        require_wall_gap(self.wall_gap, self.mode, f"{key}.wall_gap")
        require_in_range(
            f"{key}.approach_angle [rad]",
            self.approach_angle,
            lower=-math.pi / 2,
            upper=math.pi / 2,
            lower_inclusive=False,
            upper_inclusive=False,
        )
        try:
            load_region(self.region, self.table)  # the error lists the valid names
        except UnknownNameError as err:
            err.key = f"{key}.table" if err.name == self.table else f"{key}.region"
            raise


@dc.dataclass
class SafetyConfig:
    """The force stop, and the contact-force limit it protects (two different numbers).

    ``stop_threshold`` is what the stop acts on: the estimated force magnitude that latches it.
    ``force_limit`` is the limit on the force the person feels, which the threshold must keep
    the contact below (the force overshoots the threshold while the arm stops); ``None`` means
    the body region's own limit for the contact kind (quasi-static for clamping, transient for
    collision). Files written before this split used ``force_limit`` for the threshold, so a
    file (or the ``--set`` overrides) giving ``force_limit`` without ``stop_threshold`` is
    refused as ambiguous (:func:`check_safety_keys`).
    """

    stop_threshold: float = FORCE_LIMIT  # [N] |F_hat| that latches the stop (thesis section 6.2.2)
    force_limit: float | None = None  # [N] limit the stop protects; None: the region's limit
    stop: bool = True  # latch a stop when the estimated contact force passes stop_threshold
    # [m] after a stop, the hold backs the tool away from the person by this much along the
    # estimated contact force of the stop tick (over 0.2 s), so a clamped person is freed;
    # 0: hold the pose the stop latched (the person stays pressed).
    retract_distance: float = RETRACT_DISTANCE
    # [m/s] speed supervision from the joint encoders alone: the stop also latches the first
    # tick the measured tool speed |v_WE| passes this (None: no speed supervision); a design
    # derives it from the region's transient limit (protective_layers.speed_bound).
    max_tool_speed: float | None = None

    def validate(self, key: str = "safety") -> None:
        require_positive(f"{key}.stop_threshold", self.stop_threshold)
        if self.force_limit is not None:
            require_positive(f"{key}.force_limit", self.force_limit)
        if self.max_tool_speed is not None:
            require_in_range(
                f"{key}.max_tool_speed [m/s]",
                self.max_tool_speed,
                lower=0.0,
                upper=MAX_TOOL_SPEED,
                lower_inclusive=False,
            )
        require_in_range(
            f"{key}.retract_distance [m]",
            self.retract_distance,
            lower=0.0,
            upper=MAX_RETRACT_DISTANCE,
        )


@dc.dataclass
class EstimatorConfig:
    """Generalised-momentum observer and the imperfections of the joint torque signals."""

    gain: float = 200.0  # [1/s] observer bandwidth
    cutoff_hz: float = 0.0  # [Hz] first-order low-pass on the force; 0: none
    deadband: float = 0.0  # [N] forces below this magnitude read as zero
    # The torque signal's noise and bias are the sensors' (sensing.torque_noise_std,
    # sensing.torque_bias): what the arm measures, not what the estimator does.

    def validate(self, key: str = "estimator") -> None:
        require_positive(f"{key}.gain", self.gain)
        for name in ("cutoff_hz", "deadband"):
            require_positive(f"{key}.{name}", getattr(self, name), allow_zero=True)


#: Longest burst of missed control cycles a fault may ask for [control ticks]. ASSUMPTION: a
#: burst is a transient loss (at most 1 s at 1 kHz); a longer one is a lost controller, which
#: the arm's own watchdog (not modelled) answers by braking.
MAX_MISSED_CYCLES = 1000


@dc.dataclass
class FaultsConfig:
    """One injected fault of a protective measure, from ``start_time`` to the end of the run.

    Each field is a fault of its own (the single-fault table sets one at a time; several may be
    combined). From the first control tick at or after ``start_time``:

    * ``estimate``: the estimated contact force the admittance filter and the stop read (and
      the log shows) is ``zero``, or ``frozen`` at its value on that tick; ``none``: intact.
    * ``lost_joint``: that joint's (1-based) measured torque signal reads 0 N m.
    * ``missed_cycles``: that many consecutive control cycles never reach the arm, which keeps
      the last torque it received (zero-order hold); the controllers keep computing on what
      they measure, the held torque included.

    Only the Cartesian task has these protections; the joint task refuses a fault.
    """

    estimate: str = "none"  # none | zero | frozen
    lost_joint: int | None = None  # 1..7; None: every torque signal intact
    missed_cycles: int = 0  # [control ticks] length of the burst; 0: none; <= MAX_MISSED_CYCLES
    start_time: float = 0.0  # [s] when the fault begins

    def validate(self, key: str = "faults") -> None:
        require_choice(f"{key}.estimate", self.estimate, ESTIMATE_FAULTS)
        if self.lost_joint is not None:
            require_integer(f"{key}.lost_joint", self.lost_joint, lower=1, upper=7)
        require_integer(
            f"{key}.missed_cycles", self.missed_cycles, lower=0, upper=MAX_MISSED_CYCLES
        )
        require_positive(f"{key}.start_time [s]", self.start_time, allow_zero=True)

    def any(self) -> bool:
        """Whether any fault is injected."""
        return self.estimate != "none" or self.lost_joint is not None or self.missed_cycles > 0


@dc.dataclass
class JointAdmittanceConfig:
    """Single-joint adaptive admittance (thesis section 5.1; joint 6)."""

    joint: int = 6  # 1-based joint number
    inertia: float = 0.05  # [kg m^2] virtual inertia
    damping: float = 2.0  # [N m s/rad]
    stiffness: float = 20.0  # [N m/rad] nominal (released) stiffness
    min_stiffness: float = 2.0  # [N m/rad] softest, reached under large torque
    softening_torque: float = 2.0  # [N m] |tau_ext| at which K is midway between K_0 and K_min
    recovery_rate: float = 20.0  # [N m/rad/s] fastest stiffness rise after release
    push_torque: float = 1.5  # [N m] external torque a person applies on the joint
    push_start: float = 0.5  # [s]
    push_duration: float = 2.0  # [s]

    def validate(self, key: str = "joint_admittance") -> None:
        require_integer(f"{key}.joint", self.joint, lower=1, upper=7)
        positive = ("inertia", "damping", "stiffness", "softening_torque", "recovery_rate")
        for name in positive:
            require_positive(f"{key}.{name}", getattr(self, name))
        require_in_range(
            f"{key}.min_stiffness (<= {key}.stiffness)",
            self.min_stiffness,
            lower=0.0,
            upper=self.stiffness,
            lower_inclusive=False,
        )
        require_in_range(f"{key}.push_torque", self.push_torque)
        require_positive(f"{key}.push_start", self.push_start, allow_zero=True)
        require_positive(f"{key}.push_duration", self.push_duration)


@dc.dataclass
class ScenarioConfig:
    """Everything a simulation needs. Field names are the public config keys."""

    name: str = "custom"
    task: str = "cartesian"  # cartesian | joint_admittance
    duration: float = 10.0  # [s] simulated time
    seed: int = 0  # seed of the random generators (sensor noise)
    log_period: float = 0.002  # [s] sample period of the loggers
    # End the run once its outcome is decided (the rule of hrisafe.diagrams.end_rule); false:
    # always simulate the whole duration.
    end_when_decided: bool = False
    plant: PlantConfig = dc.field(default_factory=PlantConfig)
    controller: ControllerConfig = dc.field(default_factory=ControllerConfig)
    admittance: AdmittanceConfig = dc.field(default_factory=AdmittanceConfig)
    cartesian_pd: CartesianPdConfig = dc.field(default_factory=CartesianPdConfig)
    trajectory: TrajectoryConfig = dc.field(default_factory=TrajectoryConfig)
    push: PushConfig = dc.field(default_factory=PushConfig)
    human: HumanConfig = dc.field(default_factory=HumanConfig)
    safety: SafetyConfig = dc.field(default_factory=SafetyConfig)
    estimator: EstimatorConfig = dc.field(default_factory=EstimatorConfig)
    joint_admittance: JointAdmittanceConfig = dc.field(default_factory=JointAdmittanceConfig)
    actuator: ActuatorModel = dc.field(default_factory=ActuatorModel)
    world: WorldConfig = dc.field(default_factory=WorldConfig)  # the true arm (not the model)
    sensing: SensingConfig = dc.field(default_factory=SensingConfig)
    reaction: ReactionConfig = dc.field(default_factory=ReactionConfig)  # link contacts
    perception: PerceptionConfig = dc.field(default_factory=PerceptionConfig)  # thesis 7.2
    schedule: GainScheduleConfig = dc.field(default_factory=GainScheduleConfig)
    faults: FaultsConfig = dc.field(default_factory=FaultsConfig)  # injected faults

    def validate(self) -> "ScenarioConfig":
        """Check every key; raise a ``HrisafeError`` naming the key, its bound and the value."""
        if not self.name or any(c in self.name for c in "/\\") or self.name in (".", ".."):
            raise ParameterError(
                f"name must be a non-empty word without path separators; got {self.name!r}",
                key="name",
            )
        require_choice("task", self.task, TASKS)
        require_positive("duration [s]", self.duration)
        require_integer("seed", self.seed, lower=0, upper=2**32 - 1)
        require_positive("log_period [s]", self.log_period)
        for field in dc.fields(self):
            section = getattr(self, field.name)
            if dc.is_dataclass(section):
                section.validate(field.name)
        check_perception(self.perception, self.schedule)
        if not self.world.command_jitter < self.controller.period:
            raise ParameterError(
                f"world.command_jitter must be below controller.period "
                f"{self.controller.period:g} s (a command that arrives a whole period late is a "
                f"missed cycle: faults.missed_cycles); got {self.world.command_jitter:g} s",
                key="world.command_jitter",
            )
        if self.task != "cartesian" and self.faults.any():
            raise ParameterError(
                f"faults apply to the cartesian task's protections; task is {self.task!r}: "
                "remove the faults section or use task: cartesian",
                key="faults",
            )
        return self

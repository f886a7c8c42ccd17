"""What a gain design is asked for (:class:`DesignSpec`) and what it answers (:class:`GainDesign`).

A :class:`DesignSpec` holds every input of
:func:`hrisafe.optimization.design.gain_design.design_gains`
and checks its bounds in one place, when it is made (also by ``dataclasses.replace``). A
:class:`GainDesign` keeps the spec it was designed for, so a re-design is
``design_gains(dataclasses.replace(design.spec, ...))``, and :meth:`GainDesign.apply_to` turns a
scenario into the loop the design was checked for: its gains, body region and stop threshold,
plus the constant disturbance push the design assumes (thesis section 6.2; the push stands for
the payload or gravity-compensation error F_d of the reduced model).
"""

from __future__ import annotations

import dataclasses as dc

from hrisafe.config import MAX_CONTROL_PERIOD, PushConfig, ScenarioConfig
from hrisafe.defaults import (
    ADMITTANCE_LAWS,
    CONTROL_PERIOD,
    FORCE_LIMIT,
    KP_POSITION,
    SPEED,
    VIRTUAL_MASS,
)
from hrisafe.diagrams.placement import approach_direction
from hrisafe.errors import ParameterError, UnknownNameError, require_in_range, require_positive
from hrisafe.models.body_regions import load_region
from hrisafe.optimization.model import reduced_model as rm
from hrisafe.optimization.model import stiffness_boundary as sb

#: Default box bounds.
#: K's box. ASSUMPTION: 3e6 N/m on top, where the admittance is a position reference
#: (K > 1000 Kp) and past which the design's lazily refined stability table (its coupled
#: loop's robust bound) needs more rounds than the design runs.
STIFFNESS_BOUNDS = (1.0, 3e6)  # [N/m]
#: B is capped by the damping ratio's upper bound; the box only keeps ln B finite.
DAMPING_BOUNDS = (0.1, 1e5)  # [N s/m]
MASS_BOUNDS = (0.5, 10.0)  # [kg]
SPEED_BOUNDS = (0.005, 0.25)  # [m/s]
#: The uncertainty set a design must hold over unless the request names another (or None).
DEFAULT_UNCERTAINTY = "gen3_realistic"
#: Keys of ``DesignSpec.robust_overrides`` (``RobustBounds.scaled``'s arguments).
ROBUST_OVERRIDES = ("latency_steps", "estimate_error_scale")
#: Lowest stop threshold without an uncertainty set [N]. ASSUMPTION: above F_d and the IFA's
#: 5 N band, so the disturbance and noise cannot trip it.
NOMINAL_MIN_THRESHOLD = 10.0


@dc.dataclass(frozen=True)
class DesignSpec:
    """The design request (thesis section 6.2 by default: 35 N, 3 cm/s, neck front, thesis law).

    Attributes:
        force_limit: limit on the contact force [N] for clamping and collision; None takes the
            region's quasi-static (clamping) and transient (collision) limits from ``table``.
        region, table: body region (``hrisafe.models.body_regions``): k_H, m_H and limits.
        speed: task speed [m/s] (start value if ``optimise_speed``).
        law: ``thesis`` or ``tracking``.
        mass: virtual mass M [kg] (start value if ``optimise_mass``).
        period: the controller's update period [s] (``controller.period``) the filter, the
            reduced loop, the stability bound and the certificates run at.
        optimise_mass, optimise_speed: make M / v decision variables (the objective then adds
            ``time_weight * L / v`` [m], ``time_weight`` in m/s: 1e-4 trades 1 mm for 10 s).
        rely_on_stop: the stop is a protective layer (True) or is left out, the force bounded
            as if it failed (False).
        single_layer: the user accepts the stop alone: neither the compliance layer nor the
            force cap is required (:mod:`hrisafe.optimization.protective_layers`); needs
            ``rely_on_stop``. By default each layer alone must hold the limit.
        max_push_stiffness: bound on the apparent stiffness at the tool under a push [N/mm]:
            1 / (1/K + 1/Kp) (the admittance and the PD in series), an upper bound on K; None:
            no bound.
        stop_threshold: fixed stop threshold [N]; None: the design returns the highest
            threshold that keeps the clamping peak under the limit over the uncertainty set
            (at least ``min_stop_threshold``).
        min_stop_threshold: lowest admissible threshold [N]; None: the uncertainty set's
            false-stop floor (:mod:`hrisafe.optimization.model.robust_bounds`), or without a set
            :data:`NOMINAL_MIN_THRESHOLD`.
        uncertainty: the uncertainty set the force limit and the no-false-stop condition must
            hold over (a built-in name or a YAML file; :mod:`hrisafe.analysis.uncertainty`);
            None designs for the nominal world only.
        max_error: largest admissible worst position error [m]; None: the path's length.
        robust_overrides: changes to the set's bounds (``latency_steps`` [samples],
            ``estimate_error_scale`` [-] on the torque bias and noise), for robustness fronts.
        disturbance: constant force on the tool |F_d| [N] (ASSUMPTION, 2 N).
        clamp_position: where along the path the body meets the tool in clamping [m].
        collision_position: distance [m] from the tool's rest position at the start (offset
            by the disturbance) to the free body's surface.
        zeta_bounds: admissible damping ratios [-].
        stiffness_bounds, damping_bounds, mass_bounds, speed_bounds: box bounds (SI).
        time_weight: weight of the task time in the objective [m/s].
        loop_overrides: extra :class:`reduced_model.LoopParams` fields (kp, arm_mass, ...).
        limit_margin: design against ``limit * (1 - limit_margin)`` (both limits), in [0, 1);
            the confirmation raises it when a full Drake simulation breaks the limit.
    """

    force_limit: float | None = FORCE_LIMIT  # [N] (the thesis, section 6.2.2)
    region: str = "neck_front_larynx"
    table: str = "thesis_table_1"
    speed: float = SPEED  # [m/s] (the thesis, section 6.2)
    law: str = "thesis"
    mass: float = VIRTUAL_MASS  # [kg] (the thesis, Table 7)
    period: float = CONTROL_PERIOD  # [s] (the Gen3's 1 kHz loop, thesis section 5.1)
    optimise_mass: bool = False
    optimise_speed: bool = False
    rely_on_stop: bool = True
    single_layer: bool = False
    max_push_stiffness: float | None = None  # [N/mm] bound on the apparent stiffness at the tool
    stop_threshold: float | None = None
    min_stop_threshold: float | None = None
    uncertainty: str | None = DEFAULT_UNCERTAINTY
    max_error: float | None = None
    robust_overrides: dict | None = None
    disturbance: float = rm.DEFAULT_DISTURBANCE
    clamp_position: float = 0.0
    collision_position: float = 0.5 * rm.PATH_LENGTH
    zeta_bounds: tuple[float, float] = (0.7, 2.0)
    stiffness_bounds: tuple[float, float] = STIFFNESS_BOUNDS
    damping_bounds: tuple[float, float] = DAMPING_BOUNDS
    mass_bounds: tuple[float, float] = MASS_BOUNDS
    speed_bounds: tuple[float, float] = SPEED_BOUNDS
    time_weight: float = 1e-4
    loop_overrides: dict | None = None
    limit_margin: float = 0.0

    def __post_init__(self) -> None:
        if self.law not in ADMITTANCE_LAWS:
            raise UnknownNameError("admittance law", self.law, ADMITTANCE_LAWS)
        if load_region(self.region, self.table).effective_mass is None:
            raise UnknownNameError(
                f"body region with an effective mass in {self.table}", self.region, ()
            )
        if self.force_limit is not None:
            require_positive("force_limit", self.force_limit)
        if self.single_layer and not self.rely_on_stop:
            raise ParameterError(
                "single_layer accepts the stop alone as the protection, so it needs "
                "rely_on_stop=True; got rely_on_stop=False"
            )
        require_in_range(
            "limit_margin", self.limit_margin, lower=0.0, upper=1.0, upper_inclusive=False
        )
        require_positive("speed", self.speed)
        require_positive("mass", self.mass)
        require_in_range(
            "period [s]", self.period, lower=0.0, upper=MAX_CONTROL_PERIOD, lower_inclusive=False
        )
        require_positive("disturbance magnitude", abs(self.disturbance), allow_zero=True)
        zmin, zmax = self.zeta_bounds
        require_positive("zeta_bounds[0]", zmin)
        require_in_range("zeta_bounds[1]", zmax, lower=zmin)
        if self.min_stop_threshold is not None:
            require_positive("min_stop_threshold", self.min_stop_threshold)
        if self.max_push_stiffness is not None:
            require_positive("max_push_stiffness [N/mm]", self.max_push_stiffness)
        if self.max_error is not None:
            require_positive("max_error", self.max_error)
        unknown = set(self.robust_overrides or {}) - set(ROBUST_OVERRIDES)
        if unknown:
            raise UnknownNameError("robust_overrides key", sorted(unknown)[0], ROBUST_OVERRIDES)
        if self.uncertainty is not None and not str(self.uncertainty):
            raise ParameterError("uncertainty must name a set or a YAML file; got ''")
        if self.stop_threshold is not None:
            require_positive("stop_threshold", self.stop_threshold)
        require_in_range("clamp_position", self.clamp_position, lower=0.0, upper=rm.PATH_LENGTH)
        require_in_range(
            "collision_position", self.collision_position, lower=0.0, upper=rm.PATH_LENGTH
        )
        require_positive("time_weight", self.time_weight, allow_zero=True)
        for name, (lo, hi) in self.box_bounds().items():
            require_positive(f"{name} lower bound", lo)
            require_in_range(f"{name} upper bound", hi, lower=lo)

    def box_bounds(self) -> dict[str, tuple[float, float]]:
        """Bounds of the decision variables K, B, M, v (M and v fixed unless optimised)."""
        mass = self.mass_bounds if self.optimise_mass else (self.mass, self.mass)
        speed = self.speed_bounds if self.optimise_speed else (self.speed, self.speed)
        stiffness = self.stiffness_bounds
        if self.max_push_stiffness is not None:
            kp = (self.loop_overrides or {}).get("kp", KP_POSITION)  # [N/m]
            k_push = stiffness_for_push(self.max_push_stiffness, kp)  # [N/m]
            stiffness = (stiffness[0], min(stiffness[1], k_push))
        pairs = {
            "stiffness": stiffness,
            "damping": self.damping_bounds,
            "mass": mass,
            "speed": speed,
        }
        return {name: (float(b[0]), float(b[1])) for name, b in pairs.items()}


@dc.dataclass
class GainDesign:
    """A designed admittance and what the reduced model predicts for it.

    Attributes:
        mass, damping, stiffness: M [kg], B [N s/m], K [N/m]: M and K the same on every axis
            x, y, z, B along the motion (the scenario's per-axis lists: :meth:`to_config_dict`).
        transverse_damping: B across the motion [N s/m] (the axes of
            ``stiffness_boundary.OTHER_AXES``), the smallest from ``damping`` up at which they
            hold the stability margins in contact (``stiffness_boundary.transverse_damping``).
        law: admittance law the design is for.
        speed: task speed [m/s].
        steady_error: the objective, worst position error over the task [m].
        goal_error: free-motion error at the goal F_d (1/K + 1/Kp) [m].
        ramp_lag: lag while moving [m].
        peak_force_clamping / peak_force_collision: simulated peaks [N].
        force_limit_clamping / force_limit_collision: the limits used [N].
        stop_threshold: stop threshold the design assumes [N] (None: stop assumed failed).
        rely_on_stop: whether the clamping bound trusts the stop.
        settling_time: 2 % settling time of the slowest closed-loop mode (free motion) [s].
        damping_ratio, natural_frequency: of the admittance filter [-], [rad/s].
        spectral_radius: max over k in [0, k_H] of the discrete closed-loop spectral radius.
        solver_status, iterations, solve_time: of the last IPOPT solve ([s] wall).
        solve_times: wall time of every IPOPT solve of this design [s].
        region, table: body region used.
        disturbance: F_d [N]; arm_mass: Lambda [kg].
        force_capacity: the largest flange force the actuators deliver along the motion and
            against it [N] (joint torque limits, gravity compensated; the reduced model's PD
            force saturates there), None if the reduced model had no limit.
        spec: the request it answers.
        notes: decisions taken on the way (fallbacks, conservative choices).
        robustness: the uncertainty set's bounds the design holds over
            (:meth:`RobustBounds.summary` plus the threshold window), None for a nominal one.
        force_cap: the cap on the PD's translational force [N] (``cartesian_pd.force_cap``;
            None: no cap, the user accepted the stop alone).
        layers: each protective layer with the others failed
            (:meth:`protective_layers.Layer.record`: name, relies_on, peak_N, holds, ...).
        single_layer: the user accepted the stop alone (``DesignSpec.single_layer``).
        push_stiffness: apparent stiffness at the tool under a push, 1 / (1/K + 1/Kp) [N/m].
        admittance_share: the admittance's share of the tool's compliance, (1/K) / (1/K + 1/Kp).
        max_tool_speed: the speed supervision's bound on the tool tip's speed [m/s]
            (``safety.max_tool_speed``, :func:`protective_layers.supervised_speed`; None: none).
    """

    mass: float  # [kg]
    damping: float  # [N s/m] along the motion
    transverse_damping: float  # [N s/m] across the motion
    stiffness: float  # [N/m]
    law: str
    speed: float
    steady_error: float
    goal_error: float
    ramp_lag: float
    peak_force_clamping: float
    peak_force_collision: float
    force_limit_clamping: float
    force_limit_collision: float
    stop_threshold: float | None
    rely_on_stop: bool
    settling_time: float
    damping_ratio: float
    natural_frequency: float
    spectral_radius: float
    solver_status: str
    iterations: int
    solve_time: float
    solve_times: list[float]
    region: str
    table: str
    disturbance: float
    arm_mass: float
    spec: DesignSpec = dc.field(default_factory=DesignSpec)
    notes: list[str] = dc.field(default_factory=list)
    force_capacity: list[float] | None = None  # [N] largest PD force along +s, -s (None: any)
    robustness: dict | None = None
    force_cap: float | None = None  # [N] cap on the PD's translational force (None: no cap)
    layers: list[dict] = dc.field(default_factory=list)
    single_layer: bool = False
    push_stiffness: float | None = None  # [N/m] apparent stiffness at the tool, 1/(1/K + 1/Kp)
    admittance_share: float | None = None  # [-] the admittance's share of that compliance
    max_tool_speed: float | None = None  # [m/s] the speed supervision (None: none)

    @property
    def period(self) -> float:
        """The controller's update period the design is for [s]."""
        return self.spec.period

    def damping_axes(self) -> list[float]:
        """B per world axis [x, y, z] [N s/m]: :attr:`damping` along the motion,
        :attr:`transverse_damping` across it."""
        return [float(b) for b in sb.axis_values(self.damping, self.transverse_damping)]

    def to_config_dict(self) -> dict:
        """The scenario keys this design sets, as a nested mapping (a partial scenario).

        ``controller.period`` [s], ``admittance`` (M, B, K, law), ``trajectory.speed`` (the
        design holds for this speed),
        ``human.region`` / ``human.table`` and ``safety``: the stop threshold the design
        assumes with the force limit the request named (``safety.force_limit``; without one
        each scenario's body-region limit applies) and the speed supervision
        (``safety.max_tool_speed``), or a disabled stop when ``rely_on_stop``
        is False (the case it was checked for); ``cartesian_pd.force_cap``, the cap on the PD's
        translational force (null: no cap, the stop alone accepted). The disturbance push is
        left out: its direction depends on the scenario (:meth:`apply_to` adds it).
        """
        safety: dict[str, object] = {}
        if self.stop_threshold is not None:
            safety = {
                "stop_threshold": float(self.stop_threshold),
                "force_limit": None
                if self.spec.force_limit is None
                else float(self.spec.force_limit),
                "stop": True,
            }
            if self.max_tool_speed is not None:
                safety["max_tool_speed"] = float(self.max_tool_speed)
        elif not self.rely_on_stop:
            safety = {"stop": False}
        out: dict = {
            "controller": {"period": float(self.period)},
            "admittance": {
                "mass": [float(self.mass)] * 3,
                "damping": self.damping_axes(),
                "stiffness": [float(self.stiffness)] * 3,
                "law": self.law,
            },
            "cartesian_pd": {
                "force_cap": None if self.force_cap is None else float(self.force_cap)
            },
            "trajectory": {"speed": float(self.speed)},
            "human": {"region": self.region, "table": self.table},
        }
        if safety:
            out["safety"] = safety
        return out

    def apply_to(self, cfg: ScenarioConfig) -> ScenarioConfig:
        """``cfg`` run with this design, as the confirmation runs it (a new, validated config).

        Runs no Drake simulation (the config only: :func:`hrisafe.run_scenario` runs it).

        Sets the controller's period, the admittance gains and law, the PD's force cap, the
        task speed, the body region and the stop (see :meth:`to_config_dict`), and the
        disturbance push :meth:`disturbance_push`.
        """
        keys = self.to_config_dict()
        out = dc.replace(
            cfg,
            controller=dc.replace(cfg.controller, **keys["controller"]),
            admittance=dc.replace(cfg.admittance, **keys["admittance"]),
            cartesian_pd=dc.replace(cfg.cartesian_pd, **keys["cartesian_pd"]),
            trajectory=dc.replace(cfg.trajectory, **keys["trajectory"]),
            human=dc.replace(cfg.human, **keys["human"]),
            safety=dc.replace(cfg.safety, **keys.get("safety", {})),
        )
        return dc.replace(out, push=self.disturbance_push(out)).validate()

    def disturbance_push(self, cfg: ScenarioConfig, magnitude: float | None = None) -> PushConfig:
        """The constant push |F_d| on the tool tip from t = 0 that the design assumes.

        ``magnitude`` [N] replaces the design's |F_d| (a confirmation against another push).

        Without a body region (``human.mode`` none) it opposes the motion, the sign for which
        the design's error bound is the worst case; with one it points along the motion, into
        the body, the sign its force bounds assume (the estimate, which sees F_d - f, trips
        the stop only after the force has passed the threshold plus F_d).
        """
        f_d = abs(self.disturbance if magnitude is None else float(magnitude))  # [N]
        if f_d == 0.0:
            return dc.replace(cfg.push, profile="none")
        sign = -1.0 if cfg.human.mode == "none" else 1.0
        force = sign * f_d * approach_direction(cfg)
        return PushConfig(
            profile="constant",
            force=[float(f) for f in force],
            start=0.0,
            duration=cfg.push.duration,
        )

    def summary(self) -> dict:
        """Plain dict of every field (JSON-ready)."""
        return dc.asdict(self)

    def record(self, certificates: dict | None = None) -> dict:
        """This design's design.json record, not confirmed in Drake (``confirmed`` None), for
        :func:`hrisafe.assess`.

        Runs no Drake simulation (the reduced model's prediction and the certificates).

        Args:
            certificates: name -> certificate; computed (``certify_design``) when None.
        """
        # cvxpy and the reduced model's prediction load only when a record is asked for
        from hrisafe.optimization.design.record import python_record

        return python_record(self, certificates=certificates)


def push_stiffness(stiffness: float, kp: float) -> float:
    """Apparent stiffness at the tool under a push [N/m]: 1 / (1/K + 1/Kp) (series springs)."""
    return 1.0 / (1.0 / stiffness + 1.0 / kp)


def admittance_share(stiffness: float, kp: float) -> float:
    """The admittance's share of the tool's compliance under a push [-]: (1/K) / (1/K + 1/Kp)."""
    return (1.0 / stiffness) / (1.0 / stiffness + 1.0 / kp)


def stiffness_for_push(max_push_stiffness: float, kp: float) -> float:
    """Largest K [N/m] whose :func:`push_stiffness` is at most ``max_push_stiffness`` [N/mm]
    (inf when the PD's own Kp is below the bound)."""
    k_max = 1e3 * float(max_push_stiffness)  # [N/m]
    return float("inf") if k_max >= kp else 1.0 / (1.0 / k_max - 1.0 / kp)


def require_spec(spec) -> DesignSpec:
    """``spec`` itself if it is a :class:`DesignSpec` (None: the default request)."""
    if spec is None:
        return DesignSpec()
    if not isinstance(spec, DesignSpec):
        raise ParameterError(f"spec must be a DesignSpec; got {type(spec).__name__}")
    return spec

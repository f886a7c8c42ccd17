"""ISO/TS 15066:2016 Annex A: permissible speeds, energies and pressures per body region.

The maths of Annex A's two-body model of a transient contact (the basis of its Table A.4): the
robot (effective mass m_R) and the body region (effective mass m_H, spring constant k) collide;
the kinetic energy of their relative motion, 1/2 mu v_rel^2 with the reduced mass mu, is stored in
the region's spring, F^2 / (2k). Setting F to the region's transient force limit gives the energy
limit and the largest permissible relative speed. Annex A's equations are cited by content (the
formula), not by number.

The tool's pressure is this project's addition to Annex A (which leaves the contact area to the
user): the Gen3 tool tip is a rigid sphere (``TOOL_TIP_RADIUS``) pressed into linear tissue, see
:func:`contact_area`.

Units: SI throughout (masses [kg], forces [N], spring constants [N/m], speeds [m/s], energies [J],
lengths [m], areas [m^2]) except pressures, which are in N/cm^2 as Table A.2 prints them.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from hrisafe.errors import ParameterError, require_in_range, require_positive, require_vector
from hrisafe.models import gen3
from hrisafe.models.body_regions import DEFAULT_TABLE, BodyRegion, load_region, load_table
from hrisafe.models.contact_classification import classify_contact

TRANSIENT = "transient"
QUASI_STATIC = "quasi_static"
_PA_PER_N_PER_CM2 = 1.0e4  # [Pa per N/cm^2]


# --------------------------------------------------------------------------------------------
# Two-body model (ISO/TS 15066 Annex A)
# --------------------------------------------------------------------------------------------


def reduced_mass(human_mass: float, robot_mass: float) -> float:
    """Reduced mass mu = (1/m_H + 1/m_R)^-1 [kg] (ISO/TS 15066 Annex A, two-body model).

    Args:
        human_mass: effective mass of the body region m_H [kg] (Table A.3), > 0.
        robot_mass: effective mass of the robot m_R [kg], > 0.
    """
    m_h = float(require_positive("human_mass", human_mass))
    m_r = float(require_positive("robot_mass", robot_mass))
    return 1.0 / (1.0 / m_h + 1.0 / m_r)


def robot_effective_mass(moving_mass: float | None = None, payload: float = 0.0) -> float:
    """Robot effective mass of ISO/TS 15066 Annex A, m_R = M/2 + m_L [kg].

    Args:
        moving_mass: total mass of the robot's moving parts M [kg]; default
            :data:`hrisafe.models.gen3.MOVING_MASS` (shoulder to bracelet links of Kinova's
            GEN3_URDF_V12, 6.4915 kg).
        payload: effective payload m_L [kg] (tool and workpiece), >= 0.
    """
    m = gen3.MOVING_MASS if moving_mass is None else moving_mass
    m = float(require_positive("moving_mass", m))
    m_l = float(require_positive("payload", payload, allow_zero=True))
    return 0.5 * m + m_l


def transferred_energy(reduced_mass_kg: float, relative_speed: float) -> float:
    """Kinetic energy of the relative motion, E = 1/2 mu v_rel^2 [J] (ISO/TS 15066 Annex A).

    Args:
        reduced_mass_kg: mu [kg], > 0.
        relative_speed: v_rel [m/s], the speed of the robot relative to the body region.
    """
    mu = float(require_positive("reduced_mass", reduced_mass_kg))
    v = float(_require_scalar("relative_speed", relative_speed))
    return 0.5 * mu * v * v


def energy_from_force(force: float, spring_constant: float) -> float:
    """Energy in the body region's spring at force F, E = F^2 / (2k) [J] (ISO/TS 15066 Annex A).

    With F the region's transient force limit this is the region's energy limit (Table A.4; e.g.
    back/shoulders 420^2 / (2 * 35000) = 2.52 J).

    Args:
        force: contact force F [N], >= 0.
        spring_constant: effective spring constant k [N/m] (Table A.3 value x 1000), > 0.
    """
    f = float(require_positive("force", force, allow_zero=True))
    k = float(require_positive("spring_constant", spring_constant))
    return f * f / (2.0 * k)


def max_relative_speed(force_limit: float, reduced_mass_kg: float, spring_constant: float) -> float:
    """Permissible relative speed v_rel_max = F_max / sqrt(mu k) [m/s] (ISO/TS 15066 Annex A).

    Follows from 1/2 mu v^2 = F^2 / (2k).

    Args:
        force_limit: permissible transient force F_max [N], >= 0.
        reduced_mass_kg: mu [kg], > 0.
        spring_constant: k [N/m], > 0.
    """
    f = float(require_positive("force_limit", force_limit, allow_zero=True))
    mu = float(require_positive("reduced_mass", reduced_mass_kg))
    k = float(require_positive("spring_constant", spring_constant))
    return f / math.sqrt(mu * k)


def _require_scalar(name: str, value) -> float:
    """``value`` as a finite float, raising :class:`ParameterError` naming ``name`` otherwise."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a finite number; got {value!r}") from None
    if not math.isfinite(x):
        raise ParameterError(f"{name} must be a finite number; got {value!r}")
    return x


# --------------------------------------------------------------------------------------------
# Operational-space mass of the Gen3 (Drake)
# --------------------------------------------------------------------------------------------


@functools.cache
def _default_plant():
    plant, arm = gen3.make_gen3_plant()
    return plant, arm, plant.CreateDefaultContext()


def unit_direction(direction) -> np.ndarray:
    """``direction`` (3 numbers) scaled to unit length; raises if it is zero or not finite."""
    u = require_vector("direction", direction, 3)
    n = float(np.linalg.norm(u))
    if n < 1e-12:
        raise ParameterError(f"direction must be a non-zero 3-vector; got {u.tolist()}")
    return u / n


def operational_space_mass(
    direction=(0.0, 1.0, 0.0),
    q=None,
    payload: float = 0.0,
    actuator: gen3.ActuatorModel | None = None,
) -> float:
    """Apparent mass of the Gen3 at the tool flange along ``direction`` [kg].

    m_u = 1 / (u^T J_v M(q)^-1 J_v^T u) (Khatib's operational-space inertia, translational part),
    with J_v the 3x7 translational Jacobian of the origin of frame ``end_effector`` (the flange)
    in the world and M(q) Drake's mass matrix. It is the mass a force along u at the flange
    meets when the arm is at rest and its joints are free (no controller), and it lets the tool
    rotate freely. It depends on the pose; the Annex A estimate M/2 + m_L does not.

    Drake's mass matrix includes the reflected rotor inertia (gear_ratio^2 * rotor_inertia) of
    the plant's ``ActuatorModel`` (the default one unless ``actuator`` is given; pass
    ``ActuatorModel.bare()`` for the links alone). The reflected inertia raises m_u noticeably.

    A payload m_L is a point mass at the flange origin: M(q) + m_L J_v^T J_v (its kinetic energy
    1/2 m_L |J_v v|^2). ASSUMPTION: no payload rotational inertia, centre of mass at the flange.
    It raises m_u by at least m_L (exactly m_L when u is a principal direction of the 3x3
    operational-space inertia).

    Args:
        direction: u in the world frame (normalised here), default +y.
        q: joint positions [rad] (7); default :data:`hrisafe.models.gen3.HOME_Q`.
        payload: point mass at the flange [kg], >= 0.
        actuator: drive-train model; default ``ActuatorModel()``.

    Returns:
        m_u [kg].
    """
    from pydrake.multibody.tree import JacobianWrtVariable

    u = unit_direction(direction)
    q = gen3.HOME_Q if q is None else require_vector("q", q, gen3.NUM_JOINTS)
    m_l = float(require_positive("payload", payload, allow_zero=True))
    if actuator is None:
        plant, arm, ctx = _default_plant()
    else:
        plant, arm = gen3.make_gen3_plant(actuator)
        ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, arm.model_instance, q)
    mass = plant.CalcMassMatrix(ctx)  # [kg m^2 / kg m / kg] (7x7)
    j_v = plant.CalcJacobianTranslationalVelocity(
        ctx,
        JacobianWrtVariable.kV,
        arm.end_effector_frame,
        np.zeros(3),
        plant.world_frame(),
        plant.world_frame(),
    )  # [m/rad] (3x7)
    mass = mass + m_l * j_v.T @ j_v
    w = j_v.T @ u
    return float(1.0 / (w @ np.linalg.solve(mass, w)))


# --------------------------------------------------------------------------------------------
# Pressure under the spherical tool tip
# --------------------------------------------------------------------------------------------


def contact_indentation(force, spring_constant: float) -> np.ndarray:
    """Tissue indentation d = F / k [m] of a linear body region (Annex A's spring model).

    Args:
        force: contact force(s) F [N], >= 0 (scalar or array).
        spring_constant: k [N/m], > 0.
    """
    f = require_positive("force", force, allow_zero=True)
    k = float(require_positive("spring_constant", spring_constant))
    return f / k


def contact_area(force, spring_constant: float, radius: float = gen3.TOOL_TIP_RADIUS):
    """Contact area [m^2] of a rigid sphere of radius R pressed with force F into tissue.

    Model (ASSUMPTION: a rigid sphere into linear tissue, the flat tissue surface following the
    sphere): the indentation is d = F/k and the contact patch is the sphere's cap below the
    undeformed surface; its area projected on that surface (the disc of radius
    a = sqrt(d (2R - d))) is A = pi d (2R - d) for d < R and the full cross-section pi R^2 for
    d >= R. Pressure is force over this projected area. No Hertzian stress concentration and
    no tissue bulging are modelled.

    Args:
        force: F [N], >= 0 (scalar or array).
        spring_constant: k [N/m] of the region, > 0.
        radius: R [m] of the tool sphere, > 0; default
            :data:`hrisafe.models.gen3.TOOL_TIP_RADIUS` (0.02 m).

    Returns:
        A [m^2], a float for a scalar force, else an array.
    """
    r = float(require_positive("radius", radius))
    d = np.minimum(contact_indentation(force, spring_constant), r)
    area = np.pi * d * (2.0 * r - d)
    return float(area) if area.ndim == 0 else area


def contact_pressure(force, spring_constant: float, radius: float = gen3.TOOL_TIP_RADIUS):
    """Mean contact pressure p = F / A [N/cm^2] under the tool sphere (:func:`contact_area`).

    For d < R this is p = k / (pi (2R - F/k)): it starts at k / (2 pi R) as F -> 0+ and grows with
    F; past d = R it is F / (pi R^2). p(0) is 0 (no contact).

    Args:
        force: F [N], >= 0 (scalar or array).
        spring_constant: k [N/m], > 0.
        radius: R [m], > 0.
    """
    f = require_positive("force", force, allow_zero=True)
    area = np.asarray(contact_area(f, spring_constant, radius))
    with np.errstate(invalid="ignore", divide="ignore"):
        p = np.where(f > 0.0, f / np.where(area > 0.0, area, 1.0), 0.0) / _PA_PER_N_PER_CM2
    return float(p) if p.ndim == 0 else p


def pressure_limited_force(
    pressure_limit: float, spring_constant: float, radius: float = gen3.TOOL_TIP_RADIUS
) -> float:
    """Largest force [N] whose tool pressure (:func:`contact_pressure`) stays within the limit.

    Inverts p(F): with p_lim in Pa, F = k (2R - k / (pi p_lim)) while that indentation is below R
    (p_lim <= k / (pi R)), and F = pi R^2 p_lim beyond. If p_lim <= k / (2 pi R) every contact,
    however light, exceeds the limit: the result is 0.

    Args:
        pressure_limit: p_lim [N/cm^2], > 0.
        spring_constant: k [N/m], > 0.
        radius: R [m], > 0.
    """
    p = float(require_positive("pressure_limit", pressure_limit)) * _PA_PER_N_PER_CM2  # [Pa]
    k = float(require_positive("spring_constant", spring_constant))
    r = float(require_positive("radius", radius))
    if p <= k / (2.0 * math.pi * r):
        return 0.0
    if p <= k / (math.pi * r):
        return k * (2.0 * r - k / (math.pi * p))
    return math.pi * r * r * p


# --------------------------------------------------------------------------------------------
# Limits per body region
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RegionLimits:
    """Annex A limits of one body region for one robot (SI; pressures in N/cm^2).

    ``None`` in a transient field means transient contact with the region is not permitted
    (no transient limit in the table), so no speed or energy is permissible; ``note`` says so.

    Attributes:
        region, table: the body region and the table its numbers come from.
        quasi_static_force_N, transient_force_N: force limits [N].
        spring_constant_N_per_m: k [N/m]. effective_mass_kg: m_H [kg].
        moving_mass_kg: M [kg] (None if ``effective_mass`` overrode m_R). payload_kg: m_L [kg].
        robot_effective_mass_kg: m_R [kg]; robot_mass_basis says how it was obtained.
        reduced_mass_kg: mu [kg]. max_speed_m_s: F_tr / sqrt(mu k) [m/s].
        energy_limit_J: F_tr^2 / (2k) [J].
        pressure_limits_N_per_cm2: every body area's quasi-static limit.
        pressure_body_area: the area checked (the most restrictive by default).
        quasi_static_pressure_limit_N_per_cm2, transient_pressure_limit_N_per_cm2: its limits.
        tool_tip_radius_m: R of the tool sphere [m].
        quasi_static_pressure_at_force_limit_N_per_cm2, transient_pressure_at_force_limit_N_per_cm2:
            tool pressure at the force limits; pressure_ok_at_*: whether it is within the limit.
        quasi_static_pressure_limited_force_N, transient_pressure_limited_force_N: the largest
            force the tool may apply before the pressure limit is reached [N].
        max_speed_pressure_limited_m_s: min(F_tr, pressure-limited F_tr) / sqrt(mu k) [m/s].
        direction: u of the operational-space mass (world frame, unit).
        operational_space_mass_kg: m_u at the flange along u at the pose used [kg].
        operational_reduced_mass_kg, operational_max_speed_m_s: mu and v_max with m_u as m_R.
        note, source: remarks and citations.
    """

    region: str
    table: str
    quasi_static_force_N: float
    transient_force_N: float | None
    transient_permitted: bool
    spring_constant_N_per_m: float
    effective_mass_kg: float
    moving_mass_kg: float | None
    payload_kg: float
    robot_effective_mass_kg: float
    robot_mass_basis: str
    reduced_mass_kg: float
    max_speed_m_s: float | None
    energy_limit_J: float | None
    pressure_limits_N_per_cm2: dict[str, float]
    pressure_body_area: str
    quasi_static_pressure_limit_N_per_cm2: float
    transient_pressure_limit_N_per_cm2: float | None
    tool_tip_radius_m: float
    quasi_static_pressure_at_force_limit_N_per_cm2: float
    pressure_ok_at_quasi_static_force_limit: bool
    quasi_static_pressure_limited_force_N: float
    transient_pressure_at_force_limit_N_per_cm2: float | None
    pressure_ok_at_transient_force_limit: bool | None
    transient_pressure_limited_force_N: float | None
    max_speed_pressure_limited_m_s: float | None
    direction: tuple[float, float, float] | None
    operational_space_mass_kg: float | None
    operational_reduced_mass_kg: float | None
    operational_max_speed_m_s: float | None
    note: str
    source: str

    def to_dict(self) -> dict:
        """Plain JSON-ready dict (``None`` stays ``None``)."""
        d = dataclasses.asdict(self)
        d["direction"] = None if self.direction is None else list(self.direction)
        return d


def region_limits(
    region: str | BodyRegion,
    robot_mass: float | None = None,
    payload: float = 0.0,
    direction=(0.0, 1.0, 0.0),
    *,
    table: str = DEFAULT_TABLE,
    effective_mass: float | None = None,
    body_area: str | None = None,
    tool_radius: float = gen3.TOOL_TIP_RADIUS,
    q=None,
    operational_mass: float | bool | None = True,
) -> RegionLimits:
    """Annex A limits of one body region: force, speed, energy and tool pressure.

    Args:
        region: region name in ``table``, or a :class:`BodyRegion`.
        robot_mass: total mass of the robot's moving parts M [kg] for m_R = M/2 + m_L;
            default :data:`hrisafe.models.gen3.MOVING_MASS`.
        payload: m_L [kg], >= 0 (Annex A's m_R, and a point mass at the flange for m_u).
        direction: u for the operational-space mass (world frame).
        table: the table ``region`` is looked up in (ignored for a :class:`BodyRegion`).
        effective_mass: m_R [kg] to use instead of M/2 + m_L (e.g. a measured or
            operational-space mass).
        body_area: the body area whose pressure limit is checked; default the most restrictive.
        tool_radius: R of the tool sphere [m].
        q: joint positions [rad] for m_u; default HOME_Q.
        operational_mass: ``True`` computes m_u with Drake (:func:`operational_space_mass`),
            a number uses that m_u [kg], ``False``/``None`` leaves it out.

    Returns:
        :class:`RegionLimits`.
    """
    r = region if isinstance(region, BodyRegion) else load_region(region, table)
    m_l = float(require_positive("payload", payload, allow_zero=True))
    if effective_mass is not None:
        m_r = float(require_positive("effective_mass", effective_mass))
        moving, basis = None, "effective mass given by the user"
    else:
        moving = gen3.MOVING_MASS if robot_mass is None else robot_mass
        moving = float(require_positive("robot_mass", moving))
        m_r = robot_effective_mass(moving, m_l)
        basis = f"Annex A m_R = M/2 + m_L = {moving:g}/2 + {m_l:g} kg"
    radius = float(require_positive("tool_radius", tool_radius))
    if r.effective_mass is None:
        raise ParameterError(f"body region {r.name!r} ({r.table}) has no effective mass m_H")
    mu = reduced_mass(r.effective_mass, m_r)
    k = r.spring_constant

    if operational_mass is True:
        u = unit_direction(direction)
        m_u = operational_space_mass(u, q=q, payload=m_l)
    elif operational_mass is False or operational_mass is None:
        u, m_u = None, None
    else:
        u = unit_direction(direction)
        m_u = float(require_positive("operational_mass", operational_mass))

    area = r.governing_pressure_area if body_area is None else body_area
    p_qs_lim = r.pressure_limit(area)
    p_qs = contact_pressure(r.quasi_static_force, k, radius)
    f_qs_p = pressure_limited_force(p_qs_lim, k, radius)

    notes = []
    if r.transient_permitted:
        f_tr = r.transient_force
        v_max = max_relative_speed(f_tr, mu, k)
        e_max = energy_from_force(f_tr, k)
        p_tr_lim = r.pressure_limit(area, transient=True)
        p_tr = contact_pressure(f_tr, k, radius)
        p_tr_ok = bool(p_tr <= p_tr_lim)
        f_tr_p = pressure_limited_force(p_tr_lim, k, radius)
        v_p = max_relative_speed(min(f_tr, f_tr_p), mu, k)
        mu_u = None if m_u is None else reduced_mass(r.effective_mass, m_u)
        v_u = None if m_u is None else max_relative_speed(f_tr, mu_u, k)
        if not p_tr_ok:
            notes.append(
                f"tool pressure at the transient force limit {p_tr:.3g} N/cm^2 exceeds "
                f"{p_tr_lim:g} N/cm^2 ({area}): the pressure limits the force to {f_tr_p:.3g} N"
            )
    else:
        f_tr = v_max = e_max = p_tr_lim = p_tr = p_tr_ok = f_tr_p = v_p = v_u = None
        mu_u = None if m_u is None else reduced_mass(r.effective_mass, m_u)
        notes.append("transient contact not permitted (no transient limit): no speed permissible")
    if p_qs > p_qs_lim:
        notes.append(
            f"tool pressure at the quasi-static force limit {p_qs:.3g} N/cm^2 exceeds "
            f"{p_qs_lim:g} N/cm^2 ({area}): the pressure limits the force to {f_qs_p:.3g} N"
        )
    return RegionLimits(
        region=r.name,
        table=r.table,
        quasi_static_force_N=r.quasi_static_force,
        transient_force_N=f_tr,
        transient_permitted=r.transient_permitted,
        spring_constant_N_per_m=k,
        effective_mass_kg=r.effective_mass,
        moving_mass_kg=moving,
        payload_kg=m_l,
        robot_effective_mass_kg=m_r,
        robot_mass_basis=basis,
        reduced_mass_kg=mu,
        max_speed_m_s=v_max,
        energy_limit_J=e_max,
        pressure_limits_N_per_cm2=dict(r.pressure_limits),
        pressure_body_area=area,
        quasi_static_pressure_limit_N_per_cm2=p_qs_lim,
        transient_pressure_limit_N_per_cm2=p_tr_lim,
        tool_tip_radius_m=radius,
        quasi_static_pressure_at_force_limit_N_per_cm2=p_qs,
        pressure_ok_at_quasi_static_force_limit=bool(p_qs <= p_qs_lim),
        quasi_static_pressure_limited_force_N=f_qs_p,
        transient_pressure_at_force_limit_N_per_cm2=p_tr,
        pressure_ok_at_transient_force_limit=p_tr_ok,
        transient_pressure_limited_force_N=f_tr_p,
        max_speed_pressure_limited_m_s=v_p,
        direction=None if u is None else tuple(float(x) for x in u),
        operational_space_mass_kg=m_u,
        operational_reduced_mass_kg=mu_u,
        operational_max_speed_m_s=v_u,
        note="; ".join(notes),
        source=r.source,
    )


def all_region_limits(
    table: str = DEFAULT_TABLE,
    robot_mass: float | None = None,
    payload: float = 0.0,
    direction=(0.0, 1.0, 0.0),
    **kwargs,
) -> list[RegionLimits]:
    """:func:`region_limits` for every region of ``table``, in the table's order.

    The operational-space mass is computed once and shared. Keyword arguments are passed on.
    """
    regions = load_table(table)
    if kwargs.get("operational_mass", True) is True:
        kwargs["operational_mass"] = operational_space_mass(
            direction, q=kwargs.get("q"), payload=payload
        )
    return [
        region_limits(r, robot_mass, payload, direction, table=table, **kwargs)
        for r in regions.values()
    ]


# --------------------------------------------------------------------------------------------
# Assessment of a simulated run
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class EpisodeAssessment:
    """One contact episode checked against a body region's limits.

    Margins are limit - value (>= 0 passes); ratios are value / limit (<= 1 passes). A
    transient episode on a region where transient contact is not permitted fails, with
    ``force_limit_N`` ``None`` and an infinite ratio.

    Attributes:
        kind: ``"transient"`` or ``"quasi_static"``.
        start_time_s, end_time_s, peak_time_s: the episode's times [s].
        peak_force_N: largest force magnitude in the episode [N].
        force_limit_N, force_margin_N, force_ratio: against the limit of ``kind``.
        peak_pressure_N_per_cm2: tool pressure at the peak force (sphere model).
        pressure_limit_N_per_cm2, pressure_margin_N_per_cm2, pressure_ratio: likewise.
        force_ok, pressure_ok, passed: the verdicts (passed = both).
        note: why it failed, if it did.
    """

    kind: str
    start_time_s: float
    end_time_s: float
    peak_time_s: float
    peak_force_N: float
    force_limit_N: float | None
    force_margin_N: float | None
    force_ratio: float
    force_ok: bool
    peak_pressure_N_per_cm2: float
    pressure_limit_N_per_cm2: float | None
    pressure_margin_N_per_cm2: float | None
    pressure_ratio: float
    pressure_ok: bool
    passed: bool
    note: str = ""


@dataclass(frozen=True)
class RunAssessment:
    """Every contact episode of a run against one body region (pass = all episodes pass).

    Attributes:
        region, table, pressure_body_area: what was checked against.
        tool_tip_radius_m, spring_constant_N_per_m: the pressure model's parameters.
        episodes: one :class:`EpisodeAssessment` per contact episode, in time order.
        passed: True when every episode passed (also when there was no contact).
        max_force_ratio, max_pressure_ratio: worst ratios over the episodes (0 with none).
    """

    region: str
    table: str
    pressure_body_area: str
    tool_tip_radius_m: float
    spring_constant_N_per_m: float
    episodes: tuple[EpisodeAssessment, ...] = field(default_factory=tuple)
    passed: bool = True
    max_force_ratio: float = 0.0
    max_pressure_ratio: float = 0.0

    def to_dict(self) -> dict:
        """Plain dict (infinite ratios stay ``inf``; ``hrisafe.io.write_json`` writes null)."""
        return dataclasses.asdict(self)


def assess_episodes(
    episodes: Sequence,
    region: str | BodyRegion,
    *,
    table: str = DEFAULT_TABLE,
    body_area: str | None = None,
    tool_radius: float = gen3.TOOL_TIP_RADIUS,
) -> RunAssessment:
    """Check classified contact episodes against a body region's force and pressure limits.

    Each episode (anything with ``start_time``, ``end_time``, ``peak_time``, ``peak_force`` [N]
    and ``kind`` "transient" | "quasi_static", such as
    :class:`hrisafe.models.contact_classification.ContactEpisode`) is compared with the
    region's limit for its kind: quasi-static force and pressure (Table A.2), or transient force
    and pressure (Table A.2 multiplier; thesis table: IMF and PSP). The pressure is the tool
    sphere's mean pressure at the peak force (:func:`contact_pressure`).

    Args:
        episodes: the contact episodes, in time order.
        region: region name in ``table`` or a :class:`BodyRegion`.
        table: table of ``region``.
        body_area: body area whose pressure limit applies; default the most restrictive.
        tool_radius: R of the tool sphere [m].
    """
    r = region if isinstance(region, BodyRegion) else load_region(region, table)
    radius = float(require_positive("tool_radius", tool_radius))
    area = r.governing_pressure_area if body_area is None else body_area
    r.pressure_limit(area)  # validates body_area
    out = []
    for i, ep in enumerate(episodes):
        kind = str(ep.kind)
        if kind not in (TRANSIENT, QUASI_STATIC):
            raise ParameterError(
                f"episodes[{i}].kind must be 'transient' or 'quasi_static'; got {kind!r}"
            )
        peak = float(require_positive(f"episodes[{i}].peak_force", ep.peak_force, allow_zero=True))
        transient = kind == TRANSIENT
        f_lim = r.transient_force if transient else r.quasi_static_force
        p_lim = r.pressure_limit(area, transient=transient)
        p = contact_pressure(peak, r.spring_constant, radius)
        notes = []
        if f_lim is None:
            f_margin, f_ratio, f_ok = None, math.inf, False
            p_margin, p_ratio, p_ok = None, math.inf, False
            notes.append(f"transient contact with {r.name} is not permitted ({r.table})")
        else:
            f_margin, f_ratio = f_lim - peak, peak / f_lim
            f_ok = peak <= f_lim
            p_margin, p_ratio = p_lim - p, p / p_lim
            p_ok = p <= p_lim
            if not f_ok:
                notes.append(f"peak force {peak:.4g} N > {kind} limit {f_lim:g} N")
            if not p_ok:
                notes.append(f"tool pressure {p:.4g} N/cm^2 > {kind} limit {p_lim:g} N/cm^2")
        out.append(
            EpisodeAssessment(
                kind=kind,
                start_time_s=float(ep.start_time),
                end_time_s=float(ep.end_time),
                peak_time_s=float(ep.peak_time),
                peak_force_N=peak,
                force_limit_N=f_lim,
                force_margin_N=f_margin,
                force_ratio=f_ratio,
                force_ok=bool(f_ok),
                peak_pressure_N_per_cm2=p,
                pressure_limit_N_per_cm2=p_lim,
                pressure_margin_N_per_cm2=p_margin,
                pressure_ratio=p_ratio,
                pressure_ok=bool(p_ok),
                passed=bool(f_ok and p_ok),
                note="; ".join(notes),
            )
        )
    return RunAssessment(
        region=r.name,
        table=r.table,
        pressure_body_area=area,
        tool_tip_radius_m=radius,
        spring_constant_N_per_m=r.spring_constant,
        episodes=tuple(out),
        passed=all(e.passed for e in out),
        max_force_ratio=max((e.force_ratio for e in out), default=0.0),
        max_pressure_ratio=max((e.pressure_ratio for e in out), default=0.0),
    )


def assess_run(
    times,
    contact_forces,
    region: str | BodyRegion,
    *,
    table: str = DEFAULT_TABLE,
    contact_threshold: float | None = None,
    body_area: str | None = None,
    tool_radius: float = gen3.TOOL_TIP_RADIUS,
) -> RunAssessment:
    """Assess a simulated run's contact force trace against a body region (Annex A limits).

    The trace is split into contact episodes and each is classified transient or quasi-static
    by :func:`hrisafe.models.contact_classification.classify_contact` (IFA definitions, thesis
    section 2.4); each episode is then checked by :func:`assess_episodes`.

    Args:
        times: sample times [s], (N,), strictly increasing.
        contact_forces: contact force [N]: (N, 3) vectors (their norm is used) or (N,) values
            (magnitudes or one signed component; the absolute value is used, as the classifier
            does).
        region: region name in ``table`` or a :class:`BodyRegion`.
        table: table of ``region``.
        contact_threshold: force [N] above which the tool is in contact; default: the
            classifier's own default.
        body_area: body area whose pressure limit applies; default the most restrictive.
        tool_radius: R of the tool sphere [m].
    """
    t = _require_times("times", times)
    f = np.asarray(require_in_range("contact_forces", contact_forces), dtype=float)
    f = np.linalg.norm(f, axis=1) if f.ndim == 2 and f.shape[1] == 3 else np.abs(f)
    if f.shape != t.shape:
        raise ParameterError(
            f"contact_forces must have shape ({t.size},) or ({t.size}, 3) to match times; "
            f"got {np.shape(contact_forces)}"
        )
    kwargs = {}
    if contact_threshold is not None:
        kwargs["contact_threshold"] = float(
            require_positive("contact_threshold", contact_threshold)
        )
    episodes = classify_contact(t, f, **kwargs)
    return assess_episodes(
        episodes, region, table=table, body_area=body_area, tool_radius=tool_radius
    )


def _require_times(name: str, value) -> np.ndarray:
    """``value`` as a finite, strictly increasing 1-D float array (sample times)."""
    t = np.asarray(require_in_range(name, value), dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise ParameterError(f"{name} must be a 1-D array of >= 2 samples; got shape {t.shape}")
    if np.any(np.diff(t) <= 0.0):
        i = int(np.argmax(np.diff(t) <= 0.0))
        raise ParameterError(
            f"{name} must be strictly increasing; got {name}[{i}] = {t[i]:g} >= "
            f"{name}[{i + 1}] = {t[i + 1]:g}"
        )
    return t

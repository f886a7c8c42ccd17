"""ISO/TS 15066 Annex A limits of each body region for the Gen3: force, speed, energy, pressure.

:func:`region_limits` puts a region's force and pressure limits (Table A.2, or the thesis's
table) beside what they permit for this robot: the largest relative speed and the transferred
energy of Annex A's two-body model (:mod:`hrisafe.analysis.iso15066`) with the robot's
effective mass from Annex A (M/2 + m_L) and from Drake (:func:`operational_space_mass`, the
apparent mass at the flange along the motion), and the forces the tool's pressure permits.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from hrisafe.analysis.iso15066 import (
    contact_pressure,
    energy_from_force,
    max_relative_speed,
    pressure_limited_force,
    reduced_mass,
    robot_effective_mass,
)
from hrisafe.errors import ParameterError, require_positive, require_vector
from hrisafe.models import gen3
from hrisafe.models.body_regions import DEFAULT_TABLE, BodyRegion, load_region, load_table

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

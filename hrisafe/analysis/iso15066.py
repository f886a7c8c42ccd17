"""ISO/TS 15066:2016 Annex A maths: the two-body model of a transient contact, the tool's pressure.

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

The body regions' limits for the Gen3 are in :mod:`hrisafe.analysis.iso15066_limits`; a
simulated run's contacts are checked against them in :mod:`hrisafe.analysis.iso15066_runs`.
"""

from __future__ import annotations

import math

import numpy as np

from hrisafe.errors import ParameterError, require_positive
from hrisafe.models import gen3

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

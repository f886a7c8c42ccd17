"""ISO/TS 15066 Annex A maths against hand-computed examples, Drake's forward dynamics and
numeric integration."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce, MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable, RotationalInertia, SpatialInertia

from hrisafe.analysis import iso15066 as iso
from hrisafe.analysis import iso15066_limits, iso15066_runs
from hrisafe.errors import ParameterError, UnknownNameError
from hrisafe.models import gen3

# M of the Gen3's moving links (GEN3_URDF_V12), summed by hand:
# 1.3773 + 1.1636 + 1.1636 + 0.9302 + 0.6781 + 0.6781 + 0.5006 = 6.4915 kg -> m_R = 3.24575 kg
M_MOVING = 6.4915
M_R = 3.24575


def test_robot_effective_mass_is_half_moving_mass_plus_payload():
    assert iso.robot_effective_mass() == pytest.approx(M_R, abs=1e-12)
    # 6.4915 / 2 + 0.5 = 3.74575
    assert iso.robot_effective_mass(payload=0.5) == pytest.approx(3.74575, abs=1e-12)
    assert iso.robot_effective_mass(10.0, 1.0) == 6.0


def test_reduced_mass_neck_by_hand():
    # neck m_H = 1.2 kg (Table A.3): mu = 1.2 * 3.24575 / (1.2 + 3.24575) = 3.8949 / 4.44575
    assert iso.reduced_mass(1.2, M_R) == pytest.approx(3.8949 / 4.44575, rel=1e-12)
    assert iso.reduced_mass(1.2, M_R) == pytest.approx(0.876095, abs=1e-6)
    # Two equal masses: mu = m/2.
    assert iso.reduced_mass(4.0, 4.0) == 2.0


def test_back_shoulders_limits_by_hand():
    lim = iso15066_limits.region_limits("back_shoulders", operational_mass=False)
    # F_tr = 2 * 210 = 420 N (Table A.2), k = 35 N/mm = 35000 N/m (Table A.3), m_H = 40 kg.
    assert lim.transient_force_N == 420.0
    assert lim.spring_constant_N_per_m == 35000.0
    # E = 420^2 / (2 * 35000) = 176400 / 70000 = 2.52 J; Table A.4 prints 2.5 J.
    assert lim.energy_limit_J == pytest.approx(2.52, abs=1e-12)
    assert round(lim.energy_limit_J, 1) == 2.5
    # mu = 40 * 3.24575 / 43.24575 = 129.83 / 43.24575 = 3.002144 kg
    assert lim.reduced_mass_kg == pytest.approx(129.83 / 43.24575, rel=1e-12)
    # v = 420 / sqrt(3.002144 * 35000) = 420 / sqrt(105075.0) = 420 / 324.153 = 1.29568 m/s
    assert lim.max_speed_m_s == pytest.approx(1.29568, abs=1e-5)
    assert lim.robot_effective_mass_kg == pytest.approx(M_R)
    assert lim.moving_mass_kg == pytest.approx(M_MOVING)


def test_thesis_larynx_limits_by_hand():
    lim = iso15066_limits.region_limits(
        "neck_front_larynx", table="thesis_table_1", operational_mass=False
    )
    # IMF = 35 N, CC = 10 N/mm = 10000 N/m (thesis Table 1); m_H = 1.2 kg (neck, Table A.3).
    # E = 35^2 / (2 * 10000) = 1225 / 20000 = 0.06125 J
    assert lim.energy_limit_J == pytest.approx(0.06125, abs=1e-12)
    # mu = 0.876095 kg; v = 35 / sqrt(0.876095 * 10000) = 35 / 93.600 = 0.373932 m/s
    assert lim.max_speed_m_s == pytest.approx(0.373932, abs=1e-5)


# Energy limits F_tr^2 / (2k), with F_tr = 2 x quasi-static force (Table A.2), k (Table A.3):
TABLE_A4_DERIVED = {
    "back_shoulders": 420**2 / (2 * 35000),  # 2.52 J
    "chest": 280**2 / (2 * 25000),  # 1.568 J
    "abdomen": 220**2 / (2 * 10000),  # 2.42 J
    "pelvis": 360**2 / (2 * 25000),  # 2.592 J
    "upper_arm_elbow": 300**2 / (2 * 30000),  # 1.5 J
    "lower_arm_wrist": 320**2 / (2 * 40000),  # 1.28 J
    "hand_fingers": 280**2 / (2 * 75000),  # 0.5227 J
    "thighs_knees": 440**2 / (2 * 50000),  # 1.936 J
    "lower_legs": 260**2 / (2 * 60000),  # 0.5633 J
}


def test_energy_limits_and_energy_balance_for_all_regions():
    limits = {lim.region: lim for lim in iso15066_limits.all_region_limits(operational_mass=False)}
    for name, energy in TABLE_A4_DERIVED.items():
        lim = limits[name]
        assert lim.energy_limit_J == pytest.approx(energy, rel=1e-12)
        # Energy balance of the two-body model: 1/2 mu v_max^2 = F^2 / (2k).
        kinetic = iso.transferred_energy(lim.reduced_mass_kg, lim.max_speed_m_s)
        assert kinetic == pytest.approx(energy, rel=1e-12)
    for name in ("skull_forehead", "face", "neck"):
        lim = limits[name]
        assert lim.transient_force_N is None and not lim.transient_permitted
        assert lim.max_speed_m_s is None and lim.energy_limit_J is None
        assert "not permitted" in lim.note


def test_energy_and_speed_formulas():
    # E = 1/2 * 2 kg * (3 m/s)^2 = 9 J; F^2/(2k) = 100^2 / (2 * 5000) = 1 J
    assert iso.transferred_energy(2.0, 3.0) == 9.0
    assert iso.energy_from_force(100.0, 5000.0) == 1.0
    # v = 100 / sqrt(2 * 5000) = 100 / 100 = 1 m/s
    assert iso.max_relative_speed(100.0, 2.0, 5000.0) == pytest.approx(1.0, rel=1e-15)


def test_effective_mass_override_and_payload():
    lim = iso15066_limits.region_limits("chest", effective_mass=10.0, operational_mass=False)
    # mu = 40 * 10 / 50 = 8 kg; v = 280 / sqrt(8 * 25000) = 280 / 447.214 = 0.626099 m/s
    assert lim.robot_effective_mass_kg == 10.0 and lim.moving_mass_kg is None
    assert lim.reduced_mass_kg == pytest.approx(8.0)
    assert lim.max_speed_m_s == pytest.approx(280 / math.sqrt(200000.0), rel=1e-12)
    lim = iso15066_limits.region_limits(
        "chest", robot_mass=8.0, payload=1.0, operational_mass=False
    )
    assert lim.robot_effective_mass_kg == 5.0  # 8 / 2 + 1


# --- operational-space mass vs. Drake's forward dynamics -------------------------------------


def _flange_acceleration_under_unit_force(u, q, payload=0.0):
    """Flange acceleration [m/s^2] at rest under a 1 N force along u applied at the flange,
    gravity cancelled by the applied generalized force. Forward dynamics by Drake."""
    plant = MultibodyPlant(0.0)
    arm = gen3.add_gen3(plant)
    if payload > 0.0:
        body = plant.AddRigidBody(
            "payload",
            arm.model_instance,
            SpatialInertia.MakeFromCentralInertia(
                payload, np.zeros(3), RotationalInertia(0.0, 0.0, 0.0)
            ),
        )
        plant.WeldFrames(arm.end_effector_frame, body.body_frame(), RigidTransform())
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    plant.get_actuation_input_port().FixValue(ctx, np.zeros(7))
    plant.get_applied_generalized_force_input_port().FixValue(
        ctx, -plant.CalcGravityGeneralizedForces(ctx)
    )
    ee_body = arm.end_effector_frame.body()
    p_BoEo_B = arm.end_effector_frame.GetFixedPoseInBodyFrame().translation()
    push = ExternallyAppliedSpatialForce()
    push.body_index = ee_body.index()
    push.p_BoBq_B = p_BoEo_B
    push.F_Bq_W = SpatialForce(np.zeros(3), np.asarray(u, float))
    plant.get_applied_spatial_force_input_port().FixValue(ctx, [push])
    vdot = plant.EvalTimeDerivatives(ctx).CopyToVector()[7:]
    j_v = plant.CalcJacobianTranslationalVelocity(
        ctx,
        JacobianWrtVariable.kV,
        arm.end_effector_frame,
        np.zeros(3),
        plant.world_frame(),
        plant.world_frame(),
    )
    return j_v @ vdot  # v = 0: no J_dot v term


@pytest.mark.parametrize(
    "u, q",
    [
        ((0.0, 1.0, 0.0), gen3.HOME_Q),
        ((1.0, 0.0, 0.0), gen3.HOME_Q),
        ((0.0, 0.0, 1.0), gen3.HOME_Q),
        ((1.0, -2.0, 0.5), np.array([0.3, 0.4, 2.8, -1.9, 0.2, 0.9, 1.2])),
    ],
)
def test_operational_space_mass_matches_forward_dynamics(u, q):
    u_hat = np.asarray(u) / np.linalg.norm(u)
    a = _flange_acceleration_under_unit_force(u_hat, q)
    expected = 1.0 / float(u_hat @ a)  # m_u = F / (u . a) with |F| = 1 N
    assert iso15066_limits.operational_space_mass(u, q=q) == pytest.approx(expected, rel=1e-8)


def test_operational_space_mass_with_payload_matches_welded_body():
    u = np.array([0.0, 1.0, 0.0])
    a = _flange_acceleration_under_unit_force(u, gen3.HOME_Q, payload=1.5)
    assert iso15066_limits.operational_space_mass(u, payload=1.5) == pytest.approx(
        1.0 / (u @ a), rel=1e-8
    )
    # With L the 3x3 operational-space inertia, a point mass adds m_L I to L (Woodbury), so
    # f(m) = 1 / (u^T (L + m I)^-1 u) has f' = f^2 u^T (L + m I)^-2 u >= 1 (Cauchy-Schwarz):
    # the payload adds at least m_L (exactly m_L along an eigenvector of L).
    m0 = iso15066_limits.operational_space_mass(u)
    assert iso15066_limits.operational_space_mass(u, payload=1.5) >= m0 + 1.5 - 1e-9


def test_operational_space_mass_includes_reflected_rotor_inertia():
    bare = iso15066_limits.operational_space_mass((0, 1, 0), actuator=gen3.ActuatorModel.bare())
    assert iso15066_limits.operational_space_mass((0, 1, 0)) > bare * 1.2


# --- pressure under the spherical tool tip ---------------------------------------------------


@pytest.mark.parametrize("d", [0.0005, 0.004, 0.012, 0.0199, 0.03])
def test_cap_area_matches_numeric_integration(d):
    """Projected area of the sphere below the undeformed tissue surface, counted on a grid:
    points (x, y) where the sphere surface z = R - sqrt(R^2 - x^2 - y^2) lies within depth d."""
    r = 0.02
    k = 50000.0
    n = 1601
    x = np.linspace(-r, r, n)
    dx = x[1] - x[0]
    xx, yy = np.meshgrid(x, x)
    rho2 = xx**2 + yy**2
    inside = rho2 <= r * r
    depth = np.full_like(rho2, np.inf)
    depth[inside] = r - np.sqrt(r * r - rho2[inside])
    numeric = np.count_nonzero(depth <= d) * dx * dx
    assert iso.contact_area(k * d, k, r) == pytest.approx(numeric, rel=5e-3)


def test_contact_pressure_by_hand():
    # F = 100 N, k = 50000 N/m: d = 0.002 m; A = pi * 0.002 * (0.04 - 0.002) = 2.38761e-4 m^2;
    # p = 100 / 2.38761e-4 = 418828 Pa = 41.8828 N/cm^2
    assert iso.contact_indentation(100.0, 50000.0) == pytest.approx(0.002)
    assert iso.contact_area(100.0, 50000.0) == pytest.approx(math.pi * 0.002 * 0.038, rel=1e-12)
    assert iso.contact_pressure(100.0, 50000.0) == pytest.approx(41.8828, abs=1e-3)
    # Beyond d = R: A = pi R^2 = 1.256637e-3 m^2; F = 2000 N on k = 50000 (d = 0.04 m):
    # p = 2000 / 1.256637e-3 = 1.591549e6 Pa = 159.1549 N/cm^2
    assert iso.contact_pressure(2000.0, 50000.0) == pytest.approx(159.1549, abs=1e-3)
    assert iso.contact_pressure(0.0, 50000.0) == 0.0
    np.testing.assert_allclose(
        iso.contact_pressure(np.array([0.0, 100.0]), 50000.0), [0.0, 41.8828], atol=1e-3
    )


@pytest.mark.parametrize("p_lim, k", [(140.0, 50000.0), (60.0, 75000.0), (300.0, 75000.0)])
def test_pressure_limited_force_inverts_pressure(p_lim, k):
    f = iso.pressure_limited_force(p_lim, k)
    assert f > 0
    assert iso.contact_pressure(f, k) == pytest.approx(p_lim, rel=1e-10)
    assert iso.contact_pressure(0.99 * f, k) < p_lim


def test_temple_pressure_exceeded_at_any_force():
    # k / (2 pi R) = 150000 / (2 pi 0.02) = 1.19366e6 Pa = 119.4 N/cm^2 > temple 110 N/cm^2
    assert iso.pressure_limited_force(110.0, 150000.0) == 0.0
    lim = iso15066_limits.region_limits("skull_forehead", operational_mass=False)
    assert lim.pressure_body_area == "temple"
    assert lim.quasi_static_pressure_limited_force_N == 0.0
    assert not lim.pressure_ok_at_quasi_static_force_limit
    assert "exceeds" in lim.note
    forehead = iso15066_limits.region_limits(
        "skull_forehead", body_area="middle_of_forehead", operational_mass=False
    )
    assert forehead.pressure_ok_at_quasi_static_force_limit


def test_transient_pressure_limit_is_twice_quasi_static():
    lim = iso15066_limits.region_limits("chest", operational_mass=False)
    assert lim.pressure_body_area == "sternum"
    assert lim.quasi_static_pressure_limit_N_per_cm2 == 120.0
    assert lim.transient_pressure_limit_N_per_cm2 == 240.0


# --- assessment of contact episodes ----------------------------------------------------------


def _episode(kind, peak, t0=0.0):
    return SimpleNamespace(
        kind=kind, start_time=t0, end_time=t0 + 0.2, peak_time=t0 + 0.1, peak_force=peak
    )


def test_assess_episodes_pass_and_fail_on_chest():
    run = iso15066_runs.assess_episodes(
        [_episode("quasi_static", 100.0), _episode("transient", 300.0, 1.0)], "chest"
    )
    qs, tr = run.episodes
    # quasi-static: 100 N vs 140 N (Table A.2): margin 40 N, ratio 100/140
    assert qs.force_limit_N == 140.0 and qs.force_margin_N == 40.0
    assert qs.force_ratio == pytest.approx(100 / 140)
    # pressure: d = 100/25000 = 0.004 m, A = pi 0.004 (0.036) = 4.52389e-4 m^2,
    # p = 221049 Pa = 22.1049 N/cm^2 vs sternum 120 N/cm^2
    assert qs.peak_pressure_N_per_cm2 == pytest.approx(22.1049, abs=1e-3)
    assert qs.pressure_limit_N_per_cm2 == 120.0
    assert qs.passed
    # transient: 300 N vs 2 x 140 = 280 N: fails by 20 N
    assert tr.force_limit_N == 280.0 and tr.force_margin_N == -20.0 and not tr.force_ok
    assert tr.pressure_ok and not tr.passed
    assert not run.passed
    assert run.max_force_ratio == pytest.approx(300 / 280)


def test_assess_episodes_transient_on_neck_not_permitted():
    run = iso15066_runs.assess_episodes([_episode("transient", 10.0)], "neck")
    (ep,) = run.episodes
    assert not ep.passed and ep.force_limit_N is None and ep.force_ratio == math.inf
    assert "not permitted" in ep.note
    assert iso15066_runs.assess_episodes([_episode("quasi_static", 10.0)], "neck").passed
    assert iso15066_runs.assess_episodes([], "neck").passed


def test_assess_episodes_thesis_table_uses_psp():
    # belly: CSF 110 N, PSP 35 N/cm^2, CC 10 N/mm. 100 N: d = 0.01 m,
    # A = pi 0.01 0.03 = 9.42478e-4 m^2, p = 106103 Pa = 10.61 N/cm^2 <= 35
    run = iso15066_runs.assess_episodes(
        [_episode("quasi_static", 100.0)], "belly", table="thesis_table_1"
    )
    assert run.passed and run.pressure_body_area == "psp"
    assert run.episodes[0].peak_pressure_N_per_cm2 == pytest.approx(10.6103, abs=1e-3)


def test_assess_run_on_synthetic_traces():
    dt = 1e-3
    t = np.arange(0.0, 3.0, dt)
    f = np.zeros_like(t)
    # A 0.1 s triangular impact peaking at 300 N at t = 0.55 s (transient: it rises and falls by
    # far more than 5 N within 0.5 s), then a 1.2 s plateau at 100 N (spread 0 N over > 0.5 s).
    hit = (t >= 0.5) & (t <= 0.6)
    f[hit] = np.maximum(300.0 * (1.0 - np.abs(t[hit] - 0.55) / 0.05), 0.0)
    f[(t >= 1.2) & (t < 2.4)] = 100.0
    ok = iso15066_runs.assess_run(t, f, "back_shoulders", contact_threshold=5.0)
    kinds = [e.kind for e in ok.episodes]
    assert kinds == ["transient", "quasi_static"]
    assert ok.episodes[0].peak_force_N == pytest.approx(300.0, abs=1.0)
    assert ok.passed  # 300 <= 420 N transient, 100 <= 210 N quasi-static
    # Same trace on the chest with a 150 N plateau: quasi-static limit 140 N is broken.
    f2 = np.where(f == 100.0, 150.0, f)
    bad = iso15066_runs.assess_run(
        t, np.column_stack([f2, 0 * f2, 0 * f2]), "chest", contact_threshold=5.0
    )
    # 300 N > 2 x 140 = 280 N transient, and 150 N > 140 N quasi-static (Table A.2).
    assert [e.passed for e in bad.episodes] == [False, False] and not bad.passed
    # A signed force component gives the same episodes as its magnitude.
    assert iso15066_runs.assess_run(t, -f, "back_shoulders", contact_threshold=5.0) == ok
    # The impact on the neck: transient contact not permitted there; the plateau passes.
    neck = iso15066_runs.assess_run(t, f, "neck", contact_threshold=5.0)
    assert [e.passed for e in neck.episodes] == [False, True] and not neck.passed
    assert neck.episodes[0].force_limit_N is None
    assert bad.episodes[-1].force_margin_N == pytest.approx(-10.0)


# --- bad input -------------------------------------------------------------------------------


def test_bad_input_names_the_parameter():
    with pytest.raises(ParameterError, match="payload must be >= 0; got -1"):
        iso15066_limits.region_limits("chest", payload=-1.0)
    with pytest.raises(ParameterError, match="effective_mass must be > 0"):
        iso15066_limits.region_limits("chest", effective_mass=0.0)
    with pytest.raises(ParameterError, match="direction must be a non-zero"):
        iso15066_limits.operational_space_mass((0, 0, 0))
    with pytest.raises(ParameterError, match="direction must have length 3"):
        iso15066_limits.operational_space_mass((0, 1))
    with pytest.raises(UnknownNameError, match="unknown body region 'nek'"):
        iso15066_limits.region_limits("nek")
    with pytest.raises(UnknownNameError, match="sternum"):
        iso15066_limits.region_limits("chest", body_area="forehead", operational_mass=False)
    with pytest.raises(ParameterError, match="kind must be"):
        iso15066_runs.assess_episodes([_episode("impact", 1.0)], "chest")
    with pytest.raises(ParameterError, match="relative_speed must be a finite number"):
        iso.transferred_energy(1.0, float("nan"))
    with pytest.raises(ParameterError, match="spring_constant must be > 0"):
        iso.max_relative_speed(10.0, 1.0, -5.0)
    with pytest.raises(ParameterError, match="times must be strictly increasing"):
        iso15066_runs.assess_run([0.0, 0.0, 1.0], [0.0, 1.0, 2.0], "chest")

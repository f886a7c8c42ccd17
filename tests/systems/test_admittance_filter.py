"""AdmittanceFilter against closed forms, the thesis's own recursion and Drake's LinearSystem."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from hrisafe.errors import HrisafeError, UnknownNameError
from hrisafe.systems.admittance_filter import (
    AdmittanceFilter,
    admittance_matrices,
    discrete_spectral_radius,
)

H = 1e-3  # [s]
ZERO3 = np.zeros(3)


def run(filt, n, *, pd=None, vd=None, force=None, p0=None, v0=None):
    """Step ``filt`` n ticks in a Simulator; inputs per tick k are functions of k.

    Returns p (n+1, 3), v (n+1, 3) and a (n, 3): x_k for k = 0..n and the a_k that the update at
    t_k integrated.
    """
    ctx = filt.CreateDefaultContext()
    if p0 is not None:
        filt.set_initial_state(ctx, p0, ZERO3 if v0 is None else v0)
    sim = Simulator(filt, ctx)
    sim.Initialize()
    ports = (
        filt.get_desired_position_input_port(),
        filt.get_desired_velocity_input_port(),
        filt.get_external_force_input_port(),
    )
    fns = [f if f is not None else (lambda k: ZERO3) for f in (pd, vd, force)]
    P, V, Acc = [], [], []
    for k in range(n):
        for port, fn in zip(ports, fns, strict=True):
            port.FixValue(ctx, fn(k))
        P.append(filt.get_admittance_position_output_port().Eval(ctx))
        V.append(filt.get_admittance_velocity_output_port().Eval(ctx))
        Acc.append(filt.get_admittance_acceleration_output_port().Eval(ctx))
        sim.AdvanceTo((k + 1) * H)
    P.append(filt.get_admittance_position_output_port().Eval(ctx))
    V.append(filt.get_admittance_velocity_output_port().Eval(ctx))
    return np.array(P), np.array(V), np.array(Acc)


def msd_step_response(m, b, k, force, t):
    """Exact continuous response of an underdamped m x'' + b x' + k x = F (step from rest)."""
    wn = math.sqrt(k / m)
    zeta = b / (2.0 * math.sqrt(k * m))
    wd = wn * math.sqrt(1.0 - zeta**2)
    decay = np.exp(-zeta * wn * t)
    return (
        force
        / k
        * (1.0 - decay * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t)))
    )


def test_step_force_matches_continuous_solution_to_first_order():
    # Three underdamped axes: (wn, zeta) = (10, 0.5), (20, 0.25), (5, 0.2).
    m = np.array([2.0, 1.0, 4.0])  # [kg]
    b = np.array([20.0, 10.0, 8.0])  # [N s/m]
    k = np.array([200.0, 400.0, 100.0])  # [N/m]
    F = np.array([10.0, -5.0, 3.0])  # [N]
    n = 2000
    P, _, _ = run(AdmittanceFilter(m, b, k), n, force=lambda i: F)
    t = np.arange(n + 1) * H
    for axis in range(3):
        exact = msd_step_response(m[axis], b[axis], k[axis], F[axis], t)
        err = np.max(np.abs(P[:, axis] - exact))
        # Semi-implicit Euler is first order: global error ~ c * wn * h * |F|/k with c < 1
        # (c = 0.41 for axis 0, measured by halving h below).
        bound = math.sqrt(k[axis] / m[axis]) * H * abs(F[axis]) / k[axis]
        assert err < bound, (axis, err, bound)
    # First order: halving the step halves the error (axis 0 only, 2 s).
    errs = []
    for h in (2e-3, 1e-3):
        filt = AdmittanceFilter(m[0], b[0], k[0], time_step=h)
        ctx = filt.CreateDefaultContext()
        filt.get_desired_position_input_port().FixValue(ctx, ZERO3)
        filt.get_desired_velocity_input_port().FixValue(ctx, ZERO3)
        filt.get_external_force_input_port().FixValue(ctx, np.full(3, F[0]))
        sim = Simulator(filt, ctx)
        worst = 0.0
        for i in range(1, int(round(1.0 / h)) + 1):
            sim.AdvanceTo(i * h)
            p = filt.get_admittance_position_output_port().Eval(ctx)[0]
            worst = max(worst, abs(p - msd_step_response(m[0], b[0], k[0], F[0], i * h)))
        errs.append(worst)
    assert errs[0] / errs[1] == pytest.approx(2.0, rel=0.05)


@pytest.mark.parametrize("law", ["thesis", "tracking"])
def test_matches_the_thesis_code_recursion(law):
    """Section 5.4.5's admittance_fcn, written out per tick: a, then v += a dt, then p += v dt."""
    M = np.array([1.5, 2.0, 3.0])
    B = np.array([30.0, 12.0, 0.0])
    K = np.array([300.0, 0.0, 50.0])
    p_adm = np.array([0.4, 0.1, 0.3])
    v_adm = np.array([0.01, -0.02, 0.0])
    n = 600

    def pd(i):
        return np.array([0.45, 0.003 - 0.03 * i * H, 0.43])

    def vd(i):
        return np.array([0.0, -0.03, 0.0])

    def force(i):
        return np.array([5.0 * math.sin(7.0 * i * H), 2.0 if i < 300 else 0.0, -1.0])

    P, V, Acc = run(
        AdmittanceFilter(M, B, K, law=law), n, pd=pd, vd=vd, force=force, p0=p_adm, v0=v_adm
    )
    p, v = p_adm.copy(), v_adm.copy()
    for i in range(n):
        damping_velocity = v - vd(i) if law == "tracking" else v
        a = (force(i) - B * damping_velocity - K * (p - pd(i))) / M
        np.testing.assert_allclose(Acc[i], a, rtol=1e-12, atol=1e-12)
        v = v + a * H
        p = p + v * H
        np.testing.assert_allclose(V[i + 1], v, rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(P[i + 1], p, rtol=1e-12, atol=1e-13)


def test_static_deflection_is_force_over_stiffness():
    K = np.array([100.0, 300.0, 900.0])  # [N/m]
    F = np.array([35.0, -10.0, 4.5])  # [N]
    p_d = np.array([0.447, 0.003, 0.431])  # thesis p_home [m]
    B = 2.0 * np.sqrt(K * 2.0)  # critical damping [N s/m]: settled to e^-35 after 5 s
    P, V, _ = run(
        AdmittanceFilter(2.0, B, K, initial_position=p_d), 5000, pd=lambda i: p_d, force=lambda i: F
    )
    np.testing.assert_allclose(P[-1], p_d + F / K, atol=1e-9)
    np.testing.assert_allclose(V[-1], 0.0, atol=1e-9)


@pytest.mark.parametrize(
    ("law", "expected_lag"), [("thesis", 50.0 * 0.03 / 500.0), ("tracking", 0.0)]
)
def test_ramp_reference_lag(law, expected_lag):
    """Thesis law: steady error -B v/K on a ramp; tracking law: none (eq. 6.1)."""
    speed = 0.03  # [m/s], the thesis's v_desired
    direction = np.array([0.0, -1.0, 0.0])
    n = 3000
    P, V, _ = run(
        AdmittanceFilter(2.0, 50.0, 500.0, law=law),
        n,
        pd=lambda i: direction * speed * i * H,
        vd=lambda i: direction * speed,
    )
    error = P[-1] - direction * speed * n * H  # p_adm - p_d at t_n
    np.testing.assert_allclose(error, -direction * expected_lag, atol=1e-9)
    np.testing.assert_allclose(V[-1], direction * speed, atol=1e-9)


def test_zero_damping_keeps_oscillating():
    """B = 0: symplectic Euler conserves Q = v^2 + w^2 p^2 - w^2 h p v; no decay, no growth."""
    m, k = 1.0, 1.0e4  # w = 100 rad/s, period 62.8 ms
    w2 = k / m
    p0 = np.array([0.01, 0.0, 0.0])
    n = 6300  # ~100 periods
    P, V, _ = run(AdmittanceFilter(m, 0.0, k), n, p0=p0)
    p, v = P[:, 0], V[:, 0]
    Q = v * v + w2 * p * p - w2 * H * p * v
    np.testing.assert_allclose(Q, Q[0], rtol=1e-9)
    # Extreme |p| on the invariant ellipse: p_max^2 = 4 Q / (4 w^2 - w^4 h^2).
    p_max = math.sqrt(4.0 * Q[0] / (4.0 * w2 - w2 * w2 * H * H))
    period = int(round(2.0 * math.pi / math.sqrt(w2) / H))
    for segment in (p[:period], p[-period:]):
        amplitude = np.max(np.abs(segment))
        # Samples are 0.1 rad of phase apart: the sampled peak is within cos(0.05) of p_max.
        assert math.cos(0.05) * p_max <= amplitude <= p_max * (1 + 1e-9)


def test_zero_stiffness_stays_displaced_by_impulse_over_damping():
    m, b = 2.0, 20.0
    F, pulse = 10.0, 100  # 10 N for 100 ticks = 1.0 N s
    P, V, _ = run(
        AdmittanceFilter(m, b, 0.0),
        3100,
        force=lambda i: np.array([0.0, F, 0.0]) if i < pulse else ZERO3,
    )
    impulse = F * pulse * H  # [N s]
    # Discrete: sum_k v_{k+1} h = impulse / b exactly (geometric series in 1 - b h/m).
    np.testing.assert_allclose(P[-1], [0.0, impulse / b, 0.0], atol=1e-9)
    np.testing.assert_allclose(P[2100], P[-1], atol=1e-9)  # it does not come back
    np.testing.assert_allclose(V[-1], 0.0, atol=1e-9)


def test_linear_system_and_leaf_system_give_identical_trajectories():
    M, B, K = [2.0, 1.0, 3.0], [40.0, 5.0, 25.0], [800.0, 50.0, 0.0]
    p0 = np.array([0.447, 0.003, 0.431])
    filt = AdmittanceFilter(M, B, K, law="tracking", initial_position=p0)
    rng = np.random.default_rng(3)
    times = np.linspace(0.0, 1.0, 21)
    samples = rng.normal(size=(9, times.size))  # u = [p_d; v_d; F]
    builder = DiagramBuilder()
    source = builder.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(times, samples)))
    demux = builder.AddSystem(Demultiplexer([3, 3, 3]))
    leaf = builder.AddSystem(filt)
    linear = builder.AddSystem(filt.as_linear_system())
    builder.Connect(source.get_output_port(), demux.get_input_port())
    builder.Connect(source.get_output_port(), linear.get_input_port())
    builder.Connect(demux.get_output_port(0), leaf.get_desired_position_input_port())
    builder.Connect(demux.get_output_port(1), leaf.get_desired_velocity_input_port())
    builder.Connect(demux.get_output_port(2), leaf.get_external_force_input_port())
    logs = [
        LogVectorOutput(port, builder, publish_period=H)
        for port in (
            leaf.get_admittance_position_output_port(),
            leaf.get_admittance_velocity_output_port(),
            leaf.get_admittance_acceleration_output_port(),
            linear.get_output_port(),
        )
    ]
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(1.0)
    ctx = sim.get_context()
    leaf_y = np.vstack([log.FindLog(ctx).data() for log in logs[:3]])
    linear_y = logs[3].FindLog(ctx).data()
    assert leaf_y.shape == linear_y.shape and leaf_y.shape[1] >= 1000
    np.testing.assert_allclose(leaf_y, linear_y, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(linear_y[0:3, 0], p0)  # default state carried over


def test_spectral_radius_against_the_closed_form_condition():
    m, h = 1.0, 1e-3
    # Underdamped: |z| = sqrt(1 - b h / m).
    rho = discrete_spectral_radius(m, 20.0, 200.0, h)
    assert rho == pytest.approx(math.sqrt(1.0 - 20.0 * h / m), rel=1e-12)
    # Boundary k h^2 + 2 b h = 4 m: with b = 100, k = 3.8e6.
    assert discrete_spectral_radius(m, 100.0, 3.7e6, h) < 1.0
    assert discrete_spectral_radius(m, 100.0, 3.9e6, h) > 1.0
    # Marginal cases.
    assert discrete_spectral_radius(m, 0.0, 100.0, h) == pytest.approx(1.0, abs=1e-12)
    assert discrete_spectral_radius(m, 10.0, 0.0, h) == pytest.approx(1.0, abs=1e-12)
    stable = AdmittanceFilter(m, 20.0, 200.0)
    assert stable.is_discretisation_stable()
    assert stable.spectral_radius() == pytest.approx(rho, rel=1e-12)
    marginal = AdmittanceFilter(m, 0.0, 100.0)
    assert not marginal.is_discretisation_stable()
    assert marginal.is_discretisation_stable(allow_marginal=True)
    assert not AdmittanceFilter(m, 100.0, 3.9e6).is_discretisation_stable(allow_marginal=True)


def test_matrices_of_the_two_laws_differ_only_in_the_desired_velocity_column():
    A1, B1, C1, D1 = admittance_matrices(2.0, 30.0, 400.0, law="thesis")
    A2, B2, C2, D2 = admittance_matrices(2.0, 30.0, 400.0, law="tracking")
    np.testing.assert_array_equal(A1, A2)
    np.testing.assert_array_equal(C1, C2)
    # d a / d v_d = B / M = 15 for tracking, 0 for thesis; v+ gets h times it, p+ h^2 times it.
    np.testing.assert_allclose(D2[6:9, 3:6] - D1[6:9, 3:6], 15.0 * np.eye(3))
    np.testing.assert_allclose(B2[3:6, 3:6] - B1[3:6, 3:6], 15.0 * H * np.eye(3))
    np.testing.assert_allclose(B2[0:3, 3:6] - B1[0:3, 3:6], 15.0 * H * H * np.eye(3))


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        (dict(mass=-1.0), ["mass", "> 0", "-1"]),
        (dict(mass=0.0), ["mass", "> 0", "0"]),
        (dict(damping=-0.5), ["damping", ">= 0", "-0.5"]),
        (dict(stiffness=[1.0, -2.0, 3.0]), ["stiffness", ">= 0"]),
        (dict(stiffness=[1.0, 2.0]), ["stiffness", "length 3"]),
        (dict(mass=float("nan")), ["mass", "finite"]),
        (dict(time_step=0.0), ["time_step", "> 0"]),
        (dict(initial_position=[0.0, 0.0]), ["initial_position", "length 3"]),
        (dict(initial_position=[0.0, math.inf, 0.0]), ["initial_position", "finite"]),
    ],
)
def test_bad_parameters_raise(kwargs, words):
    args = dict(mass=1.0, damping=10.0, stiffness=100.0) | kwargs
    with pytest.raises(HrisafeError) as info:
        AdmittanceFilter(**args)
    for word in words:
        assert word in str(info.value)


def test_unknown_law_lists_the_known_ones():
    with pytest.raises(UnknownNameError, match="thesis, tracking") as info:
        AdmittanceFilter(1.0, 10.0, 100.0, law="thesys")
    assert isinstance(info.value, ValueError)

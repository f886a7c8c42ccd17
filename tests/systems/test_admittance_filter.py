"""AdmittanceFilter and AdmittanceLaw against the continuous law's closed forms, an ODE solver
and Drake's LinearSystem."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial
from scipy.integrate import solve_ivp

from hrisafe.errors import HrisafeError, ParameterError, UnknownNameError
from hrisafe.systems.admittance_filter import AdmittanceFilter, linear_admittance
from hrisafe.systems.admittance_law import (
    MATRICES_SIZE,
    AdmittanceLaw,
    flatten_matrices,
    unflatten_matrices,
)

H = 1e-3  # [s]
ZERO3 = np.zeros(3)


def run(filt, n, *, pd=None, vd=None, force=None, p0=None, v0=None, matrices=None):
    """Step ``filt`` n ticks in a Simulator; inputs per tick k are functions of k (``matrices``:
    the ``matrices`` input's, for a filter built with ``matrices_input``).

    Returns p (n+1, 3), v (n+1, 3) and a (n, 3): the outputs at t_k, k = 0..n (the state for the
    thesis law, p_d + e and v_d + e' for the tracking law, from the inputs of tick k) and the
    acceleration output at t_k.
    """
    h = filt.law.period
    ctx = filt.CreateDefaultContext()
    if p0 is not None:
        filt.set_initial_state(ctx, p0, ZERO3 if v0 is None else v0)
    sim = Simulator(filt, ctx)
    sim.Initialize()
    ports = [
        filt.get_desired_position_input_port(),
        filt.get_desired_velocity_input_port(),
        filt.get_external_force_input_port(),
    ]
    fns = [f if f is not None else (lambda k: ZERO3) for f in (pd, vd, force)]
    if matrices is not None:
        ports.append(filt.get_matrices_input_port())
        fns.append(matrices)
    P, V, Acc = [], [], []
    for k in range(n):
        for port, fn in zip(ports, fns, strict=True):
            port.FixValue(ctx, fn(k))
        P.append(filt.get_admittance_position_output_port().Eval(ctx))
        V.append(filt.get_admittance_velocity_output_port().Eval(ctx))
        Acc.append(filt.get_admittance_acceleration_output_port().Eval(ctx))
        sim.AdvanceTo((k + 1) * h)
    for port, fn in zip(ports, fns, strict=True):  # y_n from x_n and u_n, as every y_k
        port.FixValue(ctx, fn(n))
    P.append(filt.get_admittance_position_output_port().Eval(ctx))
    V.append(filt.get_admittance_velocity_output_port().Eval(ctx))
    return np.array(P), np.array(V), np.array(Acc)


def msd_step_response(m, b, k, force, t):
    """Exact continuous response of m x'' + b x' + k x = F (step from rest), any damping."""
    s1, s2 = np.roots([m, b, k]).astype(complex)
    if abs(s1 - s2) < 1e-9 * abs(s1):  # critically damped
        s = s1.real
        return force / k * (1.0 - np.exp(s * t) * (1.0 - s * t))
    # x = F/k (1 + (s2 e^{s1 t} - s1 e^{s2 t}) / (s1 - s2))
    x = force / k * (1.0 + (s2 * np.exp(s1 * t) - s1 * np.exp(s2 * t)) / (s1 - s2))
    return x.real


@pytest.mark.parametrize("period", [1e-3, 4e-3])
@pytest.mark.parametrize("law", ["thesis", "tracking"])
def test_step_force_is_the_continuous_solution_sampled(law, period):
    """Zero-order hold: a force step held over every period gives the continuous solution at
    the sampling instants, under-, critically and over-damped."""
    m = np.array([2.0, 1.0, 4.0])  # [kg]
    k = np.array([200.0, 400.0, 100.0])  # [N/m]
    b = np.array([0.5, 1.0, 3.0]) * 2.0 * np.sqrt(k * m)  # zeta 0.5, 1, 3 [N s/m]
    F = np.array([10.0, -5.0, 3.0])  # [N]
    n = int(round(2.0 / period))
    filt = AdmittanceFilter(AdmittanceLaw(m, b, k, law, period))
    P, V, Acc = run(filt, n, force=lambda i: F)
    t = np.arange(n + 1) * period
    for axis in range(3):
        exact = msd_step_response(m[axis], b[axis], k[axis], F[axis], t)
        np.testing.assert_allclose(P[:, axis], exact, rtol=0, atol=1e-12 * abs(F[axis]) / k[axis])
    # The acceleration output is the continuous law's at the sample: (F - B v - K p) / M.
    np.testing.assert_allclose(Acc, (F - b * V[:-1] - k * P[:-1]) / m, rtol=1e-12, atol=1e-12)


class HeldInputs:
    """The continuous law integrated by an ODE solver over each period, the force held and the
    desired position moving at the desired velocity (independent of the matrix exponential);
    the thesis law on (p, v), the tracking law on the offset (e, e'), as the module docstring
    of admittance_law states them."""

    def __init__(self, law, M, B, K, x0, v0):
        self.law, self.M, self.B, self.K = law, M, B, K
        self.x, self.v = np.array(x0, dtype=float), np.array(v0, dtype=float)

    def tick(self, period, pd, vd, force):
        c = 1.0 if self.law == "tracking" else 0.0

        def rhs(tau, y):
            x, v = y[:3], y[3:]
            a = (force - self.B * v - self.K * (x - (1.0 - c) * (pd + vd * tau))) / self.M
            return np.concatenate([v, a])

        sol = solve_ivp(
            rhs, (0.0, period), np.concatenate([self.x, self.v]), rtol=1e-12, atol=1e-15,
            method="DOP853",
        )  # fmt: skip
        self.x, self.v = sol.y[:3, -1], sol.y[3:, -1]


@pytest.mark.parametrize("law", ["thesis", "tracking"])
def test_matches_the_continuous_law_integrated_with_held_inputs(law):
    M = np.array([1.5, 2.0, 3.0])
    B = np.array([30.0, 12.0, 0.0])
    K = np.array([300.0, 0.0, 50.0])
    x0 = np.array([0.4, 0.1, 0.3])
    v0 = np.array([0.01, -0.02, 0.0])
    n = 200

    def pd(i):
        return np.array([0.45, 0.003 - 0.03 * i * H, 0.43])

    def vd(i):
        return np.array([0.0, -0.03, 0.0])

    def force(i):
        return np.array([5.0 * math.sin(7.0 * i * H), 2.0 if i < 100 else 0.0, -1.0])

    filt = AdmittanceFilter(AdmittanceLaw(M, B, K, law))
    P, V, Acc = run(filt, n, pd=pd, vd=vd, force=force, p0=x0, v0=v0)
    ode = HeldInputs(law, M, B, K, x0, v0)
    offset = (lambda i: pd(i)) if law == "tracking" else (lambda i: ZERO3)
    doffset = (lambda i: vd(i)) if law == "tracking" else (lambda i: ZERO3)
    for i in range(n):
        ode.tick(H, pd(i), vd(i), force(i))
        np.testing.assert_allclose(P[i + 1], offset(i + 1) + ode.x, rtol=0, atol=1e-11)
        np.testing.assert_allclose(V[i + 1], doffset(i + 1) + ode.v, rtol=0, atol=1e-10)


@pytest.mark.parametrize(
    ("mass", "damping", "stiffness", "period"),
    [
        (0.1, 1.0, 1e9, 4e-3),  # the old filter's |z| would be 1600 here
        (0.1, 1e6, 1e9, 4e-3),
        (10.0, 1e5, 1.0, 4e-3),  # heavily overdamped, slow
        (0.1, 1e-3, 1e9, 1e-2),
        (2.0, 2886.9, 2.25e6, 1e-3),  # past the old filter's Jury bound
        (2.0, 124.5, 3955.0, 2e-3),
    ],
)
def test_every_positive_gain_and_period_is_stable(mass, damping, stiffness, period):
    """The discrete eigenvalues are exp(s h) of the continuous poles s: inside the unit circle
    for every M, B, K > 0 and every period."""
    law = AdmittanceLaw(mass, damping, stiffness, period=period)
    A = law.matrices()[0]
    z = np.linalg.eigvals(A)
    assert np.all(np.abs(z) < 1.0)
    expected = np.sort(np.abs(np.exp(law.continuous_poles().ravel() * period)))
    np.testing.assert_allclose(np.sort(np.abs(z)), expected, rtol=1e-9, atol=1e-15)
    assert law.spectral_radius() == pytest.approx(expected.max(), rel=1e-9)
    assert np.all(np.isfinite(law.matrices()[1]))


def test_poles_and_damping_ratio_against_the_closed_form():
    law = AdmittanceLaw([2.0, 1.0, 4.0], [20.0, 40.0, 8.0], [200.0, 400.0, 0.0])
    # M s^2 + B s + K: s = (-B +- sqrt(B^2 - 4 M K)) / (2 M).
    poles = np.sort_complex(law.continuous_poles()[0])
    expected = np.sort_complex([-5.0 - 5.0 * math.sqrt(3) * 1j, -5.0 + 5.0 * math.sqrt(3) * 1j])
    np.testing.assert_allclose(poles, expected)
    np.testing.assert_allclose(np.sort(law.continuous_poles()[1].real), [-20.0, -20.0], rtol=1e-6)
    np.testing.assert_allclose(np.sort(law.continuous_poles()[2].real), [-2.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(law.damping_ratio(), [0.5, 1.0, math.inf])
    np.testing.assert_allclose(law.natural_frequency(), [10.0, 20.0, 0.0])


@pytest.mark.parametrize("law", ["thesis", "tracking"])
def test_matrices_input_switches_the_gains_from_that_tick_on(law):
    """Scheduled gains: the filter runs the matrices on its input: the first law's recursion up
    to tick 250, then the second's from the state the first left."""
    # (M [kg], B [N s/m], K [N/m]) per axis, before and after the switch.
    first = AdmittanceLaw([2.0, 1.0, 4.0], [20.0, 10.0, 8.0], [200.0, 400.0, 100.0], law)
    second = AdmittanceLaw([1.0, 3.0, 2.0], [5.0, 30.0, 40.0], [900.0, 50.0, 600.0], law)
    switch, n = 250, 500
    flat = [g.flattened() for g in (first, second)]

    def pd(i):
        return np.array([0.45, 0.003 - 0.03 * i * H, 0.43])

    def vd(i):
        return np.array([0.0, -0.03, 0.0])

    def force(i):
        return np.array([5.0 * math.sin(7.0 * i * H), 2.0, -1.0])

    p0 = pd(0) if law == "thesis" else None  # the tracking law starts on the line
    filt = AdmittanceFilter(first, p0, matrices_input=True)
    P, V, Acc = run(filt, n, pd=pd, vd=vd, force=force, matrices=lambda i: flat[i >= switch])
    x = first.initial_state(p0)
    for i in range(n):
        A, B, C, D = (first if i < switch else second).matrices()
        u = np.concatenate([pd(i), vd(i), force(i)])
        y = C @ x + D @ u
        np.testing.assert_allclose(np.concatenate([P[i], V[i]]), y[:6], rtol=0, atol=1e-12)
        # The matrices form K p - K p_d: rounding K |p| eps ~ 1e-13 m/s^2 a tick.
        np.testing.assert_allclose(Acc[i], y[6:], rtol=0, atol=1e-10)
        x = A @ x + B @ u
    # Had the filter kept its first gains, it would have left that recursion at the switch.
    kept, _, _ = run(filt, n, pd=pd, vd=vd, force=force, matrices=lambda i: flat[0])
    np.testing.assert_allclose(kept[: switch + 1], P[: switch + 1], rtol=0, atol=1e-13)
    assert np.abs(kept[switch + 50] - P[switch + 50]).max() > 1e-5  # [m]


def test_matrices_round_trip_and_the_input_only_when_asked_for():
    law = AdmittanceLaw([1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0])
    matrices = law.matrices()
    flat = flatten_matrices(*matrices)
    assert flat.shape == (MATRICES_SIZE,) and MATRICES_SIZE == 36 + 54 + 54 + 81
    np.testing.assert_array_equal(flat, law.flattened())
    for back, original in zip(unflatten_matrices(flat), matrices, strict=True):
        np.testing.assert_array_equal(back, original)
    with pytest.raises(ParameterError, match="matrices must be 225 numbers"):
        unflatten_matrices(flat[:-1])
    plain = AdmittanceFilter(AdmittanceLaw(1.0, 4.0, 7.0))
    assert plain.num_input_ports() == 3  # an unscheduled filter has no matrices input
    with pytest.raises(ParameterError, match="matrices_input"):
        plain.get_matrices_input_port()
    scheduled = AdmittanceFilter(AdmittanceLaw(1.0, 4.0, 7.0), matrices_input=True)
    assert scheduled.num_input_ports() == 4


def test_static_deflection_is_force_over_stiffness():
    K = np.array([100.0, 300.0, 900.0])  # [N/m]
    F = np.array([35.0, -10.0, 4.5])  # [N]
    p_d = np.array([0.447, 0.003, 0.431])  # thesis p_home [m]
    B = 2.0 * np.sqrt(K * 2.0)  # critical damping [N s/m]: settled to e^-35 after 5 s
    P, V, _ = run(
        AdmittanceFilter(AdmittanceLaw(2.0, B, K), p_d), 5000, pd=lambda i: p_d,
        force=lambda i: F,
    )  # fmt: skip
    np.testing.assert_allclose(P[-1], p_d + F / K, atol=1e-9)
    np.testing.assert_allclose(V[-1], 0.0, atol=1e-9)


@pytest.mark.parametrize(
    ("law", "expected_lag"), [("thesis", 50.0 * 0.03 / 500.0), ("tracking", 0.0)]
)
def test_ramp_reference_lag(law, expected_lag):
    """Thesis law: steady error B v/K on a ramp at the sampling instants (the discrete law
    follows p_d moving at v_d over each period); tracking law: none (eq. 6.1)."""
    speed = 0.03  # [m/s], the thesis's v_desired
    direction = np.array([0.0, -1.0, 0.0])
    n = 3000
    P, V, _ = run(
        AdmittanceFilter(AdmittanceLaw(2.0, 50.0, 500.0, law)),
        n,
        pd=lambda i: direction * speed * i * H,
        vd=lambda i: direction * speed,
    )
    error = P[-1] - direction * speed * n * H  # p_adm - p_d at t_n
    np.testing.assert_allclose(error, -direction * expected_lag, atol=1e-9)
    np.testing.assert_allclose(V[-1], direction * speed, atol=1e-9)


def test_zero_damping_keeps_the_continuous_energy():
    """B = 0: the sampled continuous oscillator keeps v^2 + w^2 p^2 exactly; |z| = 1."""
    m, k = 1.0, 1.0e4  # w = 100 rad/s, period 62.8 ms
    w2 = k / m
    p0 = np.array([0.01, 0.0, 0.0])
    n = 6300  # ~100 periods
    P, V, _ = run(AdmittanceFilter(AdmittanceLaw(m, 0.0, k)), n, p0=p0)
    p, v = P[:, 0], V[:, 0]
    np.testing.assert_allclose(v * v + w2 * p * p, w2 * p0[0] ** 2, rtol=1e-9)
    np.testing.assert_allclose(p, p0[0] * np.cos(100.0 * np.arange(n + 1) * H), atol=1e-12)


def test_zero_stiffness_stays_displaced_by_impulse_over_damping():
    m, b = 2.0, 20.0
    F, pulse = 10.0, 100  # 10 N for 100 ticks = 1.0 N s
    P, V, _ = run(
        AdmittanceFilter(AdmittanceLaw(m, b, 0.0)),
        3100,
        force=lambda i: np.array([0.0, F, 0.0]) if i < pulse else ZERO3,
    )
    impulse = F * pulse * H  # [N s]
    # Continuous: M v + B p = impulse once the force is gone, and v -> 0.
    np.testing.assert_allclose(P[-1], [0.0, impulse / b, 0.0], atol=1e-9)
    np.testing.assert_allclose(P[2100], P[-1], atol=1e-9)  # it does not come back
    np.testing.assert_allclose(V[-1], 0.0, atol=1e-9)


@pytest.mark.parametrize("law", ["thesis", "tracking"])
def test_linear_system_and_leaf_system_give_identical_trajectories(law):
    gains = AdmittanceLaw([2.0, 1.0, 3.0], [40.0, 5.0, 25.0], [800.0, 50.0, 0.0], law)
    p0 = np.array([0.447, 0.003, 0.431]) if law == "thesis" else None
    filt = AdmittanceFilter(gains, p0)
    rng = np.random.default_rng(3)
    times = np.linspace(0.0, 1.0, 21)
    samples = rng.normal(size=(9, times.size))  # u = [p_d; v_d; F]
    builder = DiagramBuilder()
    source = builder.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(times, samples)))
    demux = builder.AddSystem(Demultiplexer([3, 3, 3]))
    leaf = builder.AddSystem(filt)
    linear = builder.AddSystem(linear_admittance(gains, p0))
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
    # The default state carried over: p_0 (thesis), or the start of the desired motion.
    np.testing.assert_allclose(linear_y[0:3, 0], p0 if law == "thesis" else samples[0:3, 0])


def test_matrices_of_the_two_laws():
    """Both laws share the dynamics (A, C); the thesis law's state is driven by p_d (K / M in
    the acceleration), the tracking law's offset by the force alone, and its output adds p_d and
    v_d to the offset."""
    A1, B1, C1, D1 = AdmittanceLaw(2.0, 30.0, 400.0, "thesis").matrices()
    A2, B2, C2, D2 = AdmittanceLaw(2.0, 30.0, 400.0, "tracking").matrices()
    np.testing.assert_allclose(A1, A2, rtol=1e-15, atol=1e-15)
    np.testing.assert_array_equal(C1, C2)
    np.testing.assert_allclose(B2[:, 6:9], B1[:, 6:9], rtol=1e-15, atol=1e-18)  # the force
    np.testing.assert_array_equal(B2[:, 0:6], 0.0)  # the offset does not see p_d or v_d
    # The thesis law's p_d column is K times its force column (u enters as K p_d + F).
    np.testing.assert_allclose(B1[:, 0:3], 400.0 * B1[:, 6:9], rtol=1e-12)
    np.testing.assert_allclose(D1[6:9, 0:3], 200.0 * np.eye(3))  # K / M
    np.testing.assert_array_equal(D1[0:6], 0.0)  # the thesis state is the output
    np.testing.assert_array_equal(D2[0:6, 0:6], np.eye(6))  # p_adm = p_d + e, v_adm = v_d + e'
    np.testing.assert_array_equal(D2[6:9, 0:6], 0.0)


def _polyline():
    """A desired motion with corners and velocity steps [m, s]: rest, 3 cm/s along -y, a corner
    to 0.25 m/s along +x, a stop, 0.1 m/s diagonally, rest again."""
    times = [0.0, 0.1, 0.4, 0.5, 0.6, 0.9, 1.0]
    points = np.array(
        [
            [0.447, 0.003, 0.431],
            [0.447, 0.003, 0.431],
            [0.447, -0.006, 0.431],
            [0.472, -0.006, 0.431],
            [0.472, -0.006, 0.431],
            [0.472 + 0.03 / np.sqrt(2), -0.006 - 0.03 / np.sqrt(2), 0.431],
            [0.472 + 0.03 / np.sqrt(2), -0.006 - 0.03 / np.sqrt(2), 0.431],
        ]
    ).T
    path = PiecewisePolynomial.FirstOrderHold(times, points)
    velocity = path.derivative()
    return (lambda k: path.value(k * H).ravel()), (lambda k: velocity.value(k * H).ravel())


def test_tracking_reference_is_the_desired_motion_without_force():
    """With no force the tracking law's reference is p_d exactly, through the corners and the
    velocity steps; the thesis law lags by B v / K, and the same law with the desired
    acceleration taken as zero (the state (p, v), eq. 6.1 before) leaves a transient at every
    step."""
    pd, vd = _polyline()
    n = 1000
    M, B, K = 2.0, 124.52, 3955.4  # the default design's gains [kg, N s/m, N/m]
    P, V, _ = run(AdmittanceFilter(AdmittanceLaw(M, B, K, "tracking")), n, pd=pd, vd=vd)
    desired = np.array([pd(k) for k in range(n + 1)])
    np.testing.assert_array_equal(P, desired)  # zero deviation, to the last bit
    np.testing.assert_array_equal(V, np.array([vd(k) for k in range(n + 1)]))
    P_thesis, _, _ = run(AdmittanceFilter(AdmittanceLaw(M, B, K), pd(0)), n, pd=pd, vd=vd)
    lag = np.abs(P_thesis - desired).max()
    assert lag == pytest.approx(B * 0.25 / K, rel=0.1)  # 7.9 mm behind the 0.25 m/s segment
    p, v, worst = pd(0).copy(), np.zeros(3), 0.0
    for k in range(n):  # a = M^-1 (-B (v - v_d) - K (p - p_d)) on the reference itself
        v = v + (-B * (v - vd(k)) - K * (p - pd(k))) / M * H
        p = p + v * H
        worst = max(worst, float(np.abs(p - pd(k + 1)).max()))
    assert worst > 2e-3  # [m]: the transient the error coordinates remove (measured 2.54 mm)


def test_tracking_law_takes_no_initial_position():
    with pytest.raises(HrisafeError, match="initial_position"):
        AdmittanceFilter(AdmittanceLaw(2.0, 30.0, 400.0, "tracking"), [0.4, 0.0, 0.4])


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        (dict(mass=-1.0), ["mass", "> 0", "-1"]),
        (dict(mass=0.0), ["mass", "> 0", "0"]),
        (dict(damping=-0.5), ["damping", ">= 0", "-0.5"]),
        (dict(stiffness=[1.0, -2.0, 3.0]), ["stiffness", ">= 0"]),
        (dict(stiffness=[1.0, 2.0]), ["stiffness", "length 3"]),
        (dict(mass=float("nan")), ["mass", "finite"]),
        (dict(period=0.0), ["period", "> 0", "0"]),
        (dict(period=-1e-3), ["period", "> 0", "-0.001"]),
    ],
)
def test_bad_law_parameters_raise(kwargs, words):
    args = dict(mass=1.0, damping=10.0, stiffness=100.0) | kwargs
    with pytest.raises(HrisafeError) as info:
        AdmittanceLaw(**args)
    for word in words:
        assert word in str(info.value)


@pytest.mark.parametrize(
    ("position", "words"),
    [
        ([0.0, 0.0], ["initial_position", "length 3"]),
        ([0.0, math.inf, 0.0], ["initial_position", "finite"]),
    ],
)
def test_bad_initial_position_raises(position, words):
    with pytest.raises(HrisafeError) as info:
        AdmittanceFilter(AdmittanceLaw(1.0, 10.0, 100.0), position)
    for word in words:
        assert word in str(info.value)


def test_law_is_a_frozen_value_with_per_axis_tuples():
    law = AdmittanceLaw(2.0, 25.0, 150.0)
    assert law.mass == (2.0, 2.0, 2.0) and law.period == 1e-3 and law.law == "thesis"
    assert law == AdmittanceLaw([2.0] * 3, [25.0] * 3, [150.0] * 3)
    with pytest.raises(AttributeError):
        law.mass = (1.0, 1.0, 1.0)
    assert law.replace(period=2e-3).period == 2e-3
    np.testing.assert_array_equal(law.initial_state([0.1, 0.2, 0.3]), [0.1, 0.2, 0.3, 0, 0, 0])
    np.testing.assert_array_equal(law.replace(law="tracking").initial_state(), np.zeros(6))


def test_unknown_law_lists_the_known_ones():
    with pytest.raises(UnknownNameError, match="thesis, tracking") as info:
        AdmittanceLaw(1.0, 10.0, 100.0, law="thesys")
    assert isinstance(info.value, ValueError)

"""AdmittanceFilter against closed forms, the thesis's own recursion and Drake's LinearSystem."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from hrisafe.errors import HrisafeError, ParameterError, UnknownNameError
from hrisafe.systems.admittance_filter import (
    MATRICES_SIZE,
    AdmittanceFilter,
    admittance_matrices,
    discrete_spectral_radius,
    flatten_matrices,
    unflatten_matrices,
)

H = 1e-3  # [s]
ZERO3 = np.zeros(3)


def run(filt, n, *, pd=None, vd=None, force=None, p0=None, v0=None, matrices=None):
    """Step ``filt`` n ticks in a Simulator; inputs per tick k are functions of k (``matrices``:
    the ``matrices`` input's, for a filter built with ``matrices_input``).

    Returns p (n+1, 3), v (n+1, 3) and a (n, 3): the outputs at t_k, k = 0..n (the state for the
    thesis law, p_d + e and v_d + e' for the tracking law, from the inputs of tick k) and the a_k
    that the update at t_k integrated.
    """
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
        sim.AdvanceTo((k + 1) * H)
    for port, fn in zip(ports, fns, strict=True):  # y_n from x_n and u_n, as every y_k
        port.FixValue(ctx, fn(n))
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


class ThesisCode:
    """Section 5.4.5's admittance_fcn, written out per tick: a, then v += a dt, then p += v dt;
    the thesis law on (p, v), the tracking law on the offset (e, e') = (p - p_d, v - v_d)."""

    def __init__(self, law, p_adm, v_adm, pd, vd):
        self.law, self.pd, self.vd = law, pd, vd
        self.p, self.v = np.array(p_adm, dtype=float), np.array(v_adm, dtype=float)
        self.e, self.de = self.p - pd(0), self.v - vd(0)

    def tick(self, i, M, B, K, force):
        """Tick i with gains (M, B, K) and ``force``; returns a_i, leaves (p, v) at i + 1."""
        if self.law == "thesis":  # a = M^-1 (F - B v - K (p - p_d)), on (p, v)
            a = (force - B * self.v - K * (self.p - self.pd(i))) / M
            self.v = self.v + a * H
            self.p = self.p + self.v * H
        else:  # M e'' = F - B e' - K e, on (e, e'); p = p_d + e, v = v_d + e'
            a = (force - B * self.de - K * self.e) / M
            self.de = self.de + a * H
            self.e = self.e + self.de * H
            self.p, self.v = self.pd(i + 1) + self.e, self.vd(i + 1) + self.de
        return a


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

    if law == "thesis":  # the state is (p_adm, v_adm)
        x0, v0 = p_adm, v_adm
    else:  # the state is the offset (e, e') = (p_adm - p_d, v_adm - v_d)
        x0, v0 = p_adm - pd(0), v_adm - vd(0)
    P, V, Acc = run(AdmittanceFilter(M, B, K, law=law), n, pd=pd, vd=vd, force=force, p0=x0, v0=v0)
    code = ThesisCode(law, p_adm, v_adm, pd, vd)
    for i in range(n):
        a = code.tick(i, M, B, K, force(i))
        np.testing.assert_allclose(Acc[i], a, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(V[i + 1], code.v, rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(P[i + 1], code.p, rtol=1e-12, atol=1e-13)


@pytest.mark.parametrize("law", ["thesis", "tracking"])
def test_matrices_input_switches_the_gains_from_that_tick_on(law):
    """Scheduled gains: the filter runs the matrices on its input, so it is the thesis code's
    recursion with (M, B, K) switched at tick 250, from the state the first gains left."""
    # (M [kg], B [N s/m], K [N/m]) per axis, before and after the switch.
    first = np.array([[2.0, 1.0, 4.0], [20.0, 10.0, 8.0], [200.0, 400.0, 100.0]])
    second = np.array([[1.0, 3.0, 2.0], [5.0, 30.0, 40.0], [900.0, 50.0, 600.0]])
    switch, n = 250, 500
    flat = [flatten_matrices(*admittance_matrices(*gains, H, law)) for gains in (first, second)]

    def pd(i):
        return np.array([0.45, 0.003 - 0.03 * i * H, 0.43])

    def vd(i):
        return np.array([0.0, -0.03, 0.0])

    def force(i):
        return np.array([5.0 * math.sin(7.0 * i * H), 2.0, -1.0])

    p0 = pd(0) if law == "thesis" else None  # the tracking law starts on the line
    filt = AdmittanceFilter(*first, law=law, initial_position=p0, matrices_input=True)
    P, V, Acc = run(filt, n, pd=pd, vd=vd, force=force, matrices=lambda i: flat[i >= switch])
    code = ThesisCode(law, pd(0), vd(0) if law == "tracking" else ZERO3, pd, vd)
    for i in range(n):
        a = code.tick(i, *(first if i < switch else second), force(i))
        # The matrices form K p - K p_d: rounding K |p| eps ~ 1e-13 m/s^2 a tick, summed.
        np.testing.assert_allclose(Acc[i], a, rtol=0, atol=1e-10)
        np.testing.assert_allclose(V[i + 1], code.v, rtol=0, atol=1e-12)
        np.testing.assert_allclose(P[i + 1], code.p, rtol=0, atol=1e-13)
    # Had the filter kept its first gains, it would have left that recursion at the switch.
    kept, _, _ = run(filt, n, pd=pd, vd=vd, force=force, matrices=lambda i: flat[0])
    np.testing.assert_allclose(kept[: switch + 1], P[: switch + 1], rtol=0, atol=1e-13)
    assert np.abs(kept[switch + 50] - P[switch + 50]).max() > 1e-5  # [m]


def test_matrices_round_trip_and_the_input_only_when_asked_for():
    matrices = admittance_matrices([1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0])
    flat = flatten_matrices(*matrices)
    assert flat.shape == (MATRICES_SIZE,) and MATRICES_SIZE == 36 + 54 + 54 + 81
    for back, original in zip(unflatten_matrices(flat), matrices, strict=True):
        np.testing.assert_array_equal(back, original)
    with pytest.raises(ParameterError, match="matrices must be 225 numbers"):
        unflatten_matrices(flat[:-1])
    plain = AdmittanceFilter(1.0, 4.0, 7.0)
    assert plain.num_input_ports() == 3  # an unscheduled filter has no matrices input
    with pytest.raises(ParameterError, match="matrices_input"):
        plain.get_matrices_input_port()
    assert AdmittanceFilter(1.0, 4.0, 7.0, matrices_input=True).num_input_ports() == 4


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


@pytest.mark.parametrize("law", ["thesis", "tracking"])
def test_linear_system_and_leaf_system_give_identical_trajectories(law):
    M, B, K = [2.0, 1.0, 3.0], [40.0, 5.0, 25.0], [800.0, 50.0, 0.0]
    p0 = np.array([0.447, 0.003, 0.431])
    filt = AdmittanceFilter(M, B, K, law=law, initial_position=p0 if law == "thesis" else None)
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
    # The default state carried over: p_0 (thesis), or the start of the desired motion.
    np.testing.assert_allclose(linear_y[0:3, 0], p0 if law == "thesis" else samples[0:3, 0])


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


def test_matrices_of_the_two_laws():
    """Both laws share the dynamics (A, C); the thesis law's state is driven by p_d (K / M in
    the acceleration), the tracking law's offset by the force alone, and its output adds p_d and
    v_d to the offset."""
    A1, B1, C1, D1 = admittance_matrices(2.0, 30.0, 400.0, law="thesis")
    A2, B2, C2, D2 = admittance_matrices(2.0, 30.0, 400.0, law="tracking")
    np.testing.assert_array_equal(A1, A2)
    np.testing.assert_array_equal(C1, C2)
    np.testing.assert_array_equal(B2[:, 6:9], B1[:, 6:9])  # the force: 1 / M, h and h^2 times
    np.testing.assert_array_equal(B2[:, 0:6], 0.0)  # the offset does not see p_d or v_d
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
    P, V, _ = run(AdmittanceFilter(M, B, K, law="tracking"), n, pd=pd, vd=vd)
    desired = np.array([pd(k) for k in range(n + 1)])
    np.testing.assert_array_equal(P, desired)  # zero deviation, to the last bit
    np.testing.assert_array_equal(V, np.array([vd(k) for k in range(n + 1)]))
    P_thesis, _, _ = run(AdmittanceFilter(M, B, K, initial_position=pd(0)), n, pd=pd, vd=vd)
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
        AdmittanceFilter(2.0, 30.0, 400.0, law="tracking", initial_position=[0.4, 0.0, 0.4])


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

"""The coupled-loop model against the reduced model's CasADi tick, the filter's exact
discretisation and hand-stepped delays and observer errors."""

import dataclasses as dc

import numpy as np
import pytest

from hrisafe.optimization.model import arm_axis as ax
from hrisafe.optimization.model import loop_matrices as lm
from hrisafe.optimization.model import loop_stability as ls
from hrisafe.optimization.model import reduced_model as rm


def _loop(**changes) -> ls.AxisLoop:
    lp = rm.LoopParams()
    base = ls.AxisLoop(
        mass=2.0,
        damping=25.0,
        stiffness=20000.0,
        arm_mass=lp.arm_mass,
        arm_damping=lp.arm_damping,
        human_stiffness=7000.0,
        estimator_alpha=0.2,
    )
    return dc.replace(base, **changes)


@pytest.mark.parametrize("law", ["thesis", "tracking"])
@pytest.mark.parametrize("K, k", [(150.0, 0.0), (20000.0, 7000.0), (4000.0, 10000.0)])
def test_tick_equals_the_reduced_models_casadi_jacobian(K, k, law):
    # Independent: rm differentiates its nonlinear CasADi tick; here the matrix is assembled by
    # hand. Same law (estimator alpha = g dt as rm uses), so the shared block must be equal.
    # With the reference held, the tracking law's offset coordinates give the same loop.
    loop = _loop(stiffness=K, human_stiffness=k)
    lp = rm.LoopParams(damping=loop.damping, stiffness=K, law=law)
    A_rm = lm.interaction_matrices(lp, k)[0]
    names = ls.state_names(loop)
    keep = [names.index(n) for n in lm.LINEAR_STATES]
    A = ls.tick_matrix(loop)
    np.testing.assert_allclose(A[np.ix_(keep, keep)], A_rm, rtol=0, atol=1e-12)
    # The extra state (v_prev) only feeds the observer error, which is zero here.
    assert ls.spectral_radius(loop) == pytest.approx(np.abs(np.linalg.eigvals(A_rm)).max())


@pytest.mark.parametrize("B", [10.0, 124.5, 1500.0])
def test_free_filter_sets_no_bound_on_stiffness(B):
    # Free motion, exact observer, no latency: the filter drives the PD (a cascade), so the
    # loop is stable iff the filter is, and its exact discretisation is at every K > 0 (the
    # semi-implicit filter's Jury bound (4 - 2 B dt / M) M / dt^2 was 4e6-8e6 N/m here).
    bands = ls.LoopBands(
        arm_masses=(0.91,),
        model_arm_mass=0.91,
        arm_damping=34.7,
        latencies=(0,),
        human_stiffness_max=0.0,
    )
    assert ls.stiffness_limit(bands, 2.0, B, margin=1e-9, resolution=1e-3) == ls.K_SCAN_MAX
    # The tick itself at K 1e8 N/m (12 to 25 times the old bound):
    loop = _loop(damping=B, stiffness=1e8, human_stiffness=0.0, estimator_alpha=0.2)
    assert ls.spectral_radius(loop) < 1.0


def test_low_damping_opens_an_unstable_band_that_damping_closes():
    # B 25 on the neck (k up to 10 kN/m): the filter's mode meets the PD's contact mode
    # sqrt((Kp + k)/Lambda) ~ 114 rad/s (K/M ~ 1.3e4); the eigenvalues show it directly.
    rho = [
        ls.spectral_radius(_loop(stiffness=K, human_stiffness=10000.0))
        for K in (4000.0, 25000.0, 200000.0)
    ]
    assert rho[0] < 1.0 < rho[1] and rho[2] < 1.0
    bands = ls.LoopBands(
        arm_masses=(rm.LoopParams().arm_mass,),
        model_arm_mass=rm.LoopParams().arm_mass,
        arm_damping=rm.LoopParams().arm_damping,
        latencies=(0,),
        human_stiffness_max=10000.0,
        estimator_alpha=0.2,
    )
    low = ls.stiffness_limit(bands, 2.0, 25.0)
    assert 4000.0 < low < 25000.0
    assert ls.robust_radius(bands, 2.0, 25.0, low) <= 1.0 - ls.DECAY_MARGIN
    assert ls.robust_radius(bands, 2.0, 25.0, low * 1.02) > 1.0 - ls.DECAY_MARGIN
    # With B = 124.5 the same loop is stable over the whole scan.
    assert ls.stiffness_limit(bands, 2.0, 124.5) == ls.K_SCAN_MAX


@pytest.mark.parametrize("latency", [0, 1, 3])
def test_latency_delays_the_pd_by_whole_samples(latency):
    # A tool displacement at tick 0 reaches the PD output after latency + 1 ticks (its own
    # sample of delay and the measurement's), hand-stepped.
    loop = _loop(latency=latency, human_stiffness=0.0)
    A = ls.tick_matrix(loop)
    ix = {n: i for i, n in enumerate(ls.state_names(loop))}
    z = np.zeros(A.shape[0])
    z[ix["x"]] = 1e-3  # [m]
    seen = []
    for _ in range(latency + 2):
        z = A @ z
        seen.append(z[ix["u"]])
    assert all(abs(s) < 1e-15 for s in seen[:latency])
    assert seen[latency] == pytest.approx(-loop.kp * 1e-3, rel=1e-9)


def test_observer_mass_error_reads_acceleration_as_force():
    # The observer's residual Lambda_model a - (u - f - b v) over the last step: with a true
    # Lambda 0.4 kg heavier than the model, an acceleration a reads as -0.4 a (hand value).
    lam = 0.91
    loop = _loop(arm_mass=lam + 0.4, model_arm_mass=lam, human_stiffness=0.0, stiffness=0.0)
    A = ls.tick_matrix(loop)
    ix = {n: i for i, n in enumerate(ls.state_names(loop))}
    z = np.zeros(A.shape[0])
    z[ix["v"]], z[ix["v_prev"]] = 2e-3, 1e-3  # a = 1 m/s^2 over the last 1 ms step
    f_hat = (A @ z)[ix["f_hat"]]
    assert f_hat == pytest.approx(loop.estimator_alpha * (-0.4 * 1.0), rel=1e-9)


def test_axis_bands_follow_the_realistic_set():
    bands = ls.axis_bands(12500.0, human_mass=1.2)
    nominal = ax.arm_axis()
    lo, hi = bands.arm_masses
    assert lo < nominal.mass < hi
    assert hi > nominal.mass + 0.5  # payload 0.5 kg on top of +30 % rotor inertia
    assert bands.latencies == (0, 1, 2)
    assert bands.human_masses[1:] == pytest.approx((0.9, 1.5))

"""Switching certificate: a pair of admittances stable alone grows when switched fast, and the
computed dwell time restores stability (checked on periodic switchings by the spectral radius
of their products, an independent truth); equal gains get the arbitrary-switching certificate."""

import math

import numpy as np
import pytest

from hrisafe.optimization.certificates import state_scaling
from hrisafe.optimization.model import loop_matrices as lm
from hrisafe.optimization.model import reduced_model as rm
from hrisafe.optimization.schedule import switching as sw


def _loop(K, zeta, M=2.0):
    return rm.LoopParams(mass=M, damping=2.0 * zeta * math.sqrt(K * M), stiffness=K)


#: Soft and stiff admittance, each lightly damped (zeta 0.3), in free motion (k = 0).
PAIR = (_loop(50.0, 0.3), _loop(5000.0, 0.3))


def _matrices(loops, k=0.0):
    """Closed-loop matrices in scaled states (forces / Kp, all in metres)."""
    S = state_scaling(loops[0])
    out = [S @ lm.interaction_matrices(p, k)[0] @ np.linalg.inv(S) for p in loops]
    for A, p in zip(out, loops, strict=True):
        assert np.array_equal(A, sw.reduced_closed_loop(p, k))
    return out


def _rho(A):
    return float(np.abs(np.linalg.eigvals(A)).max())


def _period_rho(mats, n1, n2):
    """Spectral radius per tick of n1 ticks of mode 0 then n2 of mode 1, repeated."""
    P = np.linalg.matrix_power(mats[1], n2) @ np.linalg.matrix_power(mats[0], n1)
    return _rho(P) ** (1.0 / (n1 + n2))


@pytest.fixture(scope="module")
def pair_certificate():
    return sw.switching_certificate(PAIR, 0.0)


def test_pair_stable_alone_unstable_switched(pair_certificate):
    mats = _matrices(PAIR)
    assert all(_rho(A) < 1.0 for A in mats)  # each gain set alone is stable
    # Switched every 113 / 31 ticks (shorter than the dwell time) the state grows.
    assert _period_rho(mats, 113, 31) > 1.005
    z0 = np.zeros(6)
    z0[0] = 1e-3  # 1 mm admittance offset
    seq = sw.periodic_sequence([113, 31], periods=20)
    traj = sw.switched_trajectory(mats, seq, z0)
    norms = np.linalg.norm(traj, axis=1)
    assert norms[-1] > 1e6 * norms[0]  # grows by more than a million over 2.9 s
    alone = sw.switched_trajectory(mats, [0] * len(seq), z0)
    assert np.linalg.norm(alone[-1]) < np.linalg.norm(z0)  # one gain set alone decays
    assert pair_certificate.kind == "dwell_time"  # no common quadratic Lyapunov function
    assert "no common quadratic Lyapunov function" in pair_certificate.detail


def test_computed_dwell_time_restores_stability(pair_certificate):
    mats = _matrices(PAIR)
    n = pair_certificate.dwell_steps
    assert pair_certificate.holds and 31 < n < 2000
    assert pair_certificate.dwell_time_s == pytest.approx(n * 1e-3)
    # Every periodic switching keeping each set at least n ticks is stable ...
    worst = max(
        _period_rho(mats, n1, n2) for n1 in range(n, n + 600, 13) for n2 in range(n, n + 600, 13)
    )
    assert worst < 1.0
    # ... and so is a random switching with that dwell (its state decays).
    rng = np.random.default_rng(3)
    holds = rng.integers(n, 3 * n, size=40)
    seq = [i % 2 for i, h in enumerate(holds) for _ in range(int(h))]
    z0 = np.zeros(6)
    z0[0] = 1e-3
    traj = sw.switched_trajectory(mats, seq, z0)
    assert np.linalg.norm(traj[-1]) < 1e-3 * np.linalg.norm(z0)
    # The dwell is the smallest the LMIs certify: one tick less is not certified.
    assert not sw.dwell_lmis_hold(mats, n - 1)


def test_equal_gains_switch_arbitrarily():
    p = _loop(3955.4, 0.7)
    cert = sw.switching_certificate([p, p.replace(stop_threshold=100.0)], 75000.0)
    assert cert.holds and cert.kind == "arbitrary" and cert.margin > 0
    assert cert.dwell_steps == 0


def test_unstable_gain_set_has_no_certificate():
    bad = rm.LoopParams(mass=0.05)  # unstable against stiff bodies (test_certificates)
    cert = sw.switching_certificate([bad, _loop(150.0, 0.7)], 10000.0)
    assert not cert.holds and cert.kind == "none"
    assert cert.spectral_radius > 1.0


def test_coupled_loop_needs_the_same_dwell():
    # The coupled loop (observer on the arm's velocity history) in free motion: no common P
    # either, and the dwell time that restores stability is computed on its own matrices.
    cert = sw.switching_certificate(PAIR, 0.0, closed_loop=sw.coupled_closed_loop)
    assert cert.kind == "dwell_time" and cert.holds
    assert "coupled_closed_loop" in cert.detail
    mats = [sw.coupled_closed_loop(p, 0.0) for p in PAIR]
    n = cert.dwell_steps
    assert _period_rho(mats, 113, 31) > 1.0  # fast switching grows here too
    assert max(_period_rho(mats, n1, n) for n1 in range(n, n + 400, 17)) < 1.0

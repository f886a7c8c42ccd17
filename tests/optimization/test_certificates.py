"""Certificates against independently computed eigenvalues and the closed-form passivity index."""

import math

import numpy as np
import pytest

from hrisafe.optimization import certificates as ce
from hrisafe.optimization.model import loop_matrices as lm
from hrisafe.optimization.model import reduced_model as rm


def _max_rho(p, k_max=10000.0, num=401):
    return max(
        np.abs(np.linalg.eigvals(lm.interaction_matrices(p, k)[0])).max()
        for k in np.linspace(0.0, k_max, num)
    )


def test_rejects_a_gain_set_with_an_unstable_stiffness():
    # Light virtual mass: the estimator-delayed force loop goes unstable for stiff bodies.
    p = rm.LoopParams(mass=0.05)
    assert _max_rho(p) > 1.0  # independent: an eigenvalue outside the unit circle
    cert = ce.robust_stability(p)
    assert not cert.holds


def test_accepts_the_thesis_gains_and_they_are_stable():
    p = rm.LoopParams()  # B 25, K 150, M 2
    assert _max_rho(p) < 1.0
    cert = ce.robust_stability(p)
    assert cert.holds and cert.margin > 0


def test_no_damping_is_lossless_not_strictly_passive():
    # The exact filter conserves M v^2 / 2 + K p^2 / 2 at B = 0: index 0 (closed form t = B).
    p = rm.LoopParams(damping=0.0, stiffness=150.0)
    cert = ce.passivity(p)
    assert not cert.holds
    assert cert.margin == pytest.approx(0.0, abs=1e-4)
    assert "lossless" in cert.detail


@pytest.mark.parametrize(
    "M, B, K", [(2.0, 25.0, 150.0), (2.0, 124.5, 3955.0), (0.5, 3.0, 2000.0), (2.0, 1.0, 36.0)]
)
def test_passivity_index_matches_frequency_domain(M, B, K):
    p = rm.LoopParams(mass=M, damping=B, stiffness=K)
    cert = ce.passivity(p)
    # Independent: min over the unit circle of Re(1/G), G(z) = F -> v_adm(k+1), by sampling.
    A, Bm, C, D = lm.admittance_port_matrices(p)
    theta = np.linspace(1e-6, math.pi, 20001)
    re = [
        (1.0 / (C @ np.linalg.solve(np.exp(1j * th) * np.eye(2) - A, Bm) + D)).real.item()
        for th in theta
    ]
    assert cert.holds
    assert cert.margin == pytest.approx(min(re), rel=1e-3, abs=1e-4)


@pytest.mark.parametrize("K", [1000.0, 1e6])
def test_passivity_index_is_the_damping_at_any_stiffness(K):
    # Continuous law, sampled exactly: the work of F over a step exceeds the stored energy's
    # change by B * integral v^2 >= B dt y^2, so t = B (the semi-implicit filter needed
    # B >= K dt / 2: 0.5 and 500 N s/m here).
    cert = ce.passivity(rm.LoopParams(stiffness=K, damping=0.3))
    assert cert.holds
    # Clarabel solves the LMI scaled by M / dt = 2000 N s/m: ~1e-3 N s/m of it.
    assert cert.margin == pytest.approx(0.3, abs=1e-3)


def test_certify_returns_both():
    out = ce.certify(rm.LoopParams(stiffness=1500.0, damping=25.0))
    assert set(out) == {"robust_stability", "passivity"}
    assert all(c.holds for c in out.values())

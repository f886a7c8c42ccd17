"""Tests of the thesis reproduction (hrisafe.thesis): closed forms and metrics against
hand-derived truths, and the quick-plan reproduction's Table 8 / Table 9 against the reduced
cases' closed forms.

Every expected value is computed here from the physics, not taken from the module under test:
the undamped oscillator's release amplitude, the discrete admittance recursion (systems layer),
B * displacement = impulse for K = 0, three springs in series, joint 1's static moment balance,
and the thesis law's ramp-then-hold response from its characteristic roots.
"""

import math

import numpy as np
import pytest

from hrisafe.defaults import VIRTUAL_MASS
from hrisafe.systems.admittance_law import AdmittanceLaw
from hrisafe.thesis import b0, k0, table8
from hrisafe.thesis import metrics as rm
from hrisafe.thesis.runner import experiment_names, reproduce
from hrisafe.thesis.setup import PUSH_FORCE, make_plan

# ----------------------------------------------------------------------------------------------
# Closed forms and metrics (no simulation)


def _undamped_release(force, k, m, hold):
    """x(t) = F/K (1 - cos w t) during the hold; amplitude after it from the state at T."""
    w = math.sqrt(k / m)
    x = force / k * (1.0 - math.cos(w * hold))
    v = force / k * w * math.sin(w * hold)
    return math.hypot(x, v / w)


def test_b0_release_amplitude_matches_the_undamped_oscillator():
    # Released at the far end (half a period): amplitude 2 F / K; after a full period: 0.
    half = math.pi * math.sqrt(2.0 / 150.0)
    assert rm.b0_release_amplitude(5.0, 150.0, 2.0, half) == pytest.approx(2 * 5.0 / 150.0)
    assert rm.b0_release_amplitude(5.0, 150.0, 2.0, 2 * half) == pytest.approx(0.0, abs=1e-12)
    for k, hold in ((150.0, 0.25), (600.0, 0.25), (40.0, 1.3)):
        assert rm.b0_release_amplitude(5.0, k, 2.0, hold) == pytest.approx(
            _undamped_release(5.0, k, 2.0, hold), rel=1e-12
        )


def _filter_response(m, b, k, p_d, force, v_d=None):
    """Run the admittance filter's discrete recursion (systems layer) on one axis (``v_d``
    the desired velocity, default none)."""
    A, B, _, _ = AdmittanceLaw(m, b, k, "thesis", 1e-3).matrices()
    x = np.zeros(6)
    out = []
    v_d = np.zeros(len(p_d)) if v_d is None else v_d
    for pd_k, vd_k, f_k in zip(p_d, v_d, force, strict=True):
        u = np.zeros(9)
        u[1], u[4], u[7] = pd_k, vd_k, f_k
        x = A @ x + B @ u
        out.append(x[1])
    return np.array(out)


def test_k0_displacement_is_impulse_over_damping_in_the_discrete_filter():
    n = 4000
    force = np.zeros(n)
    force[500:1100] = 5.0  # 5 N for 0.6 s: J = 3 N s
    y = _filter_response(2.0, 25.0, 0.0, np.zeros(n), force)
    assert rm.k0_displacement(3.0, 25.0) == pytest.approx(0.12)
    assert y[-1] == pytest.approx(3.0 / 25.0, rel=1e-6)
    assert k0.impulse(0.6, 5.0) == pytest.approx(3.0)


def _ramp_hold_error(m, b, k, distance, v, t):
    """e = p_adm - p_d of M e'' + B e' + K e = -B v_d, from the characteristic roots."""
    s1, s2 = np.roots([m, b, k])
    T = distance / v

    def coeffs(e0, de0, particular):
        # e = particular + c1 exp(s1 t) + c2 exp(s2 t)
        c = np.linalg.solve(np.array([[1, 1], [s1, s2]], dtype=complex), [e0 - particular, de0])
        return c

    def value(c, particular, tau):
        e = particular + c[0] * np.exp(s1 * tau) + c[1] * np.exp(s2 * tau)
        de = c[0] * s1 * np.exp(s1 * tau) + c[1] * s2 * np.exp(s2 * tau)
        return e.real, de.real

    p1 = -b * v / k
    c = coeffs(0.0, -v, p1)
    if t <= T:
        return value(c, p1, t)[0]
    e, de = value(c, p1, T)
    c = coeffs(e, de + v, 0.0)
    return value(c, 0.0, t - T)[0]


@pytest.mark.parametrize(
    "m, b, k", [(2.0, 250.0, 50.0), (2.0, 250.0, 300.0), (2.0, 25.0, 36.0), (2.0, 25.0, 1500.0)]
)
def test_thesis_law_error_matches_the_characteristic_roots(m, b, k):
    for t in (0.3, 2.0, 8.47, 9.5, 11.5):
        assert rm.thesis_law_error(m, b, k, 0.254, 0.03, t) == pytest.approx(
            _ramp_hold_error(m, b, k, 0.254, 0.03, t), rel=1e-6, abs=1e-12
        )
    # A long ramp settles at the thesis law's lag B v / K (behind: negative).
    assert rm.thesis_law_error(m, b, k, 10.0, 0.03, 300.0) == pytest.approx(-b * 0.03 / k, rel=1e-6)


def test_thesis_law_error_matches_the_discrete_filter():
    n = 6000
    h = 1e-3
    t = np.arange(n) * h  # the input of step i is sampled at t_i; its output is x(t_i + h)
    p_d = -np.clip(0.03 * t, 0.0, 0.06)  # along -y (the law is odd in p_d)
    v_d = np.where(0.03 * t < 0.06, -0.03, 0.0)  # [m/s] the ramp's derivative
    y = _filter_response(2.0, 25.0, 150.0, p_d, np.zeros(n), v_d)
    for i in (1000, 1999, 3000, 5998):
        # The discrete law follows the ramp over each period (v_d is its derivative).
        t_out = t[i] + h
        p_out = -min(0.03 * t_out, 0.06)
        expected = -rm.thesis_law_error(2.0, 25.0, 150.0, 0.06, 0.03, t_out)
        assert y[i] - p_out == pytest.approx(expected, abs=1e-9)


def test_series_force_hand_example():
    # 0.1 m through 50 N/m, 1800 N/m and 75 N/mm in series.
    expected = 0.1 / (1 / 50 + 1 / 1800 + 1 / 75000)
    assert rm.series_force(0.1, 50.0, 1800.0, 75000.0) == pytest.approx(expected)
    assert expected == pytest.approx(4.8617, abs=1e-4)
    assert rm.series_force(-0.01, 50.0, 1800.0, 75000.0) == 0.0
    assert rm.push_capacity(39.0, 0.467) == pytest.approx(83.51, abs=0.01)


def test_oscillation_metrics_on_written_out_signals():
    t = np.arange(0, 5.0, 1e-3)
    sine = np.where(t > 1.0, 0.02 * np.sin(2 * np.pi * 1.5 * (t - 1.0)), 0.0)
    m = rm.oscillation_metrics(t, sine, 1.0)
    assert m["reversals"] == pytest.approx(2 * 1.5 * 4.0, abs=1)  # two extrema per period
    assert m["first_amplitude_m"] == pytest.approx(0.02, rel=1e-3)
    assert m["persistence"] == pytest.approx(1.0, rel=1e-3)
    assert rm.is_oscillating(m["reversals"], m["persistence"])
    damped = np.where(t > 1.0, np.exp(-2.0 * (t - 1.0)), 0.0) * sine
    d = rm.oscillation_metrics(t, damped, 1.0)
    assert d["persistence"] < 0.01
    assert not rm.is_oscillating(d["reversals"], d["persistence"])
    # A plateau with numerical ripple is no oscillation.
    ripple = 0.12 + 1e-12 * np.sin(2 * np.pi * 50 * t)
    r = rm.oscillation_metrics(t, ripple, 1.0, centre=0.12)
    assert r["reversals"] == 0
    assert rm.classify_release(0, 0.0, 0.12, 0.121) == rm.UNCONTROLLED
    assert rm.classify_release(0, 0.0, 0.0002, 0.05) == rm.RETURNS


def test_stiffness_classes_use_the_stated_thresholds():
    assert rm.classify_stiffness(35.0, 1.1e-3)[2] == rm.SAFE_WITH_ERROR
    assert rm.classify_stiffness(35.01, 1.0e-3)[2] == rm.UNSAFE_WITHOUT_ERROR
    assert rm.classify_stiffness(10.0, 0.0)[2] == rm.SAFE_WITHOUT_ERROR
    assert rm.classify_stiffness(80.0, 0.01)[2] == rm.UNSAFE_WITH_ERROR


def test_contact_geometry_of_the_press():
    g = table8.press_geometry()
    # Home orientation: the tool tip sits 0.02 m along +x of the flange (tool along world x),
    # the 0.02 m sphere leads by its radius along -y.
    assert g.leading_point == pytest.approx([0.447 + 0.02, 0.003 - 0.02, 0.431], abs=1e-5)
    assert g.face[1] == pytest.approx(0.003 - 0.02 - 0.005, abs=1e-6)
    assert g.depth == pytest.approx(table8.PRESS_DEPTH)
    assert g.lever == pytest.approx(0.467, abs=1e-5)


def test_unknown_experiment_and_bad_workers_are_named(tmp_path):
    from hrisafe.errors import HrisafeError, UnknownNameError

    with pytest.raises(UnknownNameError, match="'tabel8'.*table8"):
        reproduce(tmp_path / "out", ["tabel8"])
    with pytest.raises(HrisafeError, match="--workers must be an integer >= 1; got 0"):
        reproduce(tmp_path / "out", ["k0"], workers=0)
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    with pytest.raises(HrisafeError, match="not a hrisafe reproduction"):
        reproduce(tmp_path / "other", ["k0"])
    assert not (tmp_path / "out").exists()


# ----------------------------------------------------------------------------------------------
# Quick-plan runs: Table 8 and Table 9 against the closed forms written out here

K_P = 1800.0  # [N/m] thesis chapter 6
K_HAND = 75_000.0  # [N/m] ISO/TS 15066 Table A.3, hands and fingers
SAFE_N = 35.0  # [N] thesis 6.2.2
ONE_MM = 1e-3  # [m] thesis 6.2.1


@pytest.fixture
def quick(quick_tables_8_9):
    return quick_tables_8_9


def _report(result, name):
    return next(r for r in result.reports if r.name == name)


def test_table8_force_is_monotone_and_matches_the_series_springs(quick):
    rows = _report(quick, "table8").rows
    ks = [r["K_N_per_m"] for r in rows]
    assert ks == [50.0, 300.0, 750.0, 3000.0]
    peaks = [r["peak_force_N"] for r in rows]
    assert all(b > a for a, b in zip(peaks, peaks[1:], strict=False))
    capacity = 39.0 / 0.467  # [N] joint 1's peak torque over its lever along y at p_home
    for r in rows:
        series = table8.PRESS_DEPTH / (1 / r["K_N_per_m"] + 1 / K_P + 1 / K_HAND)
        if series < capacity:  # 50, 300, 750 N/m: the statics hold within 2 %
            assert r["quasi_static_force_N"] == pytest.approx(series, rel=0.02)
        else:  # 3000 N/m asks 111 N: more than the arm can push along y
            assert r["K_N_per_m"] == 3000.0
            assert r["saturation_fraction"] > 0.0
            assert r["peak_force_N"] < capacity < series
            assert r["quasi_static_force_N"] < 0.9 * series
            # The saturated command keeps the wrench's direction, so the tool holds its line on
            # the frictionless face instead of sliding off it sideways.
            assert r["max_lateral_drift_m"] < 1e-3


def _expected_class(row, plan):
    b, k = row["B_Ns_per_m"], row["K_N_per_m"]
    if b == 0.0:
        w = math.sqrt(k / VIRTUAL_MASS)
        amp = 2 * PUSH_FORCE / k * abs(math.sin(w * b0.HOLD / 2))
        return rm.OSCILLATION if amp > ONE_MM else rm.RETURNS
    if k == 0.0:
        return rm.UNCONTROLLED if PUSH_FORCE * k0.HOLD / b > ONE_MM else rm.RETURNS
    force = min(table8.PRESS_DEPTH / (1 / k + 1 / K_P + 1 / K_HAND), 39.0 / 0.467)
    duration = math.ceil((0.5 + plan.move_distance / 0.03 + plan.move_settle) * 100) / 100
    error = abs(_ramp_hold_error(VIRTUAL_MASS, b, k, plan.move_distance, 0.03, duration - 0.5))
    safe, err = force <= SAFE_N, error > ONE_MM
    return {
        (True, True): rm.SAFE_WITH_ERROR,
        (False, False): rm.UNSAFE_WITHOUT_ERROR,
        (True, False): rm.SAFE_WITHOUT_ERROR,
        (False, True): rm.UNSAFE_WITH_ERROR,
    }[(safe, err)]


def test_table9_classes_match_the_closed_forms(quick):
    plan = make_plan(quick=True)
    rows = _report(quick, "table9").rows
    assert [(r["B_Ns_per_m"], r["K_N_per_m"]) for r in rows] == [
        (0.0, 150.0),
        (0.0, 600.0),
        (25.0, 0.0),
        (100.0, 0.0),
        (250.0, 50.0),
        (250.0, 300.0),
        (250.0, 750.0),
        (250.0, 3000.0),
    ]
    for r in rows:
        assert r["derived_class"] == _expected_class(r, plan), r
    # The reduced cases quantitatively: K = 0 ends J / B away and at rest.
    for r in rows[2:4]:
        assert r["final_displacement_m"] == pytest.approx(
            PUSH_FORCE * k0.HOLD / r["B_Ns_per_m"], rel=0.02
        )
    # B = 0 keeps oscillating: the last second keeps nearly all of the first swing.
    for r in rows[:2]:
        assert r["persistence"] > 0.9


def test_b0_amplitude_matches_the_undamped_closed_form(quick):
    fam = quick.family_runs["b0"]
    for k in b0.STIFFNESS:
        row = fam.row(admittance__stiffness=k)
        expected = _undamped_release(PUSH_FORCE, k, VIRTUAL_MASS, b0.HOLD)
        assert row["adm_first_amplitude_m"] == pytest.approx(expected, rel=0.02)
        assert row["adm_persistence"] == pytest.approx(1.0, abs=0.02)


def test_quick_outputs_are_written(quick):
    out = quick.out_dir
    for name in (
        "table8/table8.csv",
        "table8/table8_force_vs_k.png",
        "table9/table9.csv",
        "table9/table9_classes.png",
        "reproduce.md",
        "reproduce.json",
    ):
        assert (out / name).is_file(), name
    text = (out / "reproduce.md").read_text()
    assert "Table 8: force against K" in text and "Table 9: behaviour by B and K" in text


@pytest.mark.slow
def test_full_quick_reproduction_passes_its_closed_form_checks(quick_all):
    result = quick_all
    assert [r.name for r in result.reports] == experiment_names()
    assert result.failed_runs == 0
    for report in result.reports:
        assert report.rows, report.name
        for check in report.checks:
            assert check.passed, (report.name, check)

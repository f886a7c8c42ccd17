"""ContactSafetyMonitor and classify_contact on synthetic force signals with known answers."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from hrisafe.errors import HrisafeError, UnknownNameError
from hrisafe.models.body_regions import load_region
from hrisafe.models.contact_classification import classify_contact
from hrisafe.systems.contact_safety_monitor import ContactSafetyMonitor

H = 1e-3  # [s]
#: ISO/TS 15066 Table A.2 chest: 140 N quasi-static, transient twice that (Table A.2 note).
CHEST = SimpleNamespace(quasi_static_force=140.0, transient_force=280.0)
#: Face: 65 N quasi-static, transient contact not permitted.
FACE = SimpleNamespace(quasi_static_force=65.0, transient_force=None)


def signal(duration, *pieces):
    """|F| samples at t_k = k H: zero except (start, end, value_or_fn) pieces, end exclusive."""
    t = np.arange(int(round(duration / H))) * H
    f = np.zeros_like(t)
    for start, end, value in pieces:
        on = (t >= start - 1e-9) & (t < end - 1e-9)
        f[on] = value(t[on]) if callable(value) else value
    return t, f


def monitor_run(monitor, f, direction=(0.0, 1.0, 0.0)):
    """Feed |F| = f along ``direction``; return outputs after each tick: dict of (N,) arrays."""
    ctx = monitor.CreateDefaultContext()
    sim = Simulator(monitor, ctx)
    u = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    ports = {
        "stop": monitor.get_stop_output_port(),
        "type": monitor.get_contact_type_output_port(),
        "peak": monitor.get_peak_force_output_port(),
        "within": monitor.get_within_limit_output_port(),
    }
    out = {name: np.empty(len(f)) for name in ports}
    for k, fk in enumerate(f):
        monitor.get_contact_force_input_port().FixValue(ctx, fk * u)
        sim.AdvanceTo((k + 1) * H)  # runs the update at t_k = k H
        for name, port in ports.items():
            out[name][k] = port.Eval(ctx)[0]
    return out


def test_single_tick_above_the_limit_latches_stop():
    t, f = signal(0.6, (0.1, 0.1 + H, 35.5))  # one sample of 35.5 N at t = 0.1 s
    out = monitor_run(ContactSafetyMonitor(stop_threshold=35.0), f, direction=(1.0, -2.0, 0.5))
    k = int(round(0.1 / H))
    np.testing.assert_array_equal(out["stop"][:k], 0.0)
    np.testing.assert_array_equal(out["stop"][k:], 1.0)
    # Exactly at the limit is not above it.
    _, f35 = signal(0.3, (0.1, 0.2, 35.0))
    assert monitor_run(ContactSafetyMonitor(stop_threshold=35.0), f35)["stop"].max() == 0.0


def test_scheduled_threshold_input_is_the_stop_threshold():
    """With ``threshold_input`` the stop compares |F| with the input's threshold at each tick:
    a steady 20 N under a 30 N threshold (the constructor's 5 N ignored) latches the tick the
    threshold drops to 19.5 N, and stays latched when it rises again."""
    monitor = ContactSafetyMonitor(stop_threshold=5.0, threshold_input=True)
    ctx = monitor.CreateDefaultContext()
    sim = Simulator(monitor, ctx)
    threshold = np.where((np.arange(300) >= 120) & (np.arange(300) < 150), 19.5, 30.0)  # [N]
    stop = []
    for k, limit in enumerate(threshold):
        monitor.get_contact_force_input_port().FixValue(ctx, [0.0, 20.0, 0.0])
        monitor.GetInputPort("threshold").FixValue(ctx, [limit])
        sim.AdvanceTo((k + 1) * H)
        stop.append(monitor.get_stop_output_port().Eval(ctx)[0])
    np.testing.assert_array_equal(stop[:120], 0.0)
    np.testing.assert_array_equal(stop[120:], 1.0)
    assert ContactSafetyMonitor(stop_threshold=5.0).num_input_ports() == 1  # no input unasked


def test_plateau_of_36_newtons_held_one_second_is_quasi_static():
    t, f = signal(1.5, (0.1, 1.1, 36.0))
    out = monitor_run(ContactSafetyMonitor(), f)
    on, qs, off = 100, 601, 1100  # onset, first tick with > 0.5 s in the band, release
    np.testing.assert_array_equal(out["type"][:on], 0.0)
    np.testing.assert_array_equal(out["type"][on:qs], 1.0)  # 0.1 .. 0.600: not yet > 0.5 s
    np.testing.assert_array_equal(out["type"][qs:off], 2.0)
    np.testing.assert_array_equal(out["type"][off:], 0.0)
    assert out["stop"][-1] == 1.0 and out["peak"][-1] == 36.0
    (episode,) = classify_contact(t, f)
    assert episode.kind == "quasi_static"
    assert (episode.start_time, episode.end_time) == pytest.approx((0.1, 1.099))
    assert episode.peak_force == 36.0


def test_spike_of_50_newtons_for_50_ms_is_transient():
    t, f = signal(0.5, (0.2, 0.25, 50.0))
    out = monitor_run(ContactSafetyMonitor(region=CHEST), f)
    np.testing.assert_array_equal(out["type"][200:250], 1.0)
    assert 2.0 not in out["type"]
    assert out["type"][-1] == 0.0
    assert out["stop"][-1] == 1.0  # 50 N > 35 N
    assert out["within"][-1] == 1.0  # transient 50 N <= 280 N
    (episode,) = classify_contact(t, f)
    assert episode.kind == "transient"
    assert episode.peak_force == 50.0 and episode.peak_time == pytest.approx(0.2)
    assert episode.duration == pytest.approx(0.049)


@pytest.mark.parametrize(
    ("rate", "kind"),
    [
        (2.0, "quasi_static"),  # spreads 1 N per 0.5 s
        (9.0, "quasi_static"),  # an interval of 0.55 s spans 4.95 N <= 5 N
        (11.0, "transient"),  # every interval > 0.5 s spans > 5.5 N
    ],
)
def test_monotonic_ramp_then_release(rate, kind):
    """A ramp at r N/s then a drop: quasi-static iff r * 0.5 s <= 5 N, i.e. r <= 10 N/s."""
    t, f = signal(5.0, (0.0, 4.0, lambda t: rate * t))
    (episode,) = classify_contact(t, f)
    assert episode.kind == kind
    assert episode.peak_force == pytest.approx(rate * 3.999)


@pytest.mark.parametrize(("rate", "kind"), [(19.0, "quasi_static"), (21.0, "transient")])
def test_triangular_peak_dwell(rate, kind):
    """Up and down at r N/s: around the apex an interval L spans r L / 2; quasi iff r <= 20."""
    t, f = signal(9.0, (0.0, 8.0, lambda t: rate * (4.0 - np.abs(t - 4.0))))
    assert [e.kind for e in classify_contact(t, f)] == [kind]


def test_forces_below_the_contact_threshold_are_no_contact():
    rng = np.random.default_rng(0)
    t = np.arange(1000) * H
    f = rng.uniform(0.0, 1.9, size=t.size)  # noise under 2 N
    out = monitor_run(ContactSafetyMonitor(), f)
    np.testing.assert_array_equal(out["type"], 0.0)
    assert out["within"][-1] == 1.0 and out["stop"][-1] == 0.0
    assert out["peak"][-1] == pytest.approx(f.max())  # the peak counts every reading
    assert classify_contact(t, f) == []


def test_peak_force_is_the_running_maximum():
    t, f = signal(1.0, (0.1, 0.2, 10.0), (0.3, 0.4, 30.0), (0.5, 0.6, 20.0))
    out = monitor_run(ContactSafetyMonitor(stop_threshold=100.0), f)
    assert out["peak"][150] == 10.0 and out["peak"][350] == 30.0
    np.testing.assert_array_equal(out["peak"][300:], 30.0)
    episodes = classify_contact(t, f)
    assert [e.peak_force for e in episodes] == [10.0, 30.0, 20.0]
    assert [e.kind for e in episodes] == ["transient"] * 3
    assert [e.start_time for e in episodes] == pytest.approx([0.1, 0.3, 0.5])


@pytest.mark.parametrize(
    ("region", "pieces", "within"),
    [
        (CHEST, [(0.1, 1.1, 100.0)], 1.0),  # clamping 100 N <= 140 N
        (CHEST, [(0.1, 1.1, 150.0)], 0.0),  # clamping 150 N > 140 N
        (CHEST, [(0.1, 0.15, 200.0)], 1.0),  # impact 200 N <= 280 N
        (CHEST, [(0.1, 0.15, 300.0)], 0.0),  # impact 300 N > 280 N
        (CHEST, [(0.1, 0.15, 200.0), (0.15, 1.2, 100.0)], 1.0),  # impact then clamp: both ok
        (FACE, [(0.1, 1.1, 50.0)], 1.0),  # slow press, quasi-static 50 N <= 65 N
        (FACE, [(0.1, 0.15, 30.0)], 0.0),  # any impact on the face
        (FACE, [(0.1, 0.15, 60.0), (0.15, 1.2, 40.0)], 0.0),  # impact (60 -> 40 N) then clamp
    ],
)
def test_within_limit_against_region_limits(region, pieces, within):
    _, f = signal(1.5, *pieces)
    out = monitor_run(ContactSafetyMonitor(stop_threshold=1000.0, region=region), f)
    assert out["within"][-1] == within
    if within == 0.0:  # latched: once 0, stays 0
        first = int(np.argmax(out["within"] == 0.0))
        np.testing.assert_array_equal(out["within"][first:], 0.0)


def test_clamping_over_the_limit_is_flagged_once_quasi_static():
    _, f = signal(1.2, (0.1, 1.1, 150.0))  # chest: 150 N is a legal transient, an illegal clamp
    out = monitor_run(ContactSafetyMonitor(stop_threshold=1000.0, region=CHEST), f)
    np.testing.assert_array_equal(out["within"][:601], 1.0)
    np.testing.assert_array_equal(out["within"][601:], 0.0)


def test_region_from_the_iso_table_and_the_fixed_limit_kinds():
    chest = load_region("chest")  # ISO/TS 15066 Table A.2: 140 N, transient factor 2
    assert ContactSafetyMonitor(region=chest).limits == (140.0, 280.0)
    _, spike = signal(0.5, (0.1, 0.15, 200.0))
    _, clamp = signal(1.5, (0.1, 1.1, 150.0))
    qs_only = ContactSafetyMonitor(stop_threshold=1000.0, region=chest, limit_kind="quasi_static")
    tr_only = ContactSafetyMonitor(stop_threshold=1000.0, region=chest, limit_kind="transient")
    assert monitor_run(qs_only, spike)["within"][-1] == 0.0  # 200 > 140
    assert monitor_run(tr_only, clamp)["within"][-1] == 1.0  # 150 <= 280
    face_tr = ContactSafetyMonitor(region=FACE, limit_kind="transient")
    _, touch = signal(0.3, (0.1, 0.2, 3.0))
    assert monitor_run(face_tr, touch)["within"][-1] == 0.0  # not permitted at all


def test_online_and_offline_classification_agree():
    t, f = signal(
        3.0,
        (0.1, 0.13, 45.0),
        (0.4, 1.3, 20.0),
        (1.3, 2.0, lambda t: 20.0 + 30.0 * (t - 1.3)),
        (2.2, 2.3, lambda t: 60.0 - 400.0 * (t - 2.2)),
    )
    out = monitor_run(ContactSafetyMonitor(), f, direction=(0.3, 0.3, -1.0))
    episodes = classify_contact(t, np.outer(f, [0.0, 0.0, 1.0]))
    in_contact = out["type"] > 0
    starts = np.flatnonzero(np.diff(np.concatenate([[False], in_contact])).astype(bool))
    assert len(starts) == 2 * len(episodes)  # every start has an end inside the trace
    for e, (a, b) in zip(episodes, starts.reshape(-1, 2), strict=True):
        assert (e.start_time, e.end_time) == pytest.approx((t[a], t[b - 1]))
        online_kind = "quasi_static" if out["type"][a:b].max() == 2.0 else "transient"
        assert online_kind == e.kind
    assert [e.kind for e in episodes] == ["transient", "quasi_static", "transient"]


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        (dict(stop_threshold=0.0), ["stop_threshold", "> 0"]),
        (dict(stop_threshold=math.nan), ["stop_threshold", "finite"]),
        (dict(contact_threshold=-1.0), ["contact_threshold", ">= 0", "-1"]),
        (dict(window=0.0), ["window", "> 0"]),
        (dict(spread=-5.0), ["spread", "> 0", "-5"]),
        (dict(time_step=-1e-3), ["time_step", "> 0"]),
        (dict(region=object()), ["region", "quasi_static_force"]),
        (
            dict(region=SimpleNamespace(quasi_static_force=-1.0, transient_force=None)),
            ["region.quasi_static_force", "> 0"],
        ),
        (
            dict(region=SimpleNamespace(quasi_static_force=10.0, transient_force=math.inf)),
            ["region.transient_force", "finite"],
        ),
    ],
)
def test_bad_monitor_parameters_raise(kwargs, words):
    with pytest.raises(HrisafeError) as info:
        ContactSafetyMonitor(**kwargs)
    for word in words:
        assert word in str(info.value)


def test_unknown_limit_kind_lists_the_known_ones():
    with pytest.raises(UnknownNameError, match="auto, quasi_static, transient"):
        ContactSafetyMonitor(limit_kind="static")


@pytest.mark.parametrize(
    ("times", "forces", "words"),
    [
        ([0.0, 0.1, 0.1], [1.0, 2.0, 3.0], ["strictly increasing", "times[1]"]),
        ([0.0, 0.1, 0.2], [1.0, 2.0], ["one row per time", "3"]),
        ([0.0, 0.1], np.zeros((2, 2)), ["(N,) or (N, 3)"]),
        ([0.0, math.nan], [1.0, 2.0], ["times", "finite"]),
        ([0.0, 0.1], [1.0, math.inf], ["forces", "finite"]),
    ],
)
def test_bad_traces_raise(times, forces, words):
    with pytest.raises(HrisafeError) as info:
        classify_contact(times, forces)
    for word in words:
        assert word in str(info.value)


def brute_force_episodes(t, f, threshold=2.0, window=0.5, spread=5.0):
    """The definitions checked literally: every run above threshold, every interval in it."""
    episodes, k, n = [], 0, len(f)
    while k < n:
        if f[k] <= threshold:
            k += 1
            continue
        end = k
        while end + 1 < n and f[end + 1] > threshold:
            end += 1
        quasi = False
        for i in range(k, end + 1):
            lo = hi = f[i]
            for j in range(i + 1, end + 1):
                lo, hi = min(lo, f[j]), max(hi, f[j])
                if hi - lo > spread:
                    break
                if t[j] - t[i] > window + 1e-9:
                    quasi = True
                    break
            if quasi:
                break
        episodes.append((t[k], t[end], float(np.max(f[k : end + 1])), quasi))
        k = end + 1
    return episodes


@pytest.mark.parametrize("seed", range(4))
def test_classification_matches_the_definition_checked_literally(seed):
    """Random segments (held, sloped, noisy, or released), irregular sampling: same answers."""
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.005, 0.015, size=1500))  # ~100 Hz, irregular [s]
    f = np.zeros_like(t)
    k = 0
    while k < t.size:
        n = int(rng.integers(10, 150))  # 0.1 .. 1.5 s
        seg = slice(k, k + n)
        if rng.uniform() > 0.25:  # else released (0 N)
            level, slope = rng.uniform(0.0, 60.0), rng.uniform(-15.0, 15.0)  # [N], [N/s]
            noise = rng.choice([0.5, 3.0])  # [N]
            tau = t[seg] - t[k]
            f[seg] = np.abs(level + slope * tau + rng.normal(scale=noise, size=tau.size))
        k += n
    expected = brute_force_episodes(t, f)
    got = classify_contact(t, f)
    assert len(got) == len(expected)
    assert {q for *_, q in expected} == {True, False}  # both kinds occur
    for e, (start, end, peak, quasi) in zip(got, expected, strict=True):
        assert (e.start_time, e.end_time, e.peak_force) == (start, end, peak)
        assert e.kind == ("quasi_static" if quasi else "transient")


def test_slow_ramp_online_with_the_band_longer_than_the_buffer():
    # 2 N/s from t = 0.1 s: in contact from the first sample above 2 N (t = 1.101 s); a 5 N band
    # lasts 2.5 s, longer than the one-window ring buffer, so quasi-static 0.5 s after onset.
    _, f = signal(4.0, (0.1, 4.0, lambda t: 2.0 * (t - 0.1)))
    out = monitor_run(ContactSafetyMonitor(stop_threshold=100.0), f)
    on = int(np.argmax(out["type"] > 0))
    assert on == 1101
    assert int(np.argmax(out["type"] == 2.0)) == on + 501
    np.testing.assert_array_equal(out["type"][on + 501 :], 2.0)

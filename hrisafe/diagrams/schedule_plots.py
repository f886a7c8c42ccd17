"""What a scheduled run did with its gains: the regions seen and the gains used, over time.

:func:`schedule_summary` adds to a run's ``summary.json`` what the gain schedule did (regions,
gain changes, time on the fallback, time on a wrong region's gains, the gains at the peak body
force); :func:`plot_schedule` draws the true, framed and perceived regions above the active
gain set's K and stop threshold (``schedule.png``).
"""

from __future__ import annotations

import numpy as np

from hrisafe.config import ScenarioConfig

FIG_WIDTH = 8.0  # [in]


def schedule_summary(cfg: ScenarioConfig, log: dict) -> dict:
    """The schedule's facts of a run (empty when its gains do not follow a perception)."""
    if not cfg.perception.enabled or "gain_set" not in log or log["time"].size == 0:
        return {}
    t = log["time"]
    dt = float(cfg.log_period)
    regions = list(cfg.schedule.regions)
    perceived = log["perceived_region"][:, 0]
    truth = log["true_region"][:, 0]
    active = log["gain_set"][:, 0]
    gains = log["scheduled_gains"]
    body = np.linalg.norm(log.get("body_force", np.zeros((t.size, 3))), axis=1)
    at_peak = int(np.argmax(body))
    set_of = {name: i for i, name in enumerate(regions)}  # one set per region, same order
    wrong = (perceived >= 0) & (perceived != truth)
    on_true = np.array(
        [int(a) == set_of[regions[int(r)]] for a, r in zip(active, truth, strict=True)]
    )
    return {
        "schedule_regions": regions,
        "schedule_fallback": cfg.schedule.fallback,
        "gain_switches": int(np.count_nonzero(np.diff(active) != 0)),
        "fallback_time_s": float(np.count_nonzero(perceived < 0) * dt),
        "wrong_region_time_s": float(np.count_nonzero(wrong) * dt),
        "true_region_gains_time_s": float(np.count_nonzero(on_true) * dt),
        "gains_at_peak_body_force": {
            "time_s": float(t[at_peak]),
            "true_region": regions[int(truth[at_peak])],
            "gain_set_region": regions[int(active[at_peak])],
            "stiffness_N_m": float(gains[at_peak, 0]),
            "damping_N_s_m": float(gains[at_peak, 1]),
            "stop_threshold_N": float(gains[at_peak, 2]),
        },
    }


def plot_schedule(log: dict, regions, title: str | None = None, fig=None):
    """Regions (true, each frame, the certain report; -1 = uncertain) and the active gains."""
    if fig is None:
        from matplotlib.figure import Figure  # matplotlib (~0.7 s) only to draw

        fig = Figure(figsize=(FIG_WIDTH, 6.0), layout="constrained")
    ax_r, ax_k, ax_t = fig.subplots(3, 1, sharex=True)
    t = log["time"]
    ax_r.step(t, log["true_region"][:, 0], where="post", color="#2ca02c", lw=2.0, label="true")
    ax_r.step(
        t, log["frame_region"][:, 0], where="post", color="#bbbbbb", lw=0.8, label="last frame"
    )
    ax_r.step(
        t, log["perceived_region"][:, 0], where="post", color="#d62728", lw=1.2, label="report"
    )
    names = list(regions or [])
    ax_r.set_yticks(range(-1, len(names)), ["uncertain", *names])
    ax_r.set_ylabel("region")
    ax_r.legend(loc="upper left", fontsize="small")
    gains = log["scheduled_gains"]
    ax_k.step(t, gains[:, 0], where="post", color="#1f77b4")
    ax_k.set_ylabel("K [N/m]")
    ax_t.step(t, gains[:, 2], where="post", color="#444444", label="stop threshold")
    body = np.linalg.norm(log.get("body_force", np.zeros((t.size, 3))), axis=1)
    ax_t.plot(t, body, color="#9467bd", label="body force")
    ax_t.set_ylabel("force [N]")
    ax_t.set_xlabel("time [s]")
    ax_t.legend(loc="upper left", fontsize="small")
    for ax in (ax_r, ax_k, ax_t):
        ax.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title, fontsize="medium")
    return fig

"""ISO/TS 15066 checks of a simulated run: its contact episodes against a body region's limits.

:func:`assess_run` classifies a run's body-region force trace into transient and quasi-static
contact episodes (:func:`hrisafe.models.contact_classification.classify_contact`, the IFA
definitions) and :func:`assess_episodes` compares each with the region's force and tool
pressure limits for its kind (:func:`hrisafe.analysis.iso15066.contact_pressure`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from hrisafe.analysis.iso15066 import QUASI_STATIC, TRANSIENT, contact_pressure
from hrisafe.errors import ParameterError, require_in_range, require_positive
from hrisafe.models import gen3
from hrisafe.models.body_regions import DEFAULT_TABLE, BodyRegion, load_region
from hrisafe.models.contact_classification import classify_contact

# --------------------------------------------------------------------------------------------
# Assessment of a simulated run
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class EpisodeAssessment:
    """One contact episode checked against a body region's limits.

    Margins are limit - value (>= 0 passes); ratios are value / limit (<= 1 passes). A
    transient episode on a region where transient contact is not permitted fails, with
    ``force_limit_N`` ``None`` and an infinite ratio.

    Attributes:
        kind: ``"transient"`` or ``"quasi_static"``.
        start_time_s, end_time_s, peak_time_s: the episode's times [s].
        peak_force_N: largest force magnitude in the episode [N].
        force_limit_N, force_margin_N, force_ratio: against the limit of ``kind``.
        peak_pressure_N_per_cm2: tool pressure at the peak force (sphere model).
        pressure_limit_N_per_cm2, pressure_margin_N_per_cm2, pressure_ratio: likewise.
        force_ok, pressure_ok, passed: the verdicts (passed = both).
        note: why it failed, if it did.
    """

    kind: str
    start_time_s: float
    end_time_s: float
    peak_time_s: float
    peak_force_N: float
    force_limit_N: float | None
    force_margin_N: float | None
    force_ratio: float
    force_ok: bool
    peak_pressure_N_per_cm2: float
    pressure_limit_N_per_cm2: float | None
    pressure_margin_N_per_cm2: float | None
    pressure_ratio: float
    pressure_ok: bool
    passed: bool
    note: str = ""


@dataclass(frozen=True)
class RunAssessment:
    """Every contact episode of a run against one body region (pass = all episodes pass).

    Attributes:
        region, table, pressure_body_area: what was checked against.
        tool_tip_radius_m, spring_constant_N_per_m: the pressure model's parameters.
        episodes: one :class:`EpisodeAssessment` per contact episode, in time order.
        passed: True when every episode passed (also when there was no contact).
        max_force_ratio, max_pressure_ratio: worst ratios over the episodes (0 with none).
    """

    region: str
    table: str
    pressure_body_area: str
    tool_tip_radius_m: float
    spring_constant_N_per_m: float
    episodes: tuple[EpisodeAssessment, ...] = field(default_factory=tuple)
    passed: bool = True
    max_force_ratio: float = 0.0
    max_pressure_ratio: float = 0.0

    def to_dict(self) -> dict:
        """Plain dict (infinite ratios stay ``inf``; ``hrisafe.io.write_json`` writes null)."""
        return dataclasses.asdict(self)


def assess_episodes(
    episodes: Sequence,
    region: str | BodyRegion,
    *,
    table: str = DEFAULT_TABLE,
    body_area: str | None = None,
    tool_radius: float = gen3.TOOL_TIP_RADIUS,
) -> RunAssessment:
    """Check classified contact episodes against a body region's force and pressure limits.

    Each episode (anything with ``start_time``, ``end_time``, ``peak_time``, ``peak_force`` [N]
    and ``kind`` "transient" | "quasi_static", such as
    :class:`hrisafe.models.contact_classification.ContactEpisode`) is compared with the
    region's limit for its kind: quasi-static force and pressure (Table A.2), or transient force
    and pressure (Table A.2 multiplier; thesis table: IMF and PSP). The pressure is the tool
    sphere's mean pressure at the peak force (:func:`contact_pressure`).

    Args:
        episodes: the contact episodes, in time order.
        region: region name in ``table`` or a :class:`BodyRegion`.
        table: table of ``region``.
        body_area: body area whose pressure limit applies; default the most restrictive.
        tool_radius: R of the tool sphere [m].
    """
    r = region if isinstance(region, BodyRegion) else load_region(region, table)
    radius = float(require_positive("tool_radius", tool_radius))
    area = r.governing_pressure_area if body_area is None else body_area
    r.pressure_limit(area)  # validates body_area
    out = []
    for i, ep in enumerate(episodes):
        kind = str(ep.kind)
        if kind not in (TRANSIENT, QUASI_STATIC):
            raise ParameterError(
                f"episodes[{i}].kind must be 'transient' or 'quasi_static'; got {kind!r}"
            )
        peak = float(require_positive(f"episodes[{i}].peak_force", ep.peak_force, allow_zero=True))
        transient = kind == TRANSIENT
        f_lim = r.transient_force if transient else r.quasi_static_force
        p_lim = r.pressure_limit(area, transient=transient)
        p = contact_pressure(peak, r.spring_constant, radius)
        notes = []
        if f_lim is None:
            f_margin, f_ratio, f_ok = None, math.inf, False
            p_margin, p_ratio, p_ok = None, math.inf, False
            notes.append(f"transient contact with {r.name} is not permitted ({r.table})")
        else:
            f_margin, f_ratio = f_lim - peak, peak / f_lim
            f_ok = peak <= f_lim
            p_margin, p_ratio = p_lim - p, p / p_lim
            p_ok = p <= p_lim
            if not f_ok:
                notes.append(f"peak force {peak:.4g} N > {kind} limit {f_lim:g} N")
            if not p_ok:
                notes.append(f"tool pressure {p:.4g} N/cm^2 > {kind} limit {p_lim:g} N/cm^2")
        out.append(
            EpisodeAssessment(
                kind=kind,
                start_time_s=float(ep.start_time),
                end_time_s=float(ep.end_time),
                peak_time_s=float(ep.peak_time),
                peak_force_N=peak,
                force_limit_N=f_lim,
                force_margin_N=f_margin,
                force_ratio=f_ratio,
                force_ok=bool(f_ok),
                peak_pressure_N_per_cm2=p,
                pressure_limit_N_per_cm2=p_lim,
                pressure_margin_N_per_cm2=p_margin,
                pressure_ratio=p_ratio,
                pressure_ok=bool(p_ok),
                passed=bool(f_ok and p_ok),
                note="; ".join(notes),
            )
        )
    return RunAssessment(
        region=r.name,
        table=r.table,
        pressure_body_area=area,
        tool_tip_radius_m=radius,
        spring_constant_N_per_m=r.spring_constant,
        episodes=tuple(out),
        passed=all(e.passed for e in out),
        max_force_ratio=max((e.force_ratio for e in out), default=0.0),
        max_pressure_ratio=max((e.pressure_ratio for e in out), default=0.0),
    )


def assess_run(
    times,
    contact_forces,
    region: str | BodyRegion,
    *,
    table: str = DEFAULT_TABLE,
    contact_threshold: float | None = None,
    body_area: str | None = None,
    tool_radius: float = gen3.TOOL_TIP_RADIUS,
) -> RunAssessment:
    """Assess a simulated run's contact force trace against a body region (Annex A limits).

    The trace is split into contact episodes and each is classified transient or quasi-static
    by :func:`hrisafe.models.contact_classification.classify_contact` (IFA definitions, thesis
    section 2.4); each episode is then checked by :func:`assess_episodes`.

    Args:
        times: sample times [s], (N,), strictly increasing.
        contact_forces: contact force [N]: (N, 3) vectors (their norm is used) or (N,) values
            (magnitudes or one signed component; the absolute value is used, as the classifier
            does).
        region: region name in ``table`` or a :class:`BodyRegion`.
        table: table of ``region``.
        contact_threshold: force [N] above which the tool is in contact; default: the
            classifier's own default.
        body_area: body area whose pressure limit applies; default the most restrictive.
        tool_radius: R of the tool sphere [m].
    """
    t = _require_times("times", times)
    f = np.asarray(require_in_range("contact_forces", contact_forces), dtype=float)
    f = np.linalg.norm(f, axis=1) if f.ndim == 2 and f.shape[1] == 3 else np.abs(f)
    if f.shape != t.shape:
        raise ParameterError(
            f"contact_forces must have shape ({t.size},) or ({t.size}, 3) to match times; "
            f"got {np.shape(contact_forces)}"
        )
    kwargs = {}
    if contact_threshold is not None:
        kwargs["contact_threshold"] = float(
            require_positive("contact_threshold", contact_threshold)
        )
    episodes = classify_contact(t, f, **kwargs)
    return assess_episodes(
        episodes, region, table=table, body_area=body_area, tool_radius=tool_radius
    )


def _require_times(name: str, value) -> np.ndarray:
    """``value`` as a finite, strictly increasing 1-D float array (sample times)."""
    t = np.asarray(require_in_range(name, value), dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise ParameterError(f"{name} must be a 1-D array of >= 2 samples; got shape {t.shape}")
    if np.any(np.diff(t) <= 0.0):
        i = int(np.argmax(np.diff(t) <= 0.0))
        raise ParameterError(
            f"{name} must be strictly increasing; got {name}[{i}] = {t[i]:g} >= "
            f"{name}[{i + 1}] = {t[i + 1]:g}"
        )
    return t

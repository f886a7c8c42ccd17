"""Contact safety online: the thesis's 35 N stop, transient/quasi-static classification, limits.

:class:`ContactSafetyMonitor` runs the IFA classification of
:mod:`hrisafe.models.contact_classification` (its step function, with the memory in the Drake
context's discrete state) on the estimated contact force, latches the stop, and checks each
contact against the selected body region's limits. The same classification of a
recorded trace is :func:`hrisafe.models.contact_classification.classify_contact`.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import Context, LeafSystem

from hrisafe.defaults import CONTROL_PERIOD, FORCE_LIMIT
from hrisafe.errors import ParameterError, UnknownNameError, require_positive
from hrisafe.models.contact_classification import (
    BOOK_SIZE,
    EP_PEAK,
    EP_QUASI,
    EVENT_END,
    EVENT_IMPACT,
    IN_CONTACT,
    check_classifier_parameters,
    classify_step,
    initial_bookkeeping,
)
from hrisafe.systems.robot_sample import tool_tip_velocity

#: Ways ``within_limit`` picks the limit a force is compared with.
LIMIT_KINDS = ("auto", "quasi_static", "transient")

# Two more slots the monitor keeps next to the classifier's: the outputs it last wrote.
_HOST_PEAK = BOOK_SIZE  # [N]
_HOST_TYPE = BOOK_SIZE + 1


def _region_limits(region, stop_threshold):
    """(quasi-static limit [N], transient limit [N] or None) of ``region`` (None: the threshold)."""
    if region is None:
        return stop_threshold, stop_threshold
    try:
        qs = region.quasi_static_force
        tr = region.transient_force
    except AttributeError:
        raise ParameterError(
            "region must have quasi_static_force and transient_force (a BodyRegion); "
            f"got {region!r}"
        ) from None
    qs = float(require_positive("region.quasi_static_force", qs))
    if tr is not None:
        tr = float(require_positive("region.transient_force", tr))
    return qs, tr


class ContactSafetyMonitor(LeafSystem):
    """Latched force stop plus online contact classification and a body-region limit check.

    .. pydrake_system::

        name: ContactSafetyMonitor
        input_ports:
        - contact_force
        - threshold (with threshold_input)
        - tip_kinematics (with max_tool_speed)
        output_ports:
        - stop
        - contact_type
        - peak_force
        - within_limit

    Ports (outputs served from discrete state, updated every ``time_step``):
        contact_force (3) [N]: force on the tool (its magnitude is what is judged).
        threshold (1) [N], only with ``threshold_input``: the stop threshold in force, read
        every tick (a gain scheduler's); ``stop_threshold`` is then not the stop's.
        tip_kinematics (15), only with ``max_tool_speed``: the robot sample's R_WE and V_WE
        (:attr:`~hrisafe.systems.robot_sample.RobotSampleLayout.tip_kinematics`, from the
        encoders).
        stop (1): 0, latched to 1 the first tick |F| > ``stop_threshold`` (the thesis's 35 N stop,
        section 6.2.2) or the tool tip's speed passes ``max_tool_speed``.
        contact_type (1): 0 no contact; 1 in contact, transient (not, or not yet, quasi-static);
        2 the current episode has become quasi-static (stays 2 until the episode ends).
        peak_force (1) [N]: largest |F| since the start.
        within_limit (1): 1 while every contact so far respected the limits; latched to 0 at
        the first violation.

    What counts as a violation, with Q = quasi-static and T = transient limit of ``region``
    (both ``stop_threshold`` when ``region`` is None; T None = transient contact not permitted):

    * ``limit_kind="auto"``: |F| above max(Q, T) at any tick (it breaks the limit of either
      kind); |F| > Q while the episode is quasi-static; an impact confirmed before the episode
      became quasi-static with peak > T (or any, if T is None); an episode that ends without
      becoming quasi-static with peak > T (or any, if T is None). A transient peak above Q
      followed by clamping below Q within 0.5 s is therefore accepted, as ISO/TS 15066 Annex A
      allows for quasi-static contact with a transient onset.
    * ``"quasi_static"``: |F| > Q at any tick in contact (the conservative reading).
    * ``"transient"``: |F| > T at any tick in contact (any contact, if T is None).

    Args:
        stop_threshold: stop threshold [N], > 0 (35 N: thesis Table 1 CSF of the neck front /
            larynx, the limit of its experiments).
        region: a ``hrisafe.models.body_regions.BodyRegion`` (any object with
            ``quasi_static_force`` [N] and ``transient_force`` [N] or None), or None.
        contact_threshold: |F| above which the tool is in contact [N], >= 0. ASSUMPTION: 2 N,
            above the estimator's noise floor.
        time_step: update period [s], > 0.
        window: IFA time span [s], > 0 (0.5 s).
        spread: IFA force spread [N], > 0 (5 N).
        limit_kind: one of ``LIMIT_KINDS``.
        threshold_input: declare the ``threshold`` input (scheduled stop thresholds).
        max_tool_speed: the speed supervision [m/s], > 0 (declares ``tip_kinematics``); None:
            none.
    """

    def __init__(
        self,
        stop_threshold: float = FORCE_LIMIT,
        region=None,
        contact_threshold: float = 2.0,
        time_step: float = CONTROL_PERIOD,
        window: float = 0.5,
        spread: float = 5.0,
        limit_kind: str = "auto",
        *,
        threshold_input: bool = False,
        max_tool_speed: float | None = None,
    ):
        super().__init__()
        self._speed2 = None  # [m^2/s^2] max_tool_speed squared; None: no speed supervision
        if max_tool_speed is not None:
            self._speed2 = float(require_positive("max_tool_speed", max_tool_speed)) ** 2
        self._stop_threshold = float(require_positive("stop_threshold", stop_threshold))
        self._threshold, self._window, self._spread = check_classifier_parameters(
            contact_threshold, window, spread
        )
        self._h = float(require_positive("time_step", time_step))
        if limit_kind not in LIMIT_KINDS:
            raise UnknownNameError("limit kind", limit_kind, LIMIT_KINDS)
        self._limit_kind = limit_kind
        self._qs_limit, self._tr_limit = _region_limits(region, self._stop_threshold)
        self._tr_permitted = self._tr_limit is not None
        tr = self._tr_limit if self._tr_permitted else -math.inf
        self._tr_value = tr  # [N]; -inf: every transient contact violates
        self._any_limit = max(self._qs_limit, tr)  # above it, every reading violates
        # Ring buffer: more than one window of samples (the band scan never needs more).
        self._capacity = int(math.ceil(self._window / self._h - 1e-9)) + 2

        self._force_port = self.DeclareVectorInputPort("contact_force", 3)
        self._threshold_port = (
            self.DeclareVectorInputPort("threshold", 1) if threshold_input else None
        )
        self._tip_port = (
            self.DeclareVectorInputPort("tip_kinematics", 15) if self._speed2 is not None else None
        )
        self._stop_index = self.DeclareDiscreteState(np.zeros(1))
        self._type_index = self.DeclareDiscreteState(np.zeros(1))
        self._peak_index = self.DeclareDiscreteState(np.zeros(1))
        self._within_index = self.DeclareDiscreteState(np.ones(1))
        # Memory: [classifier bookkeeping + last peak and type written | ring_t | ring_f |
        # dq_max | dq_min], one group so a tick fetches it once.
        head = initial_bookkeeping() + [0.0, 0.0]
        self._head = len(head)
        self._memory_index = self.DeclareDiscreteState(
            np.concatenate([head, np.zeros(4 * self._capacity)])
        )
        self._stop_port = self.DeclareStateOutputPort("stop", self._stop_index)
        self._type_port = self.DeclareStateOutputPort("contact_type", self._type_index)
        self._peak_port = self.DeclareStateOutputPort("peak_force", self._peak_index)
        self._within_port = self.DeclareStateOutputPort("within_limit", self._within_index)
        # Plain ints and slice bounds for the per-tick callback.
        self._stop_i, self._type_i = int(self._stop_index), int(self._type_index)
        self._peak_i, self._within_i = int(self._peak_index), int(self._within_index)
        self._memory_i = int(self._memory_index)
        c, o = self._capacity, self._head
        self._bounds = (o, o + c, o + 2 * c, o + 3 * c, o + 4 * c)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._h, offset_sec=0.0, update=self._update
        )

    def _update(self, context: Context, discrete_state) -> None:
        force = self._force_port.Eval(context)
        fx, fy, fz = float(force[0]), float(force[1]), float(force[2])
        f = math.sqrt(fx * fx + fy * fy + fz * fz)
        memory = discrete_state.get_mutable_vector(self._memory_i).get_mutable_value()
        o, b1, b2, b3, b4 = self._bounds
        s = memory[:o].tolist()
        events = classify_step(
            s,
            memory[o:b1],
            memory[b1:b2],
            memory[b2:b3],
            memory[b3:b4],
            self._capacity,
            context.get_time(),
            f,
            self._threshold,
            self._window,
            self._spread,
        )
        in_contact = s[IN_CONTACT] > 0.5
        quasi = s[EP_QUASI] > 0.5
        # Outputs are written only when they change.
        threshold = self._stop_threshold
        if self._threshold_port is not None:
            threshold = self._threshold_port.Eval(context)[0]
        tripped = f > threshold
        if self._tip_port is not None and not tripped:
            tip = tool_tip_velocity(self._tip_port.Eval(context))
            tripped = tip[0] * tip[0] + tip[1] * tip[1] + tip[2] * tip[2] > self._speed2
        if tripped:
            discrete_state.get_mutable_vector(self._stop_i).SetAtIndex(0, 1.0)
        contact_type = (2.0 if quasi else 1.0) if in_contact else 0.0
        if contact_type != s[_HOST_TYPE]:
            s[_HOST_TYPE] = contact_type
            discrete_state.get_mutable_vector(self._type_i).SetAtIndex(0, contact_type)
        if f > s[_HOST_PEAK]:
            s[_HOST_PEAK] = f
            discrete_state.get_mutable_vector(self._peak_i).SetAtIndex(0, f)
        memory[:o] = s
        if in_contact or events & EVENT_END:
            kind = self._limit_kind
            if kind == "auto":
                violated = (
                    (in_contact and f > self._any_limit)
                    or (in_contact and quasi and f > self._qs_limit)
                    or (
                        (events & EVENT_IMPACT or (events & EVENT_END and not quasi))
                        and s[EP_PEAK] > self._tr_value
                    )
                )
            elif kind == "quasi_static":
                violated = in_contact and f > self._qs_limit
            else:
                violated = in_contact and f > self._tr_value
            if violated:
                discrete_state.get_mutable_vector(self._within_i).SetAtIndex(0, 0.0)

    @property
    def limits(self) -> tuple[float, float | None]:
        """(quasi-static limit [N], transient limit [N] or None) used for ``within_limit``."""
        return self._qs_limit, self._tr_limit

    def get_contact_force_input_port(self):
        return self._force_port

    def get_stop_output_port(self):
        return self._stop_port

    def get_contact_type_output_port(self):
        return self._type_port

    def get_peak_force_output_port(self):
        return self._peak_port

    def get_within_limit_output_port(self):
        return self._within_port

"""The admittance filter as a Drake system, running an :class:`AdmittanceLaw` on the loop.

The filter turns the desired tool trajectory (p_d, v_d) and the force a person exerts on the tool
into an *admittance reference* (p_adm, v_adm) for the Cartesian position controller, axis by
axis, by the law's exact discretisation,
:mod:`hrisafe.systems.admittance_law`::

    x_{k+1} = A x_k + B u_k,   y_k = C x_k + D u_k,   u = [p_d; v_d; F],  y = [p_adm; v_adm; a]

:class:`AdmittanceFilter` runs it in Python (and, with ``matrices_input``, reads the matrices in
force from an input before every update: a gain schedule's); :func:`linear_admittance` is the
same law as Drake's C++ ``LinearSystem``.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem
from pydrake.systems.primitives import LinearSystem

from hrisafe.errors import ParameterError, require_vector
from hrisafe.systems.admittance_law import (
    MATRICES_SIZE,
    NUM_AXES,
    AdmittanceLaw,
    flatten_matrices,
    unflatten_matrices,
)


def linear_admittance(law: AdmittanceLaw, initial_position=None) -> LinearSystem:
    """``law`` as Drake's C++ ``LinearSystem`` (no Python on the loop).

    Its single input is u = [p_d; v_d; F] (9) [m; m/s; N] and its single output
    y = [p_adm; v_adm; a] (9) [m; m/s; m/s^2]; its time period is ``law.period``, its default
    state ``law.initial_state(initial_position)``. Wire it with ``Multiplexer([3, 3, 3])`` /
    ``Demultiplexer([3, 3, 3])``.
    """
    system = LinearSystem(*law.matrices(), law.period)
    system.configure_default_state(law.initial_state(initial_position))
    return system


class AdmittanceFilter(LeafSystem):
    """An :class:`AdmittanceLaw` on the controller's loop, one update per period.

    .. pydrake_system::

        name: AdmittanceFilter
        input_ports:
        - desired_position
        - desired_velocity
        - external_force
        - matrices (with matrices_input)
        output_ports:
        - admittance_position
        - admittance_velocity
        - admittance_acceleration

    Ports (all 3-vectors in the world frame W):
        desired_position [m], desired_velocity [m/s]: the reference (p_d, v_d);
        external_force [N]: force the environment exerts on the tool (design.md sign convention);
        admittance_position [m], admittance_velocity [m/s]: the thesis law's state (p_k, v_k),
        served from state (no direct feedthrough); the tracking law's p_d + e_k, v_d + e'_k;
        admittance_acceleration [m/s^2]: a_k = C_a x_k + D_a u_k, the continuous law's
        acceleration at the current state and input (direct feedthrough from the inputs).
        matrices (``MATRICES_SIZE``), only with ``matrices_input``: the (A, B, C, D) in force
        (:func:`flatten_matrices`), read at every update and output (gains that change during
        the run: a gain scheduler's); ``law`` then only gives the initial matrices.

    Args:
        law: the gains, the law and the update period.
        initial_position: p_0 [m] of the thesis law (v_0 = 0); None: the origin. The tracking
            law starts on the desired motion and takes none.
        matrices_input: declare the ``matrices`` input (a scheduled run).

    Raises:
        ParameterError: ``initial_position`` not a finite 3-vector, or given to the tracking law.
    """

    def __init__(
        self,
        law: AdmittanceLaw,
        initial_position=None,
        *,
        matrices_input: bool = False,
    ):
        super().__init__()
        if not isinstance(law, AdmittanceLaw):
            raise ParameterError(f"law must be an AdmittanceLaw; got {type(law).__name__}")
        x0 = law.initial_state(initial_position)
        A, B, C, D = law.matrices()
        self._law = law
        # Per-tick buffers: z = [x; u] (15), x+ = [A B] z, y = [C D] z.
        self._AB = np.hstack([A, B])
        self._CD = np.hstack([C, D])
        self._z = np.zeros(15)
        self._z_out = np.zeros(15)

        self._desired_position = self.DeclareVectorInputPort("desired_position", 3)
        self._desired_velocity = self.DeclareVectorInputPort("desired_velocity", 3)
        self._external_force = self.DeclareVectorInputPort("external_force", 3)
        self._matrices = (
            self.DeclareVectorInputPort("matrices", MATRICES_SIZE) if matrices_input else None
        )
        self._matrices_in_force = flatten_matrices(A, B, C, D)  # what _AB and _CD hold
        self._position_state = self.DeclareDiscreteState(BasicVector(x0[0:3]))
        self._velocity_state = self.DeclareDiscreteState(x0[3:6])
        if law.tracking:  # p_adm = p_d + e, v_adm = v_d + e': through from the inputs
            self._position_port = self.DeclareVectorOutputPort(
                "admittance_position", 3, lambda context, out: self._calc(context, out, 0)
            )
            self._velocity_port = self.DeclareVectorOutputPort(
                "admittance_velocity", 3, lambda context, out: self._calc(context, out, 1)
            )
        else:  # the state itself
            self._position_port = self.DeclareStateOutputPort(
                "admittance_position", self._position_state
            )
            self._velocity_port = self.DeclareStateOutputPort(
                "admittance_velocity", self._velocity_state
            )
        self._acceleration_port = self.DeclareVectorOutputPort(
            "admittance_acceleration", 3, lambda context, out: self._calc(context, out, 2)
        )
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=law.period, offset_sec=0.0, update=self._update
        )

    # -- per tick ---------------------------------------------------------------------------

    def _follow_matrices(self, context: Context) -> None:
        """Take the ``matrices`` input's (A, B, C, D) when they differ from those in force."""
        if self._matrices is None:
            return
        matrices = self._matrices.Eval(context)
        if np.array_equal(matrices, self._matrices_in_force):
            return
        A, B, C, D = unflatten_matrices(matrices)
        self._AB = np.hstack([A, B])
        self._CD = np.hstack([C, D])
        self._matrices_in_force = matrices.copy()

    def _update(self, context: Context, discrete_state) -> None:
        self._follow_matrices(context)
        z = self._z
        p = discrete_state.get_mutable_vector(0).get_mutable_value()
        v = discrete_state.get_mutable_vector(1).get_mutable_value()
        z[0:3] = p
        z[3:6] = v
        z[6:9] = self._desired_position.Eval(context)
        z[9:12] = self._desired_velocity.Eval(context)
        z[12:15] = self._external_force.Eval(context)
        x_next = self._AB.dot(z)
        p[:] = x_next[0:3]
        v[:] = x_next[3:6]

    def _calc(self, context: Context, output: BasicVector, block: int) -> None:
        """Output block 0 (position), 1 (velocity) or 2 (acceleration) of y = C x + D u."""
        self._follow_matrices(context)
        z = self._z_out
        z[0:3] = context.get_discrete_state(0).get_value()
        z[3:6] = context.get_discrete_state(1).get_value()
        z[6:9] = self._desired_position.Eval(context)
        z[9:12] = self._desired_velocity.Eval(context)
        z[12:15] = self._external_force.Eval(context)
        output.SetFromVector(self._CD[3 * block : 3 * block + 3].dot(z))

    # -- configuration ----------------------------------------------------------------------

    @property
    def law(self) -> AdmittanceLaw:
        """The law this filter was built with (its gains, law and period)."""
        return self._law

    @staticmethod
    def state_vector(position, velocity=(0.0, 0.0, 0.0)) -> np.ndarray:
        """x = [p; v] (6) [m; m/s], the state layout of :func:`linear_admittance` (for the
        tracking law the offset: p = e = p_adm - p_d, v = e')."""
        p = require_vector("position", position, NUM_AXES)
        v = require_vector("velocity", velocity, NUM_AXES)
        return np.concatenate([p, v])

    def set_initial_state(self, context: Context, position, velocity=(0.0, 0.0, 0.0)) -> None:
        """Set the state (p, v) [m, m/s] in this system's ``context`` (tracking law: the
        offset (e, e') from the desired motion)."""
        x = self.state_vector(position, velocity)
        if context.num_discrete_state_groups() != 2:
            raise ParameterError(
                "context must be an AdmittanceFilter context (2 discrete state groups); got one "
                f"with {context.num_discrete_state_groups()}: for the LinearSystem use "
                "context.SetDiscreteState(AdmittanceFilter.state_vector(p, v))"
            )
        context.SetDiscreteState(0, x[0:3])
        context.SetDiscreteState(1, x[3:6])

    # -- ports --------------------------------------------------------------------------------

    def get_desired_position_input_port(self):
        return self._desired_position

    def get_desired_velocity_input_port(self):
        return self._desired_velocity

    def get_external_force_input_port(self):
        return self._external_force

    def get_matrices_input_port(self):
        """The ``matrices`` input (declared with ``matrices_input`` only)."""
        if self._matrices is None:
            raise ParameterError(
                "matrices_input: this AdmittanceFilter runs its own matrices (built without "
                "matrices_input=True); it has no matrices input"
            )
        return self._matrices

    def get_admittance_position_output_port(self):
        return self._position_port

    def get_admittance_velocity_output_port(self):
        return self._velocity_port

    def get_admittance_acceleration_output_port(self):
        return self._acceleration_port

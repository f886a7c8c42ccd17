"""Cartesian admittance filter: a virtual mass-spring-damper driven by the external force.

The filter turns the desired tool trajectory (p_d [m], v_d [m/s]) and the force F [N] a person
exerts on the tool into an admittance reference (p_adm, v_adm) for the Cartesian position
controller, axis by axis, with mass M [kg], damping B [N s/m] and stiffness K [N/m]:

* ``law="thesis"`` (thesis section 5.4.5, the C++ ``admittance_fcn``; eq. 5.6):
  ``a = M^-1 (F - B v_adm - K (p_adm - p_d))``; a ramp of speed v lags by B v / K.
* ``law="tracking"`` (thesis eq. 6.1) in error coordinates, e = p_adm - p_d:
  ``M e'' + B e' + K e = F``, ``p_adm = p_d + e``, ``v_adm = v_d + e'``; with no force the
  reference is the desired trajectory exactly. ``admittance_acceleration`` is then e''.

Discretisation: semi-implicit Euler as in the thesis code and eqs. 5.4-5.6, per axis the
linear discrete system ``x_{k+1} = A x_k + B u_k``, ``y_k = C x_k + D u_k`` with
x = [p; v] (thesis) or [e; e'] (tracking), u = [p_d; v_d; F], y = [p_adm; v_adm; a], held for
all three axes in one set of matrices (x 6, u 9, y 9, ordered [x y z] within each block) from
the one-axis law :func:`axis_law`. The same matrices drive this Python system and the C++
``LinearSystem`` of :meth:`AdmittanceFilter.as_linear_system`, and ``axis_law`` runs
symbolically in the optimiser's reduced model. With ``matrices_input`` the filter reads them,
flattened by :func:`flatten_matrices`, from an input port before every update (a gain
schedule). The filter is asymptotically stable iff K h^2 + 2 B h < 4 M (h the period [s]);
:func:`discrete_spectral_radius` returns max |z| over the axes. The derivation:
docs/derivations.md, section "Admittance filter".
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem
from pydrake.systems.primitives import LinearSystem

from hrisafe.defaults import ADMITTANCE_LAWS, TIME_STEP
from hrisafe.errors import (
    ParameterError,
    UnknownNameError,
    require_positive,
    require_vector,
)

_NUM_AXES = 3

#: The discrete matrices' shapes (x 6, u 9, y 9), in the order :func:`flatten_matrices` lays
#: them out.
MATRIX_SHAPES = {"A": (6, 6), "B": (6, 9), "C": (9, 6), "D": (9, 9)}
#: Entries of the flattened matrices (the ``matrices`` input's size).
MATRICES_SIZE = sum(rows * cols for rows, cols in MATRIX_SHAPES.values())


def _axis_parameters(mass, damping, stiffness, time_step):
    m = require_vector("mass", mass, _NUM_AXES, broadcast_scalar=True)
    require_positive("mass", m)
    b = require_vector("damping", damping, _NUM_AXES, broadcast_scalar=True)
    require_positive("damping", b, allow_zero=True)
    k = require_vector("stiffness", stiffness, _NUM_AXES, broadcast_scalar=True)
    require_positive("stiffness", k, allow_zero=True)
    h = float(require_positive("time_step", time_step))
    return m, b, k, h


@dataclasses.dataclass(frozen=True)
class AxisLaw:
    """The discrete filter on one axis: x = [p; v] (thesis) or [e; e'] (tracking),
    u = [p_d; v_d; F], y = [p_adm; v_adm; a]; x_{k+1} = A x_k + B u_k, y_k = C x_k + D u_k.

    Entries are whatever :func:`axis_law` was given: floats, numpy arrays (one entry per axis)
    or CasADi expressions (the optimiser's reduced model runs this same law symbolically).
    """

    A: tuple[tuple, tuple]  # 2 x 2
    B: tuple[tuple, tuple]  # 2 x 3
    C: tuple[tuple, tuple, tuple]  # 3 x 2
    D: tuple[tuple, tuple, tuple]  # 3 x 3

    def next_state(self, x, u) -> tuple:
        """x_{k+1} = A x_k + B u_k (x: 2 entries, u: 3)."""
        return tuple(_dot(a, x) + _dot(b, u) for a, b in zip(self.A, self.B, strict=True))

    def output(self, x, u) -> tuple:
        """y_k = C x_k + D u_k = (p_adm, v_adm, a)."""
        return tuple(_dot(c, x) + _dot(d, u) for c, d in zip(self.C, self.D, strict=True))


def _dot(row, vector):
    total = row[0] * vector[0]
    for r, v in zip(row[1:], vector[1:], strict=True):
        total = total + r * v
    return total


def axis_law(mass, damping, stiffness, time_step, tracking) -> AxisLaw:
    """The filter's discrete law on one axis (the module docstring), arithmetic only.

    Args:
        mass, damping, stiffness: M [kg], B [N s/m], K [N/m] (numbers, arrays or symbols).
        time_step: h [s].
        tracking: 1 for the tracking law in error coordinates, 0 for the thesis law (a number
            or a symbol that is 0 or 1).

    a = Ca x + Da u with Ca = [-K/M, -B/M], Da = [(1 - c) K/M, 0, 1/M]; v+ = v + h a,
    p+ = p + h v+; the output passes c p_d and c v_d (p_adm = p_d + e, v_adm = v_d + e').
    """
    h, c = time_step, tracking
    ca = (-stiffness / mass, -damping / mass)
    da = ((1.0 - c) * stiffness / mass, 0.0, 1.0 / mass)
    # A = [[1, h], [0, 1]] + [h^2; h] Ca, B = [h^2; h] Da (the 0.0 + keeps that entry +0.0 at
    # K = 0, as the three-axis matrices always had it).
    return AxisLaw(
        A=((1.0 + h * h * ca[0], h + h * h * ca[1]), (0.0 + h * ca[0], 1.0 + h * ca[1])),
        B=(tuple(h * h * d for d in da), tuple(h * d for d in da)),
        C=((1.0, 0.0), (0.0, 1.0), ca),
        D=((c, 0.0, 0.0), (0.0, c, 0.0), da),
    )


def admittance_matrices(mass, damping, stiffness, time_step=TIME_STEP, law="thesis"):
    """The discrete matrices (A, B, C, D) of the admittance filter for three axes.

    Args:
        mass: virtual mass M per axis [kg], > 0 (scalar or 3-vector).
        damping: virtual damping B per axis [N s/m], >= 0.
        stiffness: virtual stiffness K per axis [N/m], >= 0.
        time_step: sample period h [s], > 0.
        law: ``"thesis"`` or ``"tracking"`` (see the module docstring).

    Returns:
        A (6, 6), B (6, 9), C (9, 6), D (9, 9) with x = [p; v], u = [p_d; v_d; F],
        y = [p; v; a]: :func:`axis_law` on each axis, blocks ordered [x y z].
    """
    m, b, k, h = _axis_parameters(mass, damping, stiffness, time_step)
    if law not in ADMITTANCE_LAWS:
        raise UnknownNameError("admittance law", law, ADMITTANCE_LAWS)
    per_axis = axis_law(m, b, k, h, 1.0 if law == "tracking" else 0.0)
    return tuple(_block_diagonal(M) for M in (per_axis.A, per_axis.B, per_axis.C, per_axis.D))


def _block_diagonal(rows) -> np.ndarray:
    """The three-axis matrix of a per-axis one: entry (i, j) becomes a diagonal 3 x 3 block."""
    return np.block(
        [[np.diag(np.broadcast_to(np.asarray(e, dtype=float), _NUM_AXES)) for e in r] for r in rows]
    )


def flatten_matrices(A, B, C, D) -> np.ndarray:
    """(A, B, C, D) as one vector: each matrix column-major, in that order (``MATRICES_SIZE``)."""
    return np.concatenate([np.asarray(M, dtype=float).reshape(-1, order="F") for M in (A, B, C, D)])


def unflatten_matrices(vector) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The inverse of :func:`flatten_matrices`: (A, B, C, D) from their vector."""
    v = np.asarray(vector, dtype=float)
    if v.shape != (MATRICES_SIZE,):
        raise ParameterError(f"matrices must be {MATRICES_SIZE} numbers; got shape {v.shape}")
    out, start = [], 0
    for rows, cols in MATRIX_SHAPES.values():
        out.append(v[start : start + rows * cols].reshape(rows, cols, order="F"))
        start += rows * cols
    return tuple(out)


def discrete_spectral_radius(mass, damping, stiffness, time_step=TIME_STEP) -> float:
    """Spectral radius max |eig(A)| of the filter's discrete state matrix (both laws share A).

    < 1: asymptotically stable; == 1: marginal (B = 0 or K = 0); > 1: the 1 kHz
    discretisation diverges. Closed form of the condition in the module docstring.
    """
    A, _, _, _ = admittance_matrices(mass, damping, stiffness, time_step)
    return float(np.max(np.abs(np.linalg.eigvals(A))))


class AdmittanceFilter(LeafSystem):
    """Per-axis virtual mass-spring-damper on the 1 kHz loop (semi-implicit Euler).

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
        admittance_position [m], admittance_velocity [m/s]: the discrete state (p_k, v_k), served
        from state (no Python call, no direct feedthrough);
        admittance_acceleration [m/s^2]: a_k = C_a x_k + D_a u_k, the acceleration the next update
        integrates (direct feedthrough from the inputs).
        matrices (``MATRICES_SIZE``), only with ``matrices_input``: the (A, B, C, D) in force
        (:func:`flatten_matrices`), read at every update and output (gains that change during
        the run: a gain scheduler's); the constructor's gains then only give the initial state.

    Args:
        mass: virtual mass M per axis [kg], > 0; scalar or 3-vector.
        damping: virtual damping B per axis [N s/m], >= 0.
        stiffness: virtual stiffness K per axis [N/m], >= 0.
        law: ``"thesis"`` (damping on v_adm, section 5.4.5) or ``"tracking"`` (eq. 6.1 in
            error coordinates: the offset from the desired motion, which starts at zero).
        time_step: update period h [s], > 0; 1e-3 for the Gen3's 1 kHz loop.
        initial_position: default p_0 [m] of the thesis law (v_0 = 0); None: the origin. The
            tracking law starts on the desired motion and takes none.
        matrices_input: declare the ``matrices`` input (a scheduled run); without it the
            filter runs its own matrices and costs nothing more.

    The constructor does not reject an unstable discretisation (it can be worth simulating);
    check :meth:`is_discretisation_stable` (stability condition in the module docstring).
    """

    def __init__(
        self,
        mass,
        damping,
        stiffness,
        law: str = "thesis",
        time_step: float = TIME_STEP,
        initial_position=None,
        *,
        matrices_input: bool = False,
    ):
        super().__init__()
        A, B, C, D = admittance_matrices(mass, damping, stiffness, time_step, law)
        if law == "tracking" and initial_position is not None:
            raise ParameterError(
                "initial_position: the tracking law's state is the offset from the desired "
                "motion and starts at zero (the reference starts at p_d); give none"
            )
        p0 = require_vector(
            "initial_position", np.zeros(_NUM_AXES) if initial_position is None else
            initial_position, _NUM_AXES,
        )  # fmt: skip
        self._mass, self._damping, self._stiffness, self._time_step = _axis_parameters(
            mass, damping, stiffness, time_step
        )
        self._law = law
        self._A, self._B, self._C, self._D = A, B, C, D
        self._initial_position = p0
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
        self._position_state = self.DeclareDiscreteState(BasicVector(p0))
        self._velocity_state = self.DeclareDiscreteState(np.zeros(3))
        if law == "tracking":  # p_adm = p_d + e, v_adm = v_d + e': through from the inputs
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
            period_sec=self._time_step, offset_sec=0.0, update=self._update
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
    def law(self) -> str:
        """The admittance law, ``"thesis"`` or ``"tracking"``."""
        return self._law

    @property
    def time_step(self) -> float:
        """Update period [s]."""
        return self._time_step

    def discrete_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Copies of (A, B, C, D): x = [p; v] (thesis) or [e; e'] (tracking) (6),
        u = [p_d; v_d; F] (9), y = [p_adm; v_adm; a] (9)."""
        return self._A.copy(), self._B.copy(), self._C.copy(), self._D.copy()

    def spectral_radius(self) -> float:
        """max |eig(A)| over the three axes (see the module docstring for the closed form)."""
        return float(np.max(np.abs(np.linalg.eigvals(self._A))))

    def is_discretisation_stable(self, *, allow_marginal: bool = False, tol: float = 1e-12):
        """Whether the discrete filter is stable at its time step.

        Args:
            allow_marginal: accept a spectral radius of 1 (B = 0 or K = 0) within ``tol``.
            tol: tolerance on the spectral radius [-].

        Returns:
            ``spectral_radius() < 1 - tol`` (or ``<= 1 + tol`` with ``allow_marginal``).
        """
        rho = self.spectral_radius()
        return rho <= 1.0 + tol if allow_marginal else rho < 1.0 - tol

    def as_linear_system(self) -> LinearSystem:
        """The same law as Drake's C++ ``LinearSystem`` (no Python on the loop).

        Its single input is u = [p_d; v_d; F] (9) [m; m/s; N] and its single output
        y = [p_adm; v_adm; a] (9) [m; m/s; m/s^2]; its time period is ``time_step``, its
        default state :meth:`initial_state`. Wire it with ``Multiplexer([3, 3, 3])`` /
        ``Demultiplexer([3, 3, 3])``; set another initial state with
        ``context.SetDiscreteState(filter.state_vector(p, v))``.
        """
        system = LinearSystem(self._A, self._B, self._C, self._D, self._time_step)
        system.configure_default_state(self.initial_state())
        return system

    def initial_state(self) -> np.ndarray:
        """The state the filter starts from (:meth:`state_vector`): [p_0; 0] (6) [m; m/s] for
        the thesis law, the zero offset for the tracking law."""
        if self._law == "tracking":
            return np.zeros(2 * _NUM_AXES)
        return self.state_vector(self._initial_position)

    @staticmethod
    def state_vector(position, velocity=(0.0, 0.0, 0.0)) -> np.ndarray:
        """x = [p; v] (6) [m; m/s], the state layout of :meth:`as_linear_system` (for the
        tracking law the offset: p = e = p_adm - p_d, v = e')."""
        p = require_vector("position", position, _NUM_AXES)
        v = require_vector("velocity", velocity, _NUM_AXES)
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

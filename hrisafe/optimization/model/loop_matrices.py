"""The reduced loop linearised: the matrices the certificates are proved on.

:func:`interaction_matrices` is the discrete closed loop pressed on a wall-backed body spring
(contact engaged, no stop), the Jacobian of the reduced model's own tick
(:func:`hrisafe.optimization.model.reduced_model.step_expr`), so the certificates and the simulation
share one law; :func:`admittance_port_matrices` is the admittance filter alone as the port
F -> v_adm of the passivity certificate.
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from hrisafe.errors import require_positive
from hrisafe.optimization.model.reduced_model import IDX, NP, NX, PARAM_NAMES, LoopParams, step_expr


@functools.cache
def _linear_matrices_function() -> ca.Function:
    """``(p, k_h) -> (A, Bs)``: Jacobians of the contact-engaged, stop-free tick (6 states)."""
    z = ca.SX.sym("z", NX)
    p = ca.SX.sym("p", NP)
    k = ca.SX.sym("k")
    p_k = ca.vertcat(p[: PARAM_NAMES.index("k_h")], k, p[PARAM_NAMES.index("k_h") + 1 :])
    zn = step_expr(z, p_k, linear=True)
    keep = [IDX[n] for n in LINEAR_STATES]
    zs = ca.vertcat(*[z[i] for i in keep])
    zns = ca.vertcat(*[zn[i] for i in keep])
    A = ca.jacobian(zns, zs)
    Bs = ca.jacobian(zns, z[IDX["s_ref"]])  # reference position input
    A = ca.substitute(A, z, ca.DM.zeros(NX))
    Bs = ca.substitute(Bs, z, ca.DM.zeros(NX))
    return ca.Function("linear_tick", [p, k], [A, Bs], ["p", "k_h"], ["A", "B"])


#: State of the linear interaction loop (clamping against a wall, contact engaged, no stop).
LINEAR_STATES = ("filter_p", "filter_v", "x", "v", "u", "f_hat")


def interaction_matrices(params: LoopParams, human_stiffness: float):
    """Discrete closed-loop matrices of the interaction loop at body stiffness k [N/m].

    States :data:`LINEAR_STATES` (the body is a wall-backed spring, contact engaged, stop off);
    ``z+ = A(k) z + B s_ref``. ``A(k)`` is affine in k: ``A(k) = A(0) + k (A(1) - A(0))``.

    Returns:
        (A (6x6), B (6x1)) as numpy arrays.
    """
    require_positive("human_stiffness", human_stiffness, allow_zero=True)
    A, B = _linear_matrices_function()(params.vector("clamping"), float(human_stiffness))
    return np.array(A), np.array(B)


def admittance_port_matrices(params: LoopParams):
    """The admittance filter alone as the discrete port F -> y (reference fixed at 0).

    State (p_adm, v_adm) (either law's, the reference being 0); input F_hat [N] held over the
    step; output y_k = (p_k+1 - p_k) / dt [m/s], the mean velocity over the step, so the work of
    F_k over the step is exactly F_k y_k dt (the discrete power pairing). The law is the arm's
    (:meth:`LoopParams.admittance_law`).

    Returns:
        (A 2x2, B 2x1, C 1x2, D 1x1) numpy arrays.
    """
    law = params.admittance_law().axis(1)
    A = np.array(law.A, dtype=float)
    Bm = np.array([[law.B[0][2]], [law.B[1][2]]])  # the force column of B
    C = (A[0:1, :] - np.array([[1.0, 0.0]])) / params.dt
    D = Bm[0:1, :] / params.dt
    return A, Bm, C, D

"""Which part of the arm is touched, where and how hard, from the joint-torque residual alone.

The momentum observer's residual r [N m] (the estimator's ``external_joint_torque``) is what a
contact force f [N] at a point p of link i does to the joints: r = J_p(q)^T f, where the columns
of J_p beyond joint i are zero. So the last joint with a significant residual bounds the touched
link from below (Haddadin et al., "Robot collisions: a survey on detection, isolation, and
identification", IEEE T-RO 2017: isolation); a force whose line of action crosses joint i's axis
leaves r_i = 0, so the parts from that link outwards are all candidates.

On each candidate part the contact point p [m] is the least-squares fit over its collision
capsule (:mod:`hrisafe.models.gen3.links`): on the lateral surface f is along the inward normal
(ASSUMPTION: frictionless contact, as the project's tissue model); a sphere (a hemisphere of the
capsule, the tool tip) is met by any force through its centre. The most proximal part whose
misfit is within ``tie`` of the best wins. A link reached by fewer than three joints gives too
few equations to place the point; ``hint`` (a point near the contact, e.g. the region's
position from perception) then picks the fitting point nearest it. The fits' equations:
docs/derivations.md, section "Contact isolation".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from hrisafe.errors import require_positive, require_vector
from hrisafe.models.gen3 import NUM_JOINTS, TOOL_TIP_RADIUS, ActuatorModel, make_gen3_plant
from hrisafe.models.gen3.links import MOVING_LINKS, TOOL, link_capsule

#: Default significance threshold on each joint's residual [N m]. ASSUMPTION: 10x the Gen3
#: torque sensors' noise the uncertainty set samples (0.05 N m), well above the observer's
#: ripple in the ideal world.
JOINT_THRESHOLD = 0.5
#: Spacing of the candidate points on a link's surface [m]; the refinement grid is 5x finer.
SPACING = 0.01
#: Misfit, as a fraction of |r|, within which two fits are taken as equally good [-]: a more
#: proximal part (or, with a hint, the point nearer it) then wins. ASSUMPTION: 0.1 %, above
#: the refinement's own error (exact fits reach ~1e-9), below the misfit of a wrong link
#: (0.8 % in the tests' closest case); a noisy residual needs a larger ``tie``.
FIT_TOLERANCE = 1e-3
#: Smallest torque scale [N m] (keeps the tolerances positive at r = 0).
EXACT = 1e-9
#: Grid points each link's refinement starts from [-].
STARTS = 4
#: Pull of the hint in the refinement, per metre, as a fraction of |r| [1/m].
HINT_WEIGHT = 1e-3


@dataclass(frozen=True)
class ContactEstimate:
    """The isolated contact.

    Attributes:
        part: ``"tool"``, a link's name, or None (no joint's residual is significant).
        last_joint: the last joint (1-based) whose residual passes its threshold; 0: none.
        point: contact point in W [m] (None without a contact).
        force: force of the person on the arm, W [N] (None without a contact).
        misfit: |r - J_p^T f| [N m] of the fit.
    """

    part: str | None
    last_joint: int
    point: np.ndarray | None = None
    force: np.ndarray | None = None
    misfit: float = 0.0

    @property
    def magnitude(self) -> float:
        """|f| [N] (0 without a contact)."""
        return 0.0 if self.force is None else float(np.linalg.norm(self.force))


@dataclass(frozen=True)
class _Fit:
    part: str
    point: np.ndarray  # [m] W
    force: np.ndarray  # [N] W
    misfit: float  # [N m]


class ContactIsolator:
    """Isolates a contact from the residual (module docstring), with the nominal arm model.

    Args:
        actuator: the model's drive train (kinematics do not depend on it).
        threshold: per-joint significance threshold [N m], scalar or 7.
        spacing: candidate-point spacing on the link surfaces [m].
        tie: misfit, as a fraction of |r|, within which a more proximal part (or, with a hint,
            the nearer one) wins [-].
    """

    def __init__(
        self,
        actuator: ActuatorModel | None = None,
        threshold=JOINT_THRESHOLD,
        spacing: float = SPACING,
        tie: float = FIT_TOLERANCE,
    ):
        self.threshold = require_positive(
            "threshold [N m]",
            require_vector("threshold", threshold, NUM_JOINTS, broadcast_scalar=True),
        )
        self.spacing = float(require_positive("spacing [m]", spacing))
        self.tie = float(require_positive("tie", tie, allow_zero=True))
        self._plant, self._gen3 = make_gen3_plant(actuator)
        self._context = self._plant.CreateDefaultContext()
        self._grids = {link: link_capsule(link).surface_grid(self.spacing) for link in MOVING_LINKS}

    def last_joint(self, residual) -> int:
        """The last joint (1-based) whose |r_i| passes its threshold; 0 when none does."""
        r = require_vector("residual", residual, NUM_JOINTS)
        significant = np.flatnonzero(np.abs(r) > self.threshold)
        return int(significant[-1]) + 1 if significant.size else 0

    def isolate(self, q, residual, hint=None) -> ContactEstimate:
        """The contact behind ``residual`` [N m] at joint positions ``q`` [rad].

        Args:
            q: joint positions [rad] (7).
            residual: the external joint torque [N m] (7).
            hint: a point near the contact, W [m]; picks among exactly fitting points.
        """
        r = require_vector("residual", residual, NUM_JOINTS)
        k = self.last_joint(r)
        if k == 0:
            return ContactEstimate(None, 0)
        self._plant.SetPositions(self._context, require_vector("q", q, NUM_JOINTS))
        hint = None if hint is None else require_vector("hint", hint, 3)
        parts = [*MOVING_LINKS[k - 1 :], TOOL]
        fits = [self._fit_tool(r) if p == TOOL else self._fit_link(p, r, hint) for p in parts]
        scale = max(float(np.linalg.norm(r)), EXACT)
        good = [f for f in fits if f.misfit <= min(g.misfit for g in fits) + self.tie * scale]
        if hint is None:
            chosen = good[0]  # the most proximal: the last-joint rule
        else:
            chosen = min(good, key=lambda f: float(np.linalg.norm(f.point - hint)))
        return ContactEstimate(chosen.part, k, chosen.point, chosen.force, chosen.misfit)

    # ------------------------------------------------------------------------------------------

    def _jacobians(self, frame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(J_w, J_v, p_WFo): angular and translational Jacobians of ``frame``'s origin [-, m]."""
        plant, world = self._plant, self._plant.world_frame()
        J = plant.CalcJacobianSpatialVelocity(
            self._context, JacobianWrtVariable.kV, frame, np.zeros(3), world, world
        )
        origin = plant.CalcRelativeTransform(self._context, world, frame).translation()
        return J[:3], J[3:], origin

    def _fit_tool(self, r: np.ndarray) -> _Fit:
        """A force through the tool-tip centre c: J_c^T f = r by least squares."""
        _, J_v, c = self._jacobians(self._gen3.tool_tip_frame)
        f = np.linalg.lstsq(J_v.T, r, rcond=None)[0]
        misfit = float(np.linalg.norm(r - J_v.T @ f))
        magnitude = float(np.linalg.norm(f))
        point = c - TOOL_TIP_RADIUS * f / magnitude if magnitude > 0.0 else c
        return _Fit(TOOL, point, f, misfit)

    def _fit_link(self, link: str, r: np.ndarray, hint) -> _Fit:
        """The best force on the link's capsule: over its lateral surface (candidate points,
        the best few refined by least squares) and its two hemispheres."""
        frame = self._plant.GetBodyByName(link, self._gen3.model_instance).body_frame()
        X_WL = self._plant.CalcRelativeTransform(self._context, self._plant.world_frame(), frame)
        surface = _LinkSurface(link_capsule(link), X_WL, *self._jacobians(frame))
        scale = max(float(np.linalg.norm(r)), EXACT)  # [N m]
        z, phi = self._grids[link]
        lam, misfit = _normal_fit(surface.rows(z, phi), r)
        if hint is None:
            starts = np.argsort(misfit)[:STARTS]
        else:  # the candidates nearest the hint among those that fit
            near = np.linalg.norm(surface.points(z, phi) - hint, axis=1)
            fitting = np.flatnonzero(misfit <= misfit.min() + FIT_TOLERANCE * scale)
            starts = fitting[np.argsort(near[fitting])[:STARTS]]
        fits = [surface.refine(r, z[i], phi[i], hint, scale) for i in starts]
        fits += [f for f in (surface.cap_fit(r, end) for end in (0, 1)) if f is not None]
        best = fits[0]
        for fit in fits[1:]:
            if _better(fit, best, hint, scale):
                best = fit
        return _Fit(link, *best)


@dataclass(frozen=True)
class _LinkSurface:
    """A link's capsule at one configuration, with its frame's Jacobians (for the fits).

    A lateral point takes a force along its inward normal; a hemisphere any force through its
    centre that points into it (as the tool-tip sphere).
    """

    capsule: object  # LinkCapsule
    X_WL: object  # RigidTransform
    J_w: np.ndarray  # [-] 3x7
    J_v: np.ndarray  # [m] 3x7, of the link frame's origin
    origin: np.ndarray  # [m] W

    def points(self, z, phi) -> np.ndarray:
        p_L, _ = self.capsule.surface_at(z, phi)
        return p_L @ self.X_WL.rotation().matrix().T + self.X_WL.translation()

    def rows(self, z, phi, with_geometry: bool = False):
        """a_i = -J_p^T n_i = -(J_v^T n_i + J_w^T ((p_i - o) x n_i)), one row per lateral
        point; with the points and their outward normals in W."""
        p_L, n_L = self.capsule.surface_at(z, phi)
        R = self.X_WL.rotation().matrix()
        p_W, n_W = p_L @ R.T + self.X_WL.translation(), n_L @ R.T
        A = -(n_W @ self.J_v + np.cross(p_W - self.origin, n_W) @ self.J_w)
        return (A, p_W, n_W) if with_geometry else A

    def refine(self, r, z0, phi0, hint, scale):
        """Least squares over (z, phi) from (z0, phi0); with a hint, a weak pull towards it
        (HINT_WEIGHT of the torque scale per metre) picks the nearest exact fit. Returns
        (point, force, misfit)."""
        half = self.capsule.length / 2

        def residual(x):
            A, p_W, _ = self.rows(x[0], x[1], with_geometry=True)
            lam, _ = _normal_fit(A, r)
            out = r - lam[0] * A[0]
            if hint is None:
                return out
            return np.concatenate([out, HINT_WEIGHT * scale * (p_W[0] - hint)])

        x0 = [np.clip(z0, -half, half), phi0]
        from scipy.optimize import least_squares  # scipy.optimize: ~0.8 s, only to isolate

        x = least_squares(residual, x0, bounds=([-half, -np.inf], [half, np.inf])).x
        A, p_W, n_W = self.rows(x[0], x[1], with_geometry=True)
        lam, misfit = _normal_fit(A, r)
        return p_W[0], -lam[0] * n_W[0], float(misfit[0])

    def cap_fit(self, r, end: int):
        """A force through hemisphere ``end``'s centre c (J_c^T f = r by least squares), or
        None when it does not point into that hemisphere. Returns (point, force, misfit)."""
        R = self.X_WL.rotation().matrix()
        c = R @ self.capsule.ends_L[end] + self.X_WL.translation()
        outward = (1.0 if end else -1.0) * (R @ self.capsule.axis_L)
        J_c = self.J_v - _skew(c - self.origin) @ self.J_w
        f = np.linalg.lstsq(J_c.T, r, rcond=None)[0]
        magnitude = float(np.linalg.norm(f))
        if magnitude == 0.0 or f @ outward > 0.0:  # pulls, or leaves through the lateral side
            return None
        point = c - self.capsule.radius * f / magnitude
        return point, f, float(np.linalg.norm(r - J_c.T @ f))


def _skew(x: np.ndarray) -> np.ndarray:
    """The cross-product matrix [x]: [x] y = x cross y."""
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


def _better(fit, best, hint, scale) -> bool:
    """Lower misfit; between fits equally exact, the one nearer the hint."""
    if hint is not None and abs(fit[2] - best[2]) <= FIT_TOLERANCE * scale:
        return float(np.linalg.norm(fit[0] - hint)) < float(np.linalg.norm(best[0] - hint))
    return fit[2] < best[2]


def _normal_fit(A: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per row a of A: lambda = max(0, a.r / a.a) and the misfit |r - lambda a| [N m]."""
    aa = np.einsum("ij,ij->i", A, A)
    ar = A @ r
    lam = np.where(aa > 0.0, np.maximum(ar, 0.0) / np.where(aa > 0.0, aa, 1.0), 0.0)
    misfit2 = r @ r - 2.0 * lam * ar + lam * lam * aa
    return lam, np.sqrt(np.maximum(misfit2, 0.0))

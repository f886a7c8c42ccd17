"""The reduced loop model against closed forms, an independent Drake computation of Lambda, and
the first-order lag's exact ramp delay."""

import math

import numpy as np
import pytest

from hrisafe.config import load_scenario
from hrisafe.diagrams.simulate import run_scenario
from hrisafe.errors import ParameterError, UnknownNameError
from hrisafe.optimization.model import arm_axis as ax
from hrisafe.optimization.model import closed_forms as cf
from hrisafe.optimization.model import loop_matrices as lm
from hrisafe.optimization.model import reduced_model as rm
from hrisafe.systems.admittance_law import AdmittanceLaw

KP = rm.KP_POSITION


@pytest.mark.parametrize("K, B", [(150.0, 25.0), (1500.0, 25.0), (36.0, 12.0)])
def test_free_steady_error_is_series_springs(K, B):
    p = rm.LoopParams(stiffness=K, damping=B, disturbance=2.0, stop_threshold=None)
    tr = rm.simulate(p, "free", num_steps=rm.horizon_steps(p, settle=6.0))
    err = tr.column("x")[-1] - p.path_length
    # e = F_d (1/K + 1/Kp), hand-written: F_d = 2 N.
    assert err == pytest.approx(2.0 * (1.0 / K + 1.0 / KP), rel=1e-5)
    assert cf.steady_error(2.0, K) == pytest.approx(2.0 * (1.0 / K + 1.0 / KP))


@pytest.mark.parametrize("law", ["thesis", "tracking"])
def test_ramp_lag(law):
    K, B, v = 150.0, 25.0, 0.03
    p = rm.LoopParams(stiffness=K, damping=B, speed=v, disturbance=0.0, law=law)
    tr = rm.simulate(p, "free", num_steps=5000)  # 5 s: mid-path, transient long gone
    k = 4500
    lag = v * k * p.dt - tr.column("x")[k]
    expected = (B * v / K if law == "thesis" else 0.0) + p.arm_damping * v / KP
    assert lag == pytest.approx(expected, rel=1e-5, abs=1e-9)
    assert cf.ramp_lag(B, v, K, law, KP, p.arm_damping) == pytest.approx(expected)


@pytest.mark.parametrize("F_d", [0.0, 2.0])
def test_quasi_static_clamping_force(F_d):
    K, k_h, s_c = 150.0, 10000.0, 0.1
    p = rm.LoopParams(stiffness=K, human_stiffness=k_h, disturbance=F_d, stop_threshold=None)
    tr = rm.simulate(p, "clamping", s_c, num_steps=rm.horizon_steps(p, settle=6.0))
    depth = p.path_length - s_c
    c_ctrl = 1 / K + 1 / KP
    expected = (depth + F_d * c_ctrl) / (c_ctrl + 1 / k_h)
    assert tr.force[-1] == pytest.approx(expected, rel=1e-5)
    assert cf.clamping_force(depth, K, k_h, KP, F_d) == pytest.approx(expected)


def test_admittance_frequency_and_damping_from_simulation():
    # An underdamped filter: zeta = 0.1. Its free response to the disturbance step (estimator
    # starts at 0) oscillates at omega_n sqrt(1 - zeta^2) and decays at zeta omega_n.
    M, K = 2.0, 800.0
    B = 0.1 * 2 * math.sqrt(K * M)
    p = rm.LoopParams(mass=M, stiffness=K, damping=B, disturbance=1.0, speed=0.0)
    z0 = np.zeros(rm.NX)
    z0[rm.IDX["x_h"]] = 1e9
    z0[rm.IDX["p_hold"]] = -1e9
    tr = rm.simulate(p, "free", num_steps=4000, z0=z0)
    y = tr.column("filter_p") - 1.0 / K
    t = tr.time
    peaks = [i for i in range(1, len(y) - 1) if y[i] > y[i - 1] and y[i] >= y[i + 1]]
    peaks = [i for i in peaks if y[i] > 0]
    period = np.mean(np.diff(t[peaks[:5]]))
    decay = np.log(y[peaks[0]] / y[peaks[4]]) / (t[peaks[4]] - t[peaks[0]])
    wn, zeta = cf.natural_frequency(K, M), cf.damping_ratio(B, K, M)
    assert wn == pytest.approx(20.0) and zeta == pytest.approx(0.1)
    assert 2 * math.pi / period == pytest.approx(wn * math.sqrt(1 - zeta**2), rel=0.01)
    assert decay == pytest.approx(zeta * wn, rel=0.02)


def test_two_body_transient_peak():
    # A free tool (PD off, no damping) at 0.3 m/s hitting the free body mass: v sqrt(mu k_H).
    v0 = 0.3
    p = rm.LoopParams(
        kp=1e-9, kd=0.0, arm_damping=0.0, disturbance=0.0, speed=0.0, stop_threshold=None
    )
    z0 = rm.equilibrium_state(p, "collision", 0.0)
    z0[rm.IDX["x"]] = -0.005
    z0[rm.IDX["v"]] = v0
    tr = rm.simulate(p, "collision", 0.0, num_steps=300, z0=z0)
    mu = 1 / (1 / 1.2 + 1 / p.arm_mass)
    assert tr.peak_force == pytest.approx(v0 * math.sqrt(mu * 10000.0), rel=0.01)
    assert cf.transient_peak(v0, 1.2, p.arm_mass, 10000.0) == pytest.approx(
        v0 * math.sqrt(mu * 1e4)
    )


def test_operational_mass_matches_finite_difference_jacobian_and_inverse_dynamics():
    from pydrake.multibody.tree import MultibodyForces

    from hrisafe.models.gen3 import HOME_Q, make_gen3_plant

    axis = ax.arm_axis((0.0, -1.0, 0.0))
    plant, gen3 = make_gen3_plant()
    ctx = plant.CreateDefaultContext()

    def p_WE(q):
        plant.SetPositions(ctx, q)
        return plant.CalcRelativeTransform(
            ctx, plant.world_frame(), gen3.end_effector_frame
        ).translation()

    h = 1e-6
    J = np.column_stack(
        [(p_WE(HOME_Q + h * e) - p_WE(HOME_Q - h * e)) / (2 * h) for e in np.eye(7)]
    )
    plant.SetPositions(ctx, HOME_Q)
    plant.SetVelocities(ctx, np.zeros(7))
    forces = MultibodyForces(plant)
    tau0 = plant.CalcInverseDynamics(ctx, np.zeros(7), forces)
    M = np.column_stack([plant.CalcInverseDynamics(ctx, e, forces) - tau0 for e in np.eye(7)])
    u = np.array([0.0, -1.0, 0.0])
    lam = 1.0 / (u @ J @ np.linalg.solve(M, J.T @ u))
    assert axis.mass == pytest.approx(lam, rel=1e-6)
    # Reflected rotor inertia makes the arm heavier than the bare link model.
    from hrisafe.models.gen3 import ActuatorModel

    assert ax.arm_axis(u, actuator=ActuatorModel.bare()).mass < axis.mass


def test_interaction_matrix_is_affine_in_body_stiffness():
    p = rm.LoopParams()
    A0, _ = lm.interaction_matrices(p, 0.0)
    A1, _ = lm.interaction_matrices(p, 1.0)
    A5k, _ = lm.interaction_matrices(p, 5000.0)
    np.testing.assert_allclose(A5k, A0 + 5000.0 * (A1 - A0), rtol=1e-12, atol=1e-12)
    # The filter block is the exact discretisation of M s^2 + B s + K: eigenvalues exp(s dt).
    roots = np.exp(np.roots([p.mass, p.damping, p.stiffness]) * p.dt)
    np.testing.assert_allclose(
        np.sort_complex(np.linalg.eigvals(A0[:2, :2])), np.sort_complex(roots), rtol=1e-12
    )


def test_stop_sees_the_ramp_one_over_g_late():
    # F_d = 0, stop at 20 N: the first-order lag F_hat += a (F - F_hat) follows a ramp exactly
    # 1/a samples late, a = g dt = 0.2 -> 5 ms; the stop latches one sample after F_hat > T.
    p = rm.LoopParams(stiffness=1500.0, disturbance=0.0, stop_threshold=20.0)
    tr = rm.simulate(p, "clamping", 0.05)
    f, f_hat = tr.force, -tr.column("f_hat")
    k_true = int(np.argmax(f > 20.0))
    k_hat = int(np.argmax(f_hat > 20.0))
    assert k_hat - k_true == pytest.approx(1.0 / (p.estimator_gain * p.dt), abs=1)
    k_stop = int(np.argmax(tr.column("stop") > 0.5))
    assert k_stop == k_hat + 1
    # After the hold the tool comes to rest and the force never grows past its peak again.
    assert abs(tr.column("v")[-1]) < 1e-6
    assert tr.force[-1] <= tr.peak_force


def test_bad_input_names_the_parameter():
    with pytest.raises(ParameterError, match="stiffness"):
        rm.LoopParams(stiffness=-1.0)
    with pytest.raises(UnknownNameError, match="thesis"):
        rm.LoopParams(law="nope")
    with pytest.raises(UnknownNameError, match="collision"):
        rm.simulate(rm.LoopParams(), "squash", 0.1)


def test_steady_arm_damping_is_the_least_dissipation_motion():
    from pydrake.multibody.tree import JacobianWrtVariable

    from hrisafe.models.gen3 import HOME_Q, make_gen3_plant

    plant, gen3 = make_gen3_plant()
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, HOME_Q)
    J6 = plant.CalcJacobianSpatialVelocity(
        ctx,
        JacobianWrtVariable.kV,
        gen3.end_effector_frame,
        np.zeros(3),
        plant.world_frame(),
        plant.world_frame(),
    )
    u = np.array([0.0, -1.0, 0.0])
    e = np.concatenate([np.zeros(3), u])
    d = np.array([1.0, 2.0, 0.5, 1.0, 3.0, 1.0, 0.2])  # [N m s/rad] unequal on purpose
    b = ax.steady_damping(J6, d, u)
    # Independent truth 1: the closed form with D invertible, [0; u]^T (J D^-1 J^T)^-1 [0; u].
    assert b == pytest.approx(e @ np.linalg.solve(J6 @ np.diag(1 / d) @ J6.T, e), rel=1e-9)
    # Independent truth 2: the dissipation qd^T D qd of the minimiser equals b (power balance:
    # the flange wrench times the unit speed), and no other feasible qd dissipates less:
    # qd = qd* + null-space directions only adds dissipation.
    qd_star = np.diag(1 / d) @ J6.T @ np.linalg.solve(J6 @ np.diag(1 / d) @ J6.T, e)
    assert qd_star @ np.diag(d) @ qd_star == pytest.approx(b, rel=1e-9)
    null = np.linalg.svd(J6)[2][-1]  # J6 null @ ~ 0
    for s in (-0.5, 0.3, 1.0):
        qd = qd_star + s * null
        assert qd @ np.diag(d) @ qd >= b - 1e-12
    # The default ActuatorModel (1 N m s/rad on every joint) gives what arm_axis reports.
    assert ax.arm_axis((0.0, -1.0, 0.0)).damping == pytest.approx(
        ax.steady_damping(J6, np.ones(7), u), rel=1e-9
    )
    assert ax.steady_damping(J6, np.zeros(7), u) == 0.0


def _free_run(law: str, disturbance: float = 0.0, speed: float = 0.25) -> rm.Trajectory:
    p = rm.LoopParams(law=law, disturbance=disturbance, speed=speed, stop_threshold=None)
    return rm.simulate(p, "free", num_steps=int((p.path_length / speed + 0.5) / p.dt))


def test_tracking_reference_is_the_path_bit_for_bit_through_its_speed_steps():
    # No force at all (F_d = 0, no body): the tracking law's offset stays exactly 0, so the
    # reference the PD tracks is p_d itself, through the 0 -> v step at the start and the
    # v -> 0 step at the goal. (Row k + 1 holds what tick k used.)
    tr = _free_run("tracking")
    assert np.abs(tr.column("f_hat")).max() == 0.0
    s_cmd, p_adm = tr.column("s_ref")[1:], tr.column("p_adm")[1:]
    assert s_cmd.max() == rm.PATH_LENGTH and s_cmd[0] == 0.0  # both steps are in the run
    np.testing.assert_array_equal(p_adm, s_cmd)
    # The thesis law on the same run lags by B v / K (25 x 0.25 / 150 = 42 mm): not the path.
    thesis = _free_run("thesis")
    assert np.abs(thesis.column("p_adm")[1:] - s_cmd).max() > 0.04


def test_reduced_filter_is_the_arms_filter():
    # The same (p_d, v_d, F_hat) the reduced model fed its filter, through the arm's
    # admittance law's matrices (the C++ LinearSystem's): the same reference at every tick.
    # A disturbance makes the force non-zero (the offset moves).
    for law in ("thesis", "tracking"):
        tr = _free_run(law, disturbance=2.0)
        p = rm.LoopParams(law=law, speed=0.25)  # _free_run's
        A, B, C, D = AdmittanceLaw(p.mass, p.damping, p.stiffness, law, p.dt).matrices()
        z = tr.states
        x = np.zeros(6)
        x[[1, 4]] = z[0, rm.IDX["filter_p"]], z[0, rm.IDX["filter_v"]]  # the axis: y
        t = tr.column("t")[:-1]  # the tick's own clock, as the model decides v_d
        v_d = np.where((t >= 0.0) & (p.speed * t < p.path_length), p.speed, 0.0)  # [m/s]
        reference = []
        for k in range(len(z) - 1):
            u = np.zeros(9)
            u[1], u[4], u[7] = z[k + 1, rm.IDX["s_ref"]], v_d[k], z[k, rm.IDX["f_hat"]]
            reference.append((C @ x + D @ u)[1])
            x = A @ x + B @ u
        np.testing.assert_allclose(z[1:, rm.IDX["p_adm"]], reference, rtol=0, atol=1e-12)


def test_tracking_law_prediction_follows_drake_through_the_speed_steps():
    # move_to_position with the tracking law at 0.25 m/s (K 150, B 25, M 2; no force in the
    # ideal world): Drake's tool lag along the line against the reduced model's (F_d = 0). The
    # arm's reference is the path itself, so the lag at the steps is the PD's and the arm's.
    # Measured: Drake's peak 5.81 mm; the reduced model's 4.81 mm (the a_d = 0 form on
    # (p_adm, v_adm) gave 17.15 mm, its filter lurching at each step); worst gap at the start
    # step 1.45 mm (was 11.58), rms gap over this run 1.06 mm (was 5.27).
    start = 0.2  # [s] the line starts
    cfg = load_scenario(
        "move_to_position",
        overrides=[
            "admittance.law=tracking",
            "trajectory.speed=0.25",
            f"trajectory.start_time={start}",
            "duration=2.2",
            "log_period=0.001",
        ],
    )
    run = run_scenario(cfg)
    t = cfg.trajectory
    line = np.asarray(t.goal) - np.asarray(t.start)
    u = line / np.linalg.norm(line)
    drake = (run.log["desired_position"] - run.log["actual_position"]) @ u  # [m]
    drake = drake[run.log["time"] >= start - 1e-9]
    p = rm.LoopParams(
        law="tracking", disturbance=0.0, speed=t.speed, path_length=float(np.linalg.norm(line))
    )
    tr = rm.simulate(p.replace(stop_threshold=None), "free", num_steps=len(drake) - 1)
    model = np.clip(p.speed * tr.time, 0.0, p.path_length) - tr.column("x")
    gap = np.abs(model - drake)
    at_start = tr.time < 0.5  # [s] the 0 -> v step and what follows it
    assert np.abs(model).max() == pytest.approx(np.abs(drake).max(), rel=0.2)
    assert gap[at_start].max() < 0.3 * np.abs(drake).max()
    assert np.sqrt(np.mean(gap**2)) < 0.2 * np.abs(drake).max()

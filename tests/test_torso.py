"""The robot with a torso: four motors, the CoM on the SLIP, the torso upright in the null space."""

import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import trapezoid

from biped_slip import build_biped, run, simulate_step
from biped_slip.control.laws import biped_control
from biped_slip.control.torso import TorsoTask
from biped_slip.errors import ParameterError
from biped_slip.running.gait import find_robot_gait
from biped_slip.sim.options import SimulationOptions
from biped_slip.template.slip import SlipParams, stance_accelerations
from biped_slip.verification.crosscheck import check_description, random_states
from biped_slip.verification.symbolic import SymbolicBiped, SymbolicParams

P = SlipParams()


@pytest.fixture(scope="module")
def torso():
    return build_biped("torso")


@pytest.fixture(scope="module")
def torso_gait(torso, default_gait):
    return find_robot_gait(torso, default_gait)


def test_the_torso_robot_is_a_description_with_four_motors(torso):
    assert torso.n == 5 and torso.coordinate_names == ("q1", "q2", "q3", "q4", "q5")
    assert torso.motor_names == ("stance_hip", "swing_hip", "stance_knee", "swing_knee")
    assert math.isclose(torso.total_mass, 80.0, rel_tol=1e-12)
    Kg = torso.gear_ratio
    expected = Kg * np.array([[-1, 0, 0, 0], [0, 0, 1, 0], [0, 1, 0, 0], [0, 0, 0, 1], [1, -1, 0, 0]])
    np.testing.assert_array_equal(torso.B_paper, expected)
    # the torso pitch is q5, the torso link's absolute angle
    np.testing.assert_array_equal(torso.T.T @ torso.torso_row, [0, 0, 0, 0, 1])
    q = np.array([0.4, -0.9, -0.3, -1.2, 0.2])
    pin.framesForwardKinematics(torso.model, torso.data, torso.to_pinocchio(q))
    R = torso.data.oMf[torso.model.getFrameId("torso")].rotation
    assert math.isclose(math.atan2(R[1, 0], R[0, 0]), 0.2, abs_tol=1e-14)
    assert torso.relabel(q).tolist() == [-0.3, -1.2, 0.4, -0.9, 0.2]  # the legs swap, the torso stays
    assert not build_biped("torso_nospring").springs.k.any() and torso.springs.k.all()
    assert build_biped("parallel").torso_row is None
    with pytest.raises(ParameterError, match="no torso"):
        build_biped("parallel").torso_pitch(np.zeros(4))


@pytest.mark.parametrize("variant", ["torso", "torso_nospring"])
def test_pinocchio_agrees_with_sympy_and_mujoco(variant):
    report = check_description(build_biped(variant))
    assert report["ok"], report["rows"]
    assert {r["reference"] for r in report["rows"]} == {"sympy", "mujoco"}
    assert max(r["max_relative_error"] for r in report["rows"]) <= 1e-9


def test_the_symbolic_model_would_see_a_wrong_torso(torso):
    # the check can fail: a torso CoM 5 cm lower in the sympy model moves D and C far past 1e-9
    wrong = SymbolicBiped("torso", SymbolicParams(torso_com=0.2, mh=10.0))
    right = SymbolicBiped.from_biped(torso)
    q, qd = random_states(torso, 1)[0]
    a, b = wrong.evaluate(q, qd), right.evaluate(q, qd)
    assert np.max(np.abs(a["D"] - b["D"])) > 1e-2 and np.max(np.abs(a["C"] - b["C"])) > 1.0


def test_the_law_meets_both_tasks_and_agrees_with_a_stacked_symbolic_solve(torso, rng):
    sym = SymbolicBiped.from_biped(torso)
    task = TorsoTask()
    for q_paper, qd_paper in random_states(torso, 20, seed=7):
        q_paper[:4] = [rng.uniform(0.4, 1.2), rng.uniform(-1.6, -0.5), rng.uniform(-0.6, 0.3), rng.uniform(-2, -0.5)]
        q, v = torso.to_pinocchio(q_paper, qd_paper)
        terms = biped_control(torso, q, v, P)
        qdd = pin.aba(torso.model, torso.data, q, v, torso.generalized_forces(q, terms.u))
        # the CoM's polar accelerations are the SLIP's
        p = terms.polar
        np.testing.assert_allclose(p.drift + p.jacobian @ qdd, terms.slip_acceleration, rtol=1e-8, atol=1e-8)
        np.testing.assert_allclose(
            terms.slip_acceleration, stance_accelerations(P, p.rho, p.gamma, *(p.jacobian @ v)), rtol=1e-12
        )
        # and the torso's acceleration is the PD's
        w = task.frequency
        want = -(w**2) * q_paper[4] - 2 * w * qd_paper[4]
        assert math.isclose(torso.torso_row @ qdd, want, rel_tol=1e-8, abs_tol=1e-8 * abs(want) + 1e-9)
        # the same u from one stacked least-norm solve on the sympy terms
        u_sym, _ = sym.sync_law(q_paper, qd_paper, P)
        np.testing.assert_allclose(terms.u, u_sym, rtol=1e-8, atol=1e-8 * np.max(np.abs(u_sym)))


def test_the_torso_error_decays_at_the_rate_asked(torso, torso_gait, default_gait):
    q0 = torso_gait.posture.copy()
    q0[4] += 0.03  # 1.7 degrees back at touchdown, at rest
    step = simulate_step(torso, default_gait, q0=q0, with_flight=False)
    t, pitch = step.arrays["t"], step.arrays["q"][:, 4]
    assert step.steps[0].stance_end == "takeoff"
    expected = TorsoTask().error_decay(0.03, 0.0, t)
    assert np.max(np.abs(pitch - expected)) < 1e-8
    assert abs(pitch[-1]) < 0.5 * 0.03  # and it did decay (to 46 % in the 45 ms stance at 40 rad/s)
    assert max(step.steps[0].sync_error_rho, step.steps[0].sync_error_gamma) < 1e-9


def test_synchronized_stance_keeps_H_G_and_the_motors_pay_for_the_energy(torso, default_gait):
    step = simulate_step(torso, default_gait, with_flight=False, options=SimulationOptions(max_step=1e-4))
    s, a = step.steps[0], step.arrays
    assert s.stance_end == "takeoff" and max(s.sync_error_rho, s.sync_error_gamma) <= 1e-9
    assert s.torso_pitch_peak_error <= math.radians(2)
    # the ground force passes through the CoM (the SLIP's leg force): H_G stays
    assert s.angular_momentum_change_in_stance <= 1e-7 * max(1.0, abs(s.angular_momentum_about_com))
    # the robot's energy (kinetic with rotors, gravity, springs) changes by the motors' work
    energy = [torso.energy(*torso.to_pinocchio(q, qd)) for q, qd in zip(a["q"], a["qd"])]
    work = trapezoid(a["power"].sum(axis=1), a["t"])
    assert abs(work) > 100.0
    assert abs(energy[-1] - energy[0] - work) <= 1e-4 * abs(work)


def test_the_periodic_gait_with_the_torso(torso_gait):
    assert torso_gait.residual <= 1e-8
    assert torso_gait.posture[4] == pytest.approx(0.0, abs=1e-12) and torso_gait.rates[4] == pytest.approx(0, abs=1e-9)


@pytest.mark.parametrize("variant", ["torso", "torso_nospring"])
def test_twenty_steps_with_the_torso_upright(variant, torso, torso_gait, default_gait):
    robot = torso if variant == "torso" else build_biped(variant)
    result = run(robot, default_gait, steps=20, robot_gait=torso_gait if variant == "torso" else None)
    assert result.end == "completed" and len(result.steps) == 20
    for s in result.steps:
        assert max(s.sync_error_rho, s.sync_error_gamma) <= 1e-8
        assert s.landing_foot_speed <= 1e-6 and s.impulse <= 1e-6
        lo, hi = s.torso_pitch_range
        assert -math.radians(5) <= lo <= hi <= math.radians(5)
        assert s.min_swing_clearance > 0
    assert max(s.torso_pitch_range[1] for s in result.steps) > math.radians(0.5)  # the torso does move in flight


def test_the_torso_task_is_a_parameter_of_the_robot(default_gait):
    leaning = build_biped("torso", torso=TorsoTask(pitch=0.1, frequency=60.0))
    step = simulate_step(leaning, default_gait, with_flight=False)
    s = step.steps[0]
    assert s.q0[4] == pytest.approx(0.1, abs=1e-12)  # the touchdown posture holds the task's pitch
    assert s.torso_pitch_peak_error <= 1e-9 and max(s.sync_error_rho, s.sync_error_gamma) <= 1e-9
    from biped_slip.running.inputs import build_robot, robot_inputs

    again = build_robot(robot_inputs(leaning))  # a run's inputs rebuild it
    assert again.options.torso_task == TorsoTask(pitch=0.1, frequency=60.0)
    with pytest.raises(ParameterError, match="no torso"):
        build_biped("parallel", torso=TorsoTask())
    with pytest.raises(ParameterError, match="frequency"):
        TorsoTask(frequency=-1.0)


def test_the_command_line_speaks_torso(tmp_path, capsys):
    import json

    from biped_slip.cli import main

    assert main(["simulate", "--variant", "torso", "--torso-pitch", "0.05", "--out", str(tmp_path), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["q0"][4] == pytest.approx(0.05) and d["torso_pitch_peak_error"] <= 1e-9
    assert main(["simulate", "--variant", "parallel", "--torso-pitch", "0.05", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "no torso" in err and "Traceback" not in err
    assert main(["model", "--variant", "torso", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert len(d["motors"]) == 4 and d["total_mass"] == pytest.approx(80.0) and d["torso"]["mass"] == 40.0

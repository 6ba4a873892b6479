"""Running many steps: flight control, impact-free touchdown, the leg swap, the periodic gait."""

import json
import math

import numpy as np
import pinocchio as pin
import pytest

from biped_slip.control.flight import flight_orientation
from biped_slip.control.plans import QuinticPlan
from biped_slip.model import build_biped
from biped_slip.sim.running import RunOptions, find_robot_gait, run, simulate_running_step, with_hip_mass_error
from biped_slip.sim.touchdown import landing_foot_state, relabel, touch_down


@pytest.fixture(scope="module")
def parallel():
    b = build_biped("parallel")
    return b, find_robot_gait(b)


def test_quintic_plan_meets_both_ends_and_the_bump_vanishes_there():
    start = (np.array([0.3, -1.0, 0.2]), np.array([2.0, -3.0, 1.0]), np.array([40.0, -10.0, 5.0]))
    end = (np.array([-0.5, 0.4, -1.9]), np.array([0.0, 1.0, -2.0]), np.array([-7.0, 3.0, 11.0]))
    for bump in ([0, 0, 0], [0.2, -0.4, 0.3]):
        p = QuinticPlan.between(0.13, start, end, bump=bump)
        for got, want in zip(p(0.0), start):
            np.testing.assert_allclose(got, want, atol=1e-10)
        for got, want in zip(p(0.13), end):
            np.testing.assert_allclose(got, want, atol=1e-8)
        # rates and accelerations are the derivatives (central differences)
        t, h = 0.061, 1e-6
        (s0, v0, _), (s1, v1, _), (_, vm, am) = p(t - h), p(t + h), p(t)
        np.testing.assert_allclose((s1 - s0) / (2 * h), vm, rtol=1e-7, atol=1e-7)
        np.testing.assert_allclose((v1 - v0) / (2 * h), am, rtol=1e-6, atol=1e-5)
    mid = (
        QuinticPlan.between(0.13, start, end, bump=[0, 0.5, 0])(0.065)[0]
        - QuinticPlan.between(0.13, start, end)(0.065)[0]
    )
    np.testing.assert_allclose(mid, [0, 0.5, 0], atol=1e-12)  # the bump's value at mid-flight


def test_leg_swap_relabels_and_switches_the_knee_stiffness(rng):
    q = rng.uniform(-1, 1, 4)
    np.testing.assert_array_equal(relabel(relabel(q)), q)
    b = build_biped("parallel")
    # the new stance thigh is the old swing thigh: B' - H = l1 d(q1') = C - H = l1 d(q3)
    old, new = b.joint_positions(q), b.joint_positions(relabel(q))
    np.testing.assert_allclose(new["H"] - new["B"], old["H"] - old["C"], atol=1e-12)
    np.testing.assert_allclose(new["H"] - new["A"], old["H"] - old["D"], atol=1e-12)
    # the energy the stiffness switch changes: K_st on the new stance knee q4, K_sw on q2 (free -pi/4)
    k_st, k_sw, f = 1000.0, 500.0, -math.pi / 4
    expect = 0.5 * (k_st - k_sw) * ((q[3] - f) ** 2 - (q[1] - f) ** 2)
    got = b.springs.energy(b.to_pinocchio(relabel(q))) - b.springs.energy(b.to_pinocchio(q))
    assert got == pytest.approx(expect, rel=1e-12)


def test_touchdown_impulse_stops_the_foot_and_balances_momentum(parallel, rng):
    b, g = parallel
    qf, vf = b.flight_to_pinocchio([0.0, 0.0], [0.0, 0.0], g.posture, g.rates)
    vbad = vf + rng.normal(scale=0.5, size=vf.size)
    td = touch_down(b, qf, vbad)
    assert td.landing_foot_speed > 1e-3 and td.kinetic_energy_lost > 0
    # after the impact the landing foot is at rest
    d = b.flight_model.createData()
    M = pin.crba(b.flight_model, d, qf)
    J = landing_foot_state(b, qf, vbad)[2]
    _, vD_after, _ = landing_foot_state(b, qf, np.linalg.solve(M, M @ vbad + J.T @ td.impulse))
    np.testing.assert_allclose(vD_after, 0.0, atol=1e-9)
    # the robot's linear momentum changes by the impulse (no other force acts in the instant)
    v_after = np.linalg.solve(M, M @ vbad + J.T @ td.impulse)
    h_before = pin.computeCentroidalMomentum(b.flight_model, d, qf, vbad).linear[:2]
    h_after = pin.computeCentroidalMomentum(b.flight_model, d, qf, v_after).linear[:2]
    np.testing.assert_allclose(h_after - h_before, td.impulse, atol=1e-9)
    # a landing foot at rest gets no impulse: the gait's touchdown state, seen from the other leg
    q, v = b.to_pinocchio(g.posture, g.rates)
    m, dm = b.model, b.model.createData()
    pin.computeJointJacobians(m, dm, q)
    pin.updateFramePlacements(m, dm)
    fid = b.frame_id("swing_foot")
    pos, vel = dm.oMf[fid].translation[:2], (pin.getFrameJacobian(m, dm, fid, pin.LOCAL_WORLD_ALIGNED)[:2] @ v)
    qf, vf = b.flight_to_pinocchio(pos, vel, relabel(g.posture), relabel(g.rates))
    td = touch_down(b, qf, vf)
    assert td.landing_foot_speed <= 1e-12 and np.all(td.impulse == 0.0)
    np.testing.assert_allclose(td.q, g.posture, atol=1e-12)
    np.testing.assert_allclose(td.qd, g.rates, atol=1e-12)


def test_periodic_gait_closes_the_cycle(parallel):
    b, g = parallel
    s = g.step
    assert g.residual <= 1e-8
    assert s["landing_foot_speed"] <= 1e-4 and s["impulse"] == 0.0
    assert s["min_swing_clearance"] >= 0.02 and s["min_trailing_foot_height"] >= -1e-3
    assert s["orientation_miss"] == pytest.approx(0.0, abs=1e-10)
    # H_G is the lever: about -11 kg m^2/s here, not the least-kinetic-energy value
    assert -12.0 < g.angular_momentum < -10.0
    # the swing knee must not hyperextend and the flight torques are like the stance's
    assert np.all(g.posture[[1, 3]] < 0)
    assert 40 < max(s["peak_torque_flight"]) < 100


def test_angular_momentum_is_conserved_in_stance_and_flight(parallel):
    b, g = parallel
    s = simulate_running_step(b, b, g.gait.params, g.gait.touchdown_angle, g.posture, g.rates, 0.0, 0.0, 0, g.posture)
    assert s.summary["angular_momentum_change_in_stance"] <= 1e-6 * abs(g.angular_momentum)
    # in flight: the CoM on a parabola
    fl = s.arrays["phase"] == 1
    t, com, comv = s.arrays["t"][fl], s.arrays["com"][fl], s.arrays["com_velocity"][fl]
    vx = comv[:, 0]
    assert np.ptp(vx) <= 1e-7  # ballistic: constant horizontal speed
    c = np.polyfit(t - t[0], com[:, 1], 2)
    assert c[0] == pytest.approx(-9.81 / 2, rel=1e-6)
    # the planner's quadrature of H_G conservation and the simulated flight agree on the orientation
    assert s.summary["orientation_miss"] == pytest.approx(0.0, abs=1e-10)


def test_orientation_quadrature_matches_the_simulated_flight(parallel):
    from biped_slip.control.flight import ShapeTracking, actuated_joints, angular_momentum_row
    from biped_slip.sim import simulate_robot_flight

    b, g = parallel
    qf, vf = b.flight_to_pinocchio([0.0, 0.0], [9.9, 0.6], g.posture, g.rates)
    s = actuated_joints(b)
    plan = QuinticPlan.between(
        0.12, (qf[s], vf[s], np.zeros(3)), (qf[s] + [0.2, -0.3, 0.1], np.zeros(3), np.zeros(3)), bump=[0.0, 0.1, -0.2]
    )
    H = float(angular_momentum_row(b, qf) @ vf)
    fl = simulate_robot_flight(
        b, qf, vf, np.array([0.0, 0.7, 10.0, 1.0]), g.gait.params, 0.33, t_end=0.12, law=ShapeTracking(b, plan)
    )
    theta_sim = fl.y[2, -1]
    assert flight_orientation(b, plan, qf[2], H) == pytest.approx(theta_sim, abs=1e-8)
    # H_G is conserved along the simulated flight (no external moment), whatever the motors do
    n = b.flight_model.nv
    Hs = [angular_momentum_row(b, y[:n]) @ y[n : 2 * n] for y in fl.y.T]
    assert np.ptp(Hs) <= 1e-7 * abs(H)


@pytest.mark.parametrize("variant", ["parallel", "nospring"])
def test_twenty_steps_synchronized_without_impacts(variant):
    b = build_biped(variant)
    r = run(b, steps=20)
    assert r.end == "completed" and r.steps_completed == 20
    for s in r.steps:
        assert s["sync_error"] <= 1e-6
        assert s["landing_foot_speed"] <= 1e-3 and s["impulse"] == 0.0
        assert s["min_swing_clearance"] >= 0.02 and s["min_trailing_foot_height"] >= -1e-3
        assert s["stance_end"] == "takeoff" and s["flight_end"] == "robot_touchdown"
    # every step lands where the SLIP does: step lengths equal, the feet advance
    lengths = [s["step_length"] for s in r.steps]
    assert np.ptp(lengths) <= 1e-6 and lengths[0] > 1.0


def test_perturbed_apex_returns_to_the_gait(parallel):
    b, g = parallel
    r = run(b, steps=20, perturb_apex=0.01, robot_gait=g)
    assert r.end == "completed"
    apex = [s["apex_height"] for s in r.steps]
    assert abs(apex[0] - g.step["apex_height"]) > 1e-3  # really perturbed
    assert abs(apex[-1] - g.step["apex_height"]) <= 1e-3
    assert max(s["impulse"] for s in r.steps) == 0.0  # the planner retargets each touchdown


def test_model_error_is_reported_not_hidden(parallel):
    b, g = parallel
    wrong = with_hip_mass_error(b, 0.05)
    assert wrong.total_mass == pytest.approx(b.total_mass + 2.5)
    assert b.total_mass == pytest.approx(80.0)  # the simulated robot is unchanged
    r = run(b, steps=3, model_error=0.05, robot_gait=g)
    assert r.steps_completed >= 1
    for s in r.steps:
        assert 1e-5 < s["sync_error"] < 2e-2  # a few mm: the controller tracks its own CoM estimate
        assert s["impulse"] > 0  # the landing foot no longer arrives at rest
    json.loads(json.dumps(r.summary(), allow_nan=False))


def test_run_rejects_bad_input():
    from biped_slip.errors import ParameterError

    b = build_biped("parallel")
    with pytest.raises(ParameterError, match="steps"):
        run(b, steps=0)
    with pytest.raises(ParameterError, match="series"):
        run(build_biped("series"), steps=1)
    with pytest.raises(ParameterError, match="orientation_coordinate"):
        RunOptions(orientation_coordinate=3)
    with pytest.raises(ParameterError, match="feedback_frequency"):
        RunOptions(feedback_frequency=-1.0)


def test_run_cli_writes_json_npz_figures_and_html(tmp_path, capsys):
    from biped_slip.cli import main

    out = tmp_path / "run"
    assert main(["run", "--steps", "2", "--out", str(out), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    for k in (
        "variant",
        "steps_requested",
        "steps_completed",
        "end",
        "periodic_residual",
        "angular_momentum_about_com",
        "steps",
        "trajectory",
    ):
        assert k in d
    assert d["steps_completed"] == 2 == len(d["steps"]) and d["end"] == "completed"
    z = np.load(d["trajectory"])
    for k in ("t", "com", "com_velocity", "phase", "step", "q", "qd", "u", "stance_foot", "slip_com"):
        assert k in z.files
    assert set(np.unique(z["phase"])) == {0, 1} and np.all(np.diff(z["t"]) >= 0)
    for name in ("run_com.png", "run_torques.png", "run_stride.png", "run_steps.png"):
        assert (out / name).stat().st_size > 10_000
    assert main(["show", "--run", str(out), "--html", str(tmp_path / "run.html")]) == 0
    html = (tmp_path / "run.html").read_text()
    assert html.startswith("<!DOCTYPE html>") or "<html" in html[:200]
    assert main(["run", "--steps", "0"]) == 2
    assert "--steps 0" in capsys.readouterr().err


def test_flight_going_on_after_the_slip_landed_does_not_fail(parallel):
    """A late landing foot makes the flight go on after the SLIP's touchdown: the SLIP part is then
    below its touchdown height, and there is nothing left to complete (it used to raise)."""
    from biped_slip.sim import simulate_robot_flight

    b, g = parallel
    qf, vf = b.flight_to_pinocchio([0.0, 0.0], [10.0, 0.5], g.posture, g.rates)
    slip_state = np.array([0.0, 0.5, 10.0, -1.0])  # below l0 cos(0.33) = 0.65 m, falling
    fl = simulate_robot_flight(b, qf, vf, slip_state, g.gait.params, 0.33, t_end=0.01)
    assert fl.end in ("planned_touchdown", "robot_touchdown")
    assert "slip_touchdown" not in [e.name for e in fl.events]


def test_foot_guidance_lets_a_wrong_model_run(parallel):
    """With a 5 % heavier hip in the controller's model, guiding the landing foot along its planned
    world path over the last 40 % of each flight lets the parallel robot run 20 steps (the shape
    plan alone: 13), with the feedback on; on the exact model the guidance changes next to nothing."""
    b, g = parallel
    guided = RunOptions(guide_foot_from=0.6)
    r = run(b, steps=20, model_error=0.05, robot_gait=g, options=guided)
    assert r.end == "completed" and r.steps_completed == 20
    assert max(s["sync_error"] for s in r.steps) < 1e-2  # bounded: the controller's CoM estimate is a few mm off
    exact = run(b, steps=2, robot_gait=g, options=guided)
    assert exact.end == "completed"
    assert max(s["landing_foot_speed"] for s in exact.steps) <= 1e-6 and max(s["impulse"] for s in exact.steps) == 0.0
    from biped_slip.errors import ParameterError

    with pytest.raises(ParameterError, match="guide_foot_from"):
        RunOptions(guide_foot_from=1.5)

"""Running many steps: flight control, impact-free touchdown, the leg swap, the periodic gait."""

import json
import math

import numpy as np
import pinocchio as pin
import pytest

from biped_slip.control.orientation import flight_orientation
from biped_slip.control.plans import QuinticPlan
from biped_slip.robot.model import build_biped
from biped_slip.robot.variations import with_hip_mass_error
from biped_slip.running import RunOptions, StepState, find_robot_gait, run, run_step
from biped_slip.running.gait import gait_plan, running_controller
from biped_slip.sim.touchdown import landing_foot_state, touch_down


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
    b = build_biped("parallel")
    np.testing.assert_array_equal(b.relabel(b.relabel(q)), q)
    np.testing.assert_array_equal(b.relabel(q), q[[2, 3, 0, 1]])  # (q1, q2, q3, q4) -> (q3, q4, q1, q2)
    # the new stance thigh is the old swing thigh: B' - H = l1 d(q1') = C - H = l1 d(q3)
    old, new = b.joint_positions(q), b.joint_positions(b.relabel(q))
    np.testing.assert_allclose(new["H"] - new["B"], old["H"] - old["C"], atol=1e-12)
    np.testing.assert_allclose(new["H"] - new["A"], old["H"] - old["D"], atol=1e-12)
    # the energy the stiffness switch changes: K_st on the new stance knee q4, K_sw on q2 (free -pi/4)
    k_st, k_sw, f = 1000.0, 500.0, -math.pi / 4
    expect = 0.5 * (k_st - k_sw) * ((q[3] - f) ** 2 - (q[1] - f) ** 2)
    got = b.springs.energy(b.to_pinocchio(b.relabel(q))) - b.springs.energy(b.to_pinocchio(q))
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
    qf, vf = b.flight_to_pinocchio(pos, vel, b.relabel(g.posture), b.relabel(g.rates))
    td = touch_down(b, qf, vf)
    assert td.landing_foot_speed <= 1e-12 and np.all(td.impulse == 0.0)
    np.testing.assert_allclose(td.q, g.posture, atol=1e-12)
    np.testing.assert_allclose(td.qd, g.rates, atol=1e-12)


def test_periodic_gait_closes_the_cycle(parallel):
    b, g = parallel
    s = g.step
    assert g.residual <= 1e-8 and s["completed"] and s["end"] == "touchdown"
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
    s = run_step(
        b,
        running_controller(b, g.gait, g.posture, gait_plan(b, g.gait, RunOptions())[0]),
        StepState(g.posture, g.rates),
    )
    assert s.summary.angular_momentum_change_in_stance <= 1e-6 * abs(g.angular_momentum)
    # in flight: the CoM on a parabola
    fl = s.samples["phase"] == 1
    t, com, comv = s.samples["t"][fl], s.samples["com"][fl], s.samples["com_velocity"][fl]
    vx = comv[:, 0]
    assert np.ptp(vx) <= 1e-7  # ballistic: constant horizontal speed
    c = np.polyfit(t - t[0], com[:, 1], 2)
    assert c[0] == pytest.approx(-9.81 / 2, rel=1e-6)
    # the planner's quadrature of H_G conservation and the simulated flight agree on the orientation
    assert s.summary.orientation_miss == pytest.approx(0.0, abs=1e-10)


def test_orientation_quadrature_matches_the_simulated_flight(parallel):
    from biped_slip.control.orientation import flight_angular_momentum
    from biped_slip.control.tracking import ShapeTracking
    from biped_slip.robot.dynamics import angular_momentum_row
    from biped_slip.sim import simulate_robot_flight

    b, g = parallel
    qf, vf = b.flight_to_pinocchio([0.0, 0.0], [9.9, 0.6], g.posture, g.rates)
    s = b.shape_joints
    plan = QuinticPlan.between(
        0.12, (qf[s], vf[s], np.zeros(3)), (qf[s] + [0.2, -0.3, 0.1], np.zeros(3), np.zeros(3)), bump=[0.0, 0.1, -0.2]
    )
    H = flight_angular_momentum(b, qf, vf)
    fl = simulate_robot_flight(
        b, qf, vf, np.array([0.0, 0.7, 10.0, 1.0]), g.gait.params, 0.33, t_end=0.12, law=ShapeTracking(b, plan)
    )
    theta_sim = fl.y[2, -1]
    assert flight_orientation(b, plan, qf[2], H) == pytest.approx(theta_sim, abs=1e-8)
    # H_G is conserved along the simulated flight (no external moment), whatever the motors do
    n = b.flight_model.nv
    d = b.flight_model.createData()
    Hs = [angular_momentum_row(b.flight_model, d, y[:n]) @ y[n : 2 * n] for y in fl.y.T]
    assert np.ptp(Hs) <= 1e-7 * abs(H)


@pytest.mark.parametrize("variant", ["parallel", "nospring"])
def test_twenty_steps_synchronized_without_impacts(variant):
    b = build_biped(variant)
    r = run(b, steps=20)
    assert r.end == "completed" and r.steps_completed == 20
    for s in r.steps:
        assert s.largest_sync_error <= 1e-6
        assert s.landing_foot_speed <= 1e-3 and s.impulse == 0.0
        assert s.min_swing_clearance >= 0.02 and s.min_trailing_foot_height >= -1e-3
        assert s.stance_end == "takeoff" and s.flight_end == "robot_touchdown"
    # every step lands where the SLIP does: step lengths equal, the feet advance
    lengths = [s.step_length for s in r.steps]
    assert np.ptp(lengths) <= 1e-6 and lengths[0] > 1.0


def test_perturbed_apex_returns_to_the_gait(parallel):
    b, g = parallel
    r = run(b, steps=20, perturb_apex=0.01, robot_gait=g)
    assert r.end == "completed"
    apex = [s.apex_height for s in r.steps]
    assert abs(apex[0] - g.step["apex_height"]) > 1e-3  # really perturbed
    assert abs(apex[-1] - g.step["apex_height"]) <= 1e-3
    assert max(s.impulse for s in r.steps) == 0.0  # the planner retargets each touchdown


def test_model_error_is_reported_not_hidden(parallel):
    b, g = parallel
    wrong = with_hip_mass_error(b, 0.05)
    assert wrong.total_mass == pytest.approx(b.total_mass + 2.5)
    assert b.total_mass == pytest.approx(80.0)  # the simulated robot is unchanged
    r = run(b, steps=3, model_error=0.05, robot_gait=g)
    assert r.steps_completed >= 1
    for s in r.completed_steps:
        assert 1e-5 < s.largest_sync_error < 2e-2  # a few mm: the controller tracks its own CoM estimate
        assert s.impulse > 0  # the landing foot no longer arrives at rest
    json.loads(json.dumps(r.summary(), allow_nan=False))


def test_run_rejects_bad_input():
    from biped_slip.errors import ParameterError

    b = build_biped("parallel")
    with pytest.raises(ParameterError, match="steps"):
        run(b, steps=0)
    with pytest.raises(ParameterError, match="series"):
        run(build_biped("series"), steps=1)
    with pytest.raises(ParameterError, match="no motor 'ankle'; the parallel robot's motors: hip, stance_knee"):
        run(b, steps=1, options=RunOptions(orientation_motor="ankle"))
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


def test_wrong_model_runs_twenty_steps_heavier_or_lighter(parallel):
    """A controller whose hip is 5 % off runs 20 steps either way with the defaults: believed
    heavier, its landing foot is below its predicted path and lands early with an impulse (which
    keeps H_G bounded); believed lighter, the foot is above its path and would land late (the next
    flight then fails), so it is guided along the path and lands softly."""
    b, g = parallel
    heavy = run(b, steps=20, model_error=0.05, robot_gait=g)
    assert heavy.end == "completed" and heavy.steps_completed == 20
    assert max(s.largest_sync_error for s in heavy.steps) < 1e-2  # bounded: the controller's CoM estimate is mm off
    assert all(s.foot_path_offset[1] < -1e-4 and not s.foot_guided for s in heavy.steps)
    assert min(s.impulse for s in heavy.steps) > 1.0
    light = run(b, steps=20, model_error=-0.05, robot_gait=g)
    assert light.end == "completed" and light.steps_completed == 20
    assert all(s.foot_path_offset[1] > 1e-4 and s.foot_guided for s in light.steps)
    assert max(s.landing_foot_speed for s in light.steps) < 0.5  # 0.36 m/s at most (1 to 2 m/s heavier)
    assert max(s.impulse for s in light.steps) < 0.25 * np.median([s.impulse for s in heavy.steps])
    unguided = run(b, steps=3, model_error=-0.05, robot_gait=g, options=RunOptions(guide_foot="never"))
    assert unguided.end != "completed"  # what the guidance is for
    # unguided, the first foot is still up at the planned touchdown: it is lowered (0.1 m/s) and
    # lands, late (45 ms here) and with the lowering speed, not hovering while the body falls
    first = unguided.steps[0]
    assert first.flight_end == "landing_foot_late" and first.flight_time > first.planned_flight_time
    assert first.landing_foot_speed < 0.2


def test_exact_model_is_not_guided(parallel):
    """On the exact model the measured foot is on its predicted path (to the prediction's error), so
    the default guidance never acts and the run is the shape plan's."""
    b, g = parallel
    late, never = (run(b, steps=2, robot_gait=g, options=RunOptions(guide_foot=m)) for m in ("late", "never"))
    assert late.end == never.end == "completed"
    for s, t in zip(late.steps, never.steps):
        assert s.foot_path_deviation < 1e-7 and not s.foot_guided
        assert t.foot_path_deviation is None
        assert s.landing_foot_speed <= 1e-6 and s.impulse == 0.0
        assert s.largest_sync_error == pytest.approx(t.largest_sync_error, abs=1e-9)
    always = run(b, steps=2, robot_gait=g, options=RunOptions(guide_foot="always"))
    assert always.end == "completed" and all(s.foot_guided for s in always.steps)
    # guided on an exact model, the foot follows the predicted path's spline: 8e-6 m/s at landing
    # (a sub-mN s impulse), against 6e-8 m/s on the shape plan, hence "late" rather than "always"
    assert max(s.landing_foot_speed for s in always.steps) <= 1e-4


def test_controller_plans_toward_its_own_com_estimate(parallel):
    """The touchdown posture a wrong-model controller aims at puts its own CoM estimate at
    (l0, alpha_td); the true model's posture would put it millimetres off."""
    from biped_slip.robot.com_polar import com_polar
    from biped_slip.running.planning import controller_touchdown_posture

    b, g = parallel
    wrong = with_hip_mass_error(b, 0.05)

    def polar(model_of, q):
        p = com_polar(model_of.model, model_of.model.createData(), *model_of.to_pinocchio(q, np.zeros(4)))
        return np.array([p.rho, p.gamma])

    target = controller_touchdown_posture(wrong, g.gait)
    l0, alpha = g.gait.params.leg_length, g.gait.touchdown_angle
    assert np.allclose(polar(wrong, target), [l0, alpha], atol=1e-9)
    assert np.allclose(polar(b, g.posture), [l0, alpha], atol=1e-9)
    assert np.max(np.abs(polar(wrong, g.posture) - [l0, alpha])) > 1e-3
    assert np.allclose(controller_touchdown_posture(b, g.gait), g.posture, atol=1e-8)


def test_anchored_foot_path_starts_at_the_measured_foot_and_ends_on_the_prediction(parallel, rng):
    """FootGuidedTracking.anchor: the target equals the foot's measured position, velocity and
    acceleration at the switch, and the predicted path from the planned touchdown on."""
    from scipy.interpolate import make_interp_spline

    from biped_slip.control.tracking import FootGuidedTracking

    b, g = parallel
    T = 0.12
    plan = QuinticPlan.between(T, (np.zeros(3), np.zeros(3), np.zeros(3)), (np.ones(3), np.zeros(3), np.zeros(3)))
    grid = np.linspace(0.05, T, 30)
    path = make_interp_spline(grid, np.c_[1.0 + 2.0 * grid, 0.3 * (T - grid) ** 2], k=5)
    law = FootGuidedTracking(b, plan, path, t_switch=0.05, t0=0.0)
    m = b.flight_model
    q = pin.neutral(m)
    q[:3] = (0.1, 0.8, 0.2)
    q[3:] = rng.uniform(-0.5, 0.5, m.nq - 3)
    v, a = rng.normal(size=m.nv), rng.normal(size=m.nv)
    law.anchor(q, v, a)
    p_meas, J, drift = law._foot_kinematics(q, v)
    p0, v0, a0 = law._target(0.05)
    assert np.allclose(p0, p_meas, atol=1e-12)
    assert np.allclose(v0, J @ v, atol=1e-12)
    assert np.allclose(a0, J @ a + drift, atol=1e-9)
    pT, vT, _ = law._target(T)
    assert np.allclose(pT, path(T), atol=1e-12) and np.allclose(vT, path.derivative(1)(T), atol=1e-12)
    late, v_late, _ = law._target(T + 0.01)  # a foot still up after the planned touchdown is lowered
    assert late[1] == pytest.approx(pT[1] - 0.01 * law.descent_speed)
    assert v_late[1] == pytest.approx(vT[1] - law.descent_speed)


def test_guidance_options_are_checked():
    from biped_slip.errors import ParameterError

    with pytest.raises(ParameterError, match="guide_foot_from"):
        RunOptions(guide_foot_from=1.5)
    with pytest.raises(ParameterError, match="guide_foot_from"):
        RunOptions(guide_foot_from=0.0)
    with pytest.raises(ParameterError, match="late, off_path, always, never"):
        RunOptions(guide_foot="sometimes")
    with pytest.raises(ParameterError, match="guide_foot_tolerance"):
        RunOptions(guide_foot_tolerance=float("nan"))

"""The series-elastic robot running: its link side planned, its motors realizing the spring torques."""

import json

import numpy as np
import pinocchio as pin
import pytest

from biped_slip.control.plans import QuinticPlan
from biped_slip.errors import ParameterError
from biped_slip.robot.model import build_biped
from biped_slip.running.series import (
    SeriesParts,
    end_jerk_and_snap,
    flight_shape_torque,
    predict_shape_torques,
)
from biped_slip.sim.touchdown import touch_down

K = 3000.0  # N m/rad, the ATRIAS-class reference stiffness
SPRINGS = ("hip_spring", "stance_knee_spring", "swing_knee_spring")


def _series(k=K):
    return build_biped("series", stiffness=dict.fromkeys(SPRINGS, k))


@pytest.fixture(scope="module")
def parts():
    return SeriesParts.of(_series())


@pytest.fixture(scope="module")
def series_run():
    from biped_slip.running import run

    return run(_series(), steps=3)


def _random_state(robot, rng, scale=0.3):
    """A random posture and rates (paper coordinates)."""
    return rng.normal(scale=scale, size=robot.n), rng.normal(size=robot.n)


def test_leg_swap_is_a_signed_permutation_that_keeps_equal_springs_energy(rng):
    robot = _series()
    S = robot.swap_matrix
    assert np.allclose(np.abs(S).sum(axis=0), 1) and np.allclose(np.abs(S).sum(axis=1), 1)
    assert np.allclose(S @ S, np.eye(robot.n))  # two swaps: the first stance's labels again
    for _ in range(5):
        q, _ = _random_state(robot, rng)
        before = robot.springs.energy(robot.to_pinocchio(q))
        after = robot.springs.energy(robot.to_pinocchio(robot.relabel(q)))
        assert after == pytest.approx(before, rel=1e-12, abs=1e-9)
    # the paper's springs (200 / 1000 / 500 N m/rad) cannot swap: the knees' differ
    paper = build_biped("series")
    q, _ = _random_state(paper, rng)
    assert paper.springs.energy(paper.to_pinocchio(paper.relabel(q))) != pytest.approx(
        paper.springs.energy(paper.to_pinocchio(q))
    )


def test_unequal_knee_springs_cannot_run(capsys, tmp_path):
    from biped_slip.cli import main
    from biped_slip.running import run

    with pytest.raises(ParameterError, match="swap at each touchdown"):
        run(build_biped("series"), steps=1)
    assert main(["run", "--variant", "series", "--steps", "1", "--out", str(tmp_path), "--no-figures"]) == 2
    err = capsys.readouterr().err
    assert "--series-stiffness" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert main(["run", "--variant", "parallel", "--series-stiffness", "3000", "--out", str(tmp_path)]) == 2
    assert "applies to springs in series" in capsys.readouterr().err


def test_link_robot_is_the_reduced_model(parts, rng):
    """The link side as a robot of its own (the no-spring robot without rotors) has the mass
    matrix and bias of the series model with its massless motor shafts locked."""
    side, links = parts.side, parts.links
    from biped_slip.control.series import LinkSide

    reduced = LinkSide.of(parts.robot)
    assert np.array_equal(side.spring_link_q, reduced.spring_link_q)
    dr, dl = reduced.model.createData(), links.model.createData()
    for _ in range(4):
        q = pin.neutral(links.model) + rng.normal(scale=0.4, size=links.model.nq)
        v = rng.normal(size=links.model.nv)
        assert np.allclose(pin.crba(reduced.model, dr, q), pin.crba(links.model, dl, q), atol=1e-12)
        assert np.allclose(
            pin.nonLinearEffects(reduced.model, dr, q, v), pin.nonLinearEffects(links.model, dl, q, v), atol=1e-10
        )
    assert np.allclose(reduced.B, side.B)


def test_touchdown_impulse_acts_on_the_links_alone(parts, rng):
    """Pinocchio's impulse dynamics on the whole series model leaves the motor shafts' rates as
    they were (the springs transmit no impulse), and the links take the link robot's impulse."""
    robot, links = parts.robot, parts.links
    fm = robot.flight_model
    for _ in range(3):
        qf = pin.neutral(fm)
        qf[:3] = [0.0, 0.9, -0.8]
        qf[3:] = rng.normal(scale=0.3, size=fm.nq - 3) + 0.4
        vf = rng.normal(scale=1.0, size=fm.nv)
        vf[1] -= 2.0  # coming down
        ql, vl = parts.flight_link_state(qf, vf)
        series_td, link_td = touch_down(robot, qf, vf, 0.0), touch_down(links, ql, vl, 0.0)
        assert series_td.landing_foot_speed > 0.1
        assert np.allclose(series_td.impulse, link_td.impulse, rtol=1e-10, atol=1e-10)
        assert series_td.kinetic_energy_lost == pytest.approx(link_td.kinetic_energy_lost, rel=1e-9)
        link_rates = parts.link_state(series_td.q, series_td.qd)[1]
        assert np.allclose(link_rates, link_td.qd, atol=1e-10)
        # the motors' rates: as before the impact, relabelled
        before = robot.flight_to_paper(qf, vf)[3]
        assert np.allclose(robot.relabel(before)[parts.motor_paper], series_td.qd[parts.motor_paper], atol=1e-12)


def test_plan_end_jerks_and_snaps_are_exact():
    rng = np.random.default_rng(3)
    m, T = 3, 0.13
    start = [rng.normal(size=m) for _ in range(3)]
    end = [rng.normal(size=m) for _ in range(3)]
    jerks, snaps = rng.normal(size=(2, m)) * 1e4, rng.normal(size=(2, m)) * 1e6
    plain = QuinticPlan.between(T, start, end, bump=rng.normal(size=m) * 0.1)
    for s in (None, snaps):
        p = QuinticPlan.between(T, start, end, plain.bump, jerks, 0.05, s).with_terms(rng.normal(size=(2, m)) * 0.01)
        h = 1e-5
        for t0, sign in ((0.0, 1.0), (T, -1.0)):
            tt = t0 + sign * h * np.arange(5)
            c = np.polyfit(tt - t0, p.at_many(tt)[2], 4)  # the acceleration's Taylor coefficients
            i = 0 if t0 == 0 else 1
            assert np.allclose(c[-2], jerks[i], rtol=1e-6)
            assert np.allclose(2 * c[-3], p.end_snaps()[i], rtol=1e-4)
            if s is not None:
                assert np.allclose(2 * c[-3], snaps[i], rtol=1e-4)
        ends = p.at_many(np.array([0.0, T]))
        for k in range(3):  # the end states stay the plan's
            assert np.allclose(ends[k][0], start[k]) and np.allclose(ends[k][1], end[k])
        # past the windows the plan is the plain one (with the same terms)
        mid = np.array([0.06, 0.07])
        q = p.with_jerks(None)
        assert np.allclose(p.at_many(mid)[0], q.at_many(mid)[0], atol=1e-14)
    # no jerks: the plan as it was, its jerks and snaps the polynomial's own
    assert plain.jerks is None and np.allclose(
        plain.end_jerks()[0], 6 * plain.coefficients[3] / T**3 + 384 * plain.bump / T**3
    )


def test_end_jerk_gives_the_torque_rate_it_was_asked(parts, rng):
    """A flight plan whose start jerk and snap come from :func:`end_jerk_and_snap` predicts, along
    its own H_G-conserving flow, spring torques with the asked rate and second derivative."""
    links = parts.links
    fm = links.flight_model
    s = links.shape_joints
    qf = pin.neutral(fm)
    qf[:3] = [0.0, 0.95, -0.78]
    qf[s] = [1.05, -0.08, -1.75]
    vf = np.zeros(fm.nv)
    vf[:3] = [10.0, 1.0, -2.0]
    vf[s] = [-40.0, 60.0, 30.0]
    a_s = np.array([-1200.0, 900.0, 400.0])
    rate, acc = np.array([8e4, -5e3, -4e3]), np.array([-2e6, 1e6, 5e5])
    jerk, snap = end_jerk_and_snap(links, qf, vf, a_s, rate, acc)
    T = 0.13
    end = (qf[s] + 0.5, np.zeros(3), np.zeros(3))
    plan = QuinticPlan.between(T, (qf[s], vf[s], a_s), end, None, np.array([jerk, jerk]), T / 2, np.array([snap, snap]))
    t, _, tau = predict_shape_torques(links, plan, qf, vf, samples=4001)
    tau0, _ = flight_shape_torque(links, qf, vf, a_s)
    assert np.allclose(tau[0], tau0, atol=1e-9)
    c = np.polyfit(t[:6], tau[:6], 4)
    assert np.allclose(c[-2], rate, rtol=2e-3, atol=50.0)
    assert np.allclose(2 * c[-3], acc, rtol=5e-2, atol=2e4)


def test_series_robot_runs_synchronized_and_lands_at_rest(series_run):
    r = series_run
    assert r.end == "completed" and len(r.steps) == 3
    for s in r.steps:
        d = s.to_dict()
        assert max(d["sync_error"].values()) < 1e-6
        assert d["landing_foot_speed"] < 1e-3
        for k in ("spring_deflection_peak", "spring_deflection_peak_flight"):  # [rad] stance, flight
            assert len(d[k]) == 3 and all(x > 0 for x in d[k])
        assert d["law"] == "dynamic-extension"
    assert r.robot_gait["periodic_residual"] < 1e-4


def test_series_motor_state_and_torque_are_continuous_across_the_switches(series_run, parts):
    """theta* is twice differentiable across take-off and touchdown, so the motor torque does not
    jump there: at a touchdown, once the leg swap's relabelling is undone (the knee motors trade
    names, the hip motor's sense turns)."""
    a = series_run.arrays
    u, phase = a["u"], a["phase"]
    mp = parts.motor_paper
    P = parts.robot.swap_matrix[np.ix_(mp, mp)]  # the motors' torques, old labels -> new
    switches = np.flatnonzero(np.diff(phase) != 0)
    assert switches.size >= 4
    scale = np.max(np.abs(u), axis=0)
    for i in switches:
        before = P @ u[i] if phase[i] == 1 else u[i]  # a touchdown: in the new stance's labels
        jump = np.abs(u[i + 1] - before)
        assert np.all(jump <= 1e-3 * scale), (a["t"][i], jump)
    # undone, the relabelling is no jump; kept, it is one (the test sees the swap)
    td = next(i for i in switches if phase[i] == 1)
    assert np.max(np.abs(u[td + 1] - u[td])) > 0.1 * np.max(scale)


def test_cli_run_series_reports_per_step_peaks(capsys, tmp_path):
    from biped_slip.cli import main

    code = main(
        ["run", "--variant", "series", "--series-stiffness", "3000", "--steps", "1", "--json", "--no-figures"]
        + ["--out", str(tmp_path)]
    )
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    assert d["steps_completed"] == 1 and d["law"] == "dynamic-extension"
    for s in d["steps"]:
        for k in ("spring_deflection_peak", "peak_torque", "sync_error", "impulse", "landing_foot_speed"):
            assert k in s
        assert len(s["peak_torque"]) == 3


def test_series_gait_step_map_has_the_slips_eigenvalue():
    """The link side's step map (finite differences of whole robot steps) keeps the SLIP's own
    stability: its eigenvalues are the template's (-0.4407 at 10 m/s, 0.33 rad: the synchronized
    stance makes the CoM the SLIP's), two at 1 (neutral: the energy level, as in the template, and
    one direction the map carries unchanged) and the rest near zero (the flight plan resets the
    shape)."""
    from biped_slip.running.gait import find_robot_gait
    from biped_slip.running.options import RunOptions
    from biped_slip.template.gait import find_periodic_gait

    gait = find_periodic_gait(10.0, touchdown_angle=0.33)
    robot_gait = find_robot_gait(_series(), gait, RunOptions(), with_stability=True)
    magnitudes = np.sort(np.abs(robot_gait.eigenvalues))[::-1]
    assert magnitudes[:2] == pytest.approx([1.0, 1.0], abs=1e-5)
    assert magnitudes[2] == pytest.approx(gait.to_dict()["max_abs_eigenvalue"], rel=1e-4)
    assert np.all(magnitudes[3:] < 1e-3)
    assert robot_gait.to_dict()["eigenvalue_magnitudes"]  # and the run's record carries them


def test_blind_step_down_lands_with_half_the_rigid_robots_impulse():
    """A blind 5 cm step down at 10 m/s: the series robot's links land alone (its motor shafts
    behind the springs), so its impulse is at most half the no-spring robot's, whose rotors are
    geared rigidly to the links (both land late, the foot moving at about the body's speed)."""
    from biped_slip.running import run
    from biped_slip.terrain.ground import parse_ground

    ground = parse_ground("3.0:-0.05")
    landed = []
    for robot in (_series(), build_biped("nospring")):
        r = run(robot, steps=2, ground=ground)  # the second step's flight lands on the lower ground
        assert r.end == "completed"
        d = r.steps[1].to_dict()
        assert d["flight_end"] == "landing_foot_late" and d["landing_foot_speed"] > 5.0
        landed.append(d["impulse"])
    series, rigid = landed
    assert rigid > 10.0  # a real impact, not the flat gait's
    assert series <= 0.5 * rigid


def test_series_motors_under_limits_keep_within_their_bounds(series_run):
    """With a motor that has less torque than the unbounded flight takes (a 100 N m stall
    torque, 2000 rad/s no-load, rotor side), every sampled motor torque is within the bounds at
    its rotor speed and the run reports the time at a bound."""
    from biped_slip.robot.actuators import bounds_at
    from biped_slip.robot.records import ActuatorLimits
    from biped_slip.running import run

    motor = ActuatorLimits(stall_torque=100.0, no_load_speed=2000.0)
    names = ("hip", "stance_knee", "swing_knee")
    robot = build_biped("series", stiffness=dict.fromkeys(SPRINGS, K), limits=dict.fromkeys(names, motor))
    r = run(robot, steps=1)
    a = r.arrays
    for u, w in zip(a["u"], a["rotor_speed"]):
        lo, hi = bounds_at(robot.motor_limits, w)
        assert np.all(u >= np.array(lo) - 1e-9) and np.all(u <= np.array(hi) + 1e-9)
    assert max(series_run.steps[0].to_dict()["peak_torque"]) > 150.0  # the bound does bind
    first = r.steps[0].to_dict()
    assert sum(first["saturated_time"]) > 0.0


def test_series_flight_plans_fit_the_motors_behind_the_springs():
    """At 7 m/s, 0.29 rad the unbounded flights take up to 149 N m (the spring torques' rates
    matched at both ends); under a 100 N m motor each flight plan is reshaped until the predicted
    motor torques (Ir Kg^2 theta*'' plus the spring torque, :func:`predict_motor_torques`) fit, and
    the robot runs synchronized and lands at rest."""
    from biped_slip.robot.actuators import bounds_at
    from biped_slip.robot.records import ActuatorLimits
    from biped_slip.running import run
    from biped_slip.template.gait import find_periodic_gait

    gait = find_periodic_gait(7.0, touchdown_angle=0.29)
    motor = ActuatorLimits(stall_torque=100.0, no_load_speed=2000.0)
    free = run(_series(), steps=1, gait=gait)
    assert max(free.steps[0].to_dict()["peak_torque_flight"]) > 140.0
    robot = build_biped(
        "series", stiffness=dict.fromkeys(SPRINGS, K), limits=dict.fromkeys(("hip", "stance_knee", "swing_knee"), motor)
    )
    r = run(robot, steps=2, gait=gait)
    assert r.end == "completed"
    for s in r.steps:
        d = s.to_dict()
        assert max(d["sync_error"].values()) < 1e-6 and d["landing_foot_speed"] < 1e-3
    a = r.arrays
    for u, w in zip(a["u"], a["rotor_speed"]):
        lo, hi = bounds_at(robot.motor_limits, w)
        assert np.all(u >= np.array(lo) - 1e-9) and np.all(u <= np.array(hi) + 1e-9)


def test_series_plan_keeps_its_fold_and_holds_late_landings(parts):
    """A series robot's plan flies its own swing fold on a rough world too (the rough fold's plans
    fit its motors worse), and a late landing holds: the reaching or lowered leg, realized through
    the springs, is refused in one line."""
    from biped_slip.running import run
    from biped_slip.running.options import RunOptions
    from biped_slip.running.plan import resolve_plan
    from biped_slip.template.gait import find_periodic_gait

    gait = find_periodic_gait(10.0, touchdown_angle=0.33)
    o = RunOptions()
    for rough in (False, True):
        plan, _ = resolve_plan(o, parts.links, gait, rough=rough, series=True)
        assert plan.swing_fold == o.series_swing_fold and plan.late_landing == "hold"
    rigid, _ = resolve_plan(RunOptions(swing="fold"), build_biped("nospring"), gait, rough=True)
    assert rigid.swing_fold == o.rough_swing_fold  # the rigid robots' rough fold is unchanged
    for late in ("reach", "lower"):
        with pytest.raises(ParameterError, match="holds its motors"):
            run(_series(), steps=1, options=RunOptions(late_landing=late))


def test_docs_series_robustness_table_is_the_committed_study():
    """docs/series.md's robustness table is docs/terrain/robustness_series_motor.json: each rung's
    outcome, impulse and peak torque as the study wrote them (rounded as the table prints), and
    every row ran within the motor."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    d = json.loads((root / "docs" / "terrain" / "robustness_series_motor.json").read_text())
    page = (root / "docs" / "series.md").read_text()
    table = {}
    for line in page.splitlines():
        m = re.match(r"\| ([\d.]+) (mm|cm) (down|up) \| (.+)$", line)
        if m:
            cells = [c.strip() for c in m.group(4).strip(" |").split("|")]
            height = float(m.group(1)) * (1e-3 if m.group(2) == "mm" else 1e-2) * (-1 if m.group(3) == "down" else 1)
            table[height] = cells
    assert len(table) == len(d["cases"]) // 2 == 8
    for r in d["cases"]:
        assert r["within_motor"] is True
        label = min(table, key=lambda h: abs(h - r["height"]))  # the table prints 1 mm for 1.035 mm
        assert label == pytest.approx(r["height"], rel=0.05)
        cells = table[label][3:] if r["known"] else table[label][:3]
        outcome, impulse, torque = cells
        assert (outcome == "yes") == r["survived"]
        if not r["survived"] and r["end"] != "completed":
            assert outcome == f"falls at step {r['steps']}"
        assert float(impulse) == pytest.approx(r["largest_impulse"], abs=0.051)
        assert float(torque) == pytest.approx(r["peak_torque"], abs=0.51)

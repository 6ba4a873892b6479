"""Off the flat (biped_slip.terrain): the ground, pushes, the SLIP's energy and H_G regulation, the
deadbeat touchdown angle, and runs on a step, blind and with the ground known."""

import json
import math
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from test_cli import run_catching

import biped_slip as bs
from biped_slip.errors import ParameterError
from biped_slip.running import run
from biped_slip.running.gait import find_robot_gait
from biped_slip.running.options import RunOptions
from biped_slip.running.plan import resolve_plan
from biped_slip.template.coordinates import polar_to_cartesian
from biped_slip.template.policy import TerrainPolicy, specific_energy, stance_energy_change
from biped_slip.template.slip import hysteresis_factor, simulate_slip_stance, touchdown_state
from biped_slip.terrain import FLAT, Ground, Push, parse_ground, parse_pushes, random_ground

#: The fold swing's own paths (on a rough world the default is the clearance swing, with the
#: hysteresis bound 0.5 and a long leg's rest length kept loaded: tests/test_swing.py).
FOLD = RunOptions(swing="fold")

#: Back on the gait (the issue's): apex within 1 cm, speed within 2 %, over the last 5 steps.
APEX, SPEED = 0.01, 0.02


def back_on_gait(result, gait, last=5):
    steps = [s for s in result.steps if s.completed][-last:]
    return len(steps) == last and all(
        abs(s.apex_height - gait.apex_height) <= APEX and abs(s.apex_speed - gait.vx) <= SPEED * gait.vx for s in steps
    )


# ---------------------------------------------------------------------------- the ground and pushes
def test_ground_profile_heights_and_round_trip():
    g = parse_ground("3.0:-0.21,5:0.07")
    assert g.height(2.999) == 0.0 and g.height(3.0) == -0.21 and g.height(4.0) == -0.21 and g.height(6) == 0.07
    assert np.array_equal(g.heights_at([0.0, 3.5, 9.0]), [0.0, -0.21, 0.07])
    assert Ground.from_dict(json.loads(json.dumps(g.to_dict()))) == g and not g.flat and FLAT.flat
    x, y = g.outline(0.0, 6.0)
    assert x.tolist() == [0.0, 3.0, 3.0, 5.0, 5.0, 6.0] and y.tolist() == [0.0, 0.0, -0.21, -0.21, 0.07, 0.07]


@pytest.mark.parametrize(
    "spec, words",
    [("3.0", "X1:H1"), ("a:1", "X1:H1"), ("3:0.1,2:0", "increase"), ("3:nan", "finite")],
)
def test_bad_ground_names_the_problem(spec, words):
    with pytest.raises(ParameterError, match=words):
        parse_ground(spec)


def test_random_ground_is_seeded_and_bounded():
    a, b = random_ground(0.05, 7, 1.74, 100.0), random_ground(0.05, 7, 1.74, 100.0)
    assert a == b and a != random_ground(0.05, 8, 1.74, 100.0)
    h = np.array(a.heights)
    assert np.all(np.abs(h) <= 0.05) and h.std() > 0.02 and np.allclose(np.diff(a.edges), 1.74)
    assert a.edges[-1] >= 100.0 - 1.74
    with pytest.raises(ParameterError, match="amplitude"):
        random_ground(-0.1, 0, 1.7, 10.0)


def test_pushes_parse_and_sort():
    assert parse_pushes(["1.0:40", "0.5:-10,2:3"]) == (Push(0.5, -10.0), Push(1.0, 40.0), Push(2.0, 3.0))
    with pytest.raises(ParameterError, match="T:IMPULSE"):
        parse_pushes(["1.0"])
    with pytest.raises(ParameterError, match="time"):
        Push(-1.0, 3.0)


# ---------------------------------------------------------------------------- the template
def test_hysteresis_energy_equals_the_work_of_the_extra_force(default_gait):
    """The hysteretic SLIP's energy change between touchdown and take-off equals, by an independent
    quadrature on its trajectory, the work of the force beyond the conservative spring's:
    -int (k (f(l_dot) - 1) (l - l0)) l_dot dt; zero hysteresis changes nothing."""
    g = default_gait
    x0 = np.array([g.params.leg_length, *g.section_state])
    assert abs(stance_energy_change(g.params, x0)) < 1e-8
    for eps in (0.2, -0.2):
        p = replace(g.params, hysteresis=eps)
        st = simulate_slip_stance(p, x0)
        l, ld = st.x[0], st.x[2]
        extra = np.array([hysteresis_factor(eps, p.hysteresis_speed, v) - 1.0 for v in ld])
        power = -p.stiffness / p.mass * extra * (l - p.leg_length) * ld
        # the energy change of a dense re-integration (the quadrature needs samples)
        dense = simulate_slip_stance(p, x0, replace(bs.defaults.GAIT_OPTIONS, max_step=1e-5))
        l, ld = dense.x[0], dense.x[2]
        extra = np.array([hysteresis_factor(eps, p.hysteresis_speed, v) - 1.0 for v in ld])
        power = -p.stiffness / p.mass * extra * (l - p.leg_length) * ld
        work = np.trapezoid(power, dense.t)
        change = stance_energy_change(p, x0)
        assert math.copysign(1.0, change) == math.copysign(1.0, eps)
        assert change == pytest.approx(work, rel=2e-3)
        squeeze = p.stiffness / p.mass * (p.leg_length - st.x[0].min()) ** 2
        assert change == pytest.approx(eps * squeeze, rel=0.15)  # the policy's first guess


def test_decaying_rest_length_removes_the_work_of_its_change(default_gait):
    """A leg that touched down 2 cm long, its rest length l0 + 0.02 exp(-t / 10 ms): the stance's
    energy change equals int F dr/dt dt (F = k (r - l) / m the leg's force per unit mass, r the
    rest length), by an independent quadrature; the take-off is at the rest length of its time,
    near l0. A leg 4 cm long, whose rest length shrinks faster (4 m/s) than the leg compresses
    (3.8 m/s), unloads at once: no stance (the robot flies on and plans on the ground it touched)."""
    from biped_slip.template.slip import rest_length_at

    g = default_gait
    p = replace(g.params, rest_excess=0.02, rest_decay_time=0.01)
    x0 = np.array([g.params.leg_length + 0.02, *g.section_state])
    dense = simulate_slip_stance(p, x0, replace(bs.defaults.GAIT_OPTIONS, max_step=1e-5))
    r = np.array([rest_length_at(p, t) for t in dense.t])
    force = p.stiffness / p.mass * (r - dense.x[0])
    work = np.trapezoid(force * -(r - p.leg_length) / p.rest_decay_time, dense.t)  # r_dot = -(r - l0) / tau
    assert stance_energy_change(p, x0) == pytest.approx(work, rel=2e-3) and work < 0
    assert dense.takeoff[0] == pytest.approx(rest_length_at(p, dense.duration), abs=1e-9)
    assert 0 < dense.takeoff[0] - g.params.leg_length < 0.02 * math.exp(-3)
    fast = replace(p, rest_excess=0.04)
    assert simulate_slip_stance(fast, np.array([g.params.leg_length + 0.04, *g.section_state])).duration == 0.0


def test_hip_torque_changes_the_robots_angular_momentum_by_its_impulse(default_gait):
    """A robot synchronized with a SLIP whose hip torque is A sin^2(pi t / T) changes H_G (Pinocchio's
    centroidal momentum) by -A T / 2 over the stance, the CoM still on that SLIP."""
    from biped_slip.running.controller import Controller
    from biped_slip.running.stance import simulate_stance
    from biped_slip.running.state import StepState

    biped = bs.build_biped("parallel")
    rg = find_robot_gait(biped, default_gait, RunOptions())

    class Fixed(TerrainPolicy):
        def stance_slip(self, slip, x0, angular_momentum=None):
            return replace(slip, hip_torque=300.0, hip_torque_time=0.04)

    policy = Fixed.for_gait(default_gait)
    plan, _ = resolve_plan(RunOptions(), biped, default_gait)
    c = Controller(biped, default_gait.params, 0.33, plan, target_posture=rg.posture, policy=policy)
    st = simulate_stance(biped, c, StepState(rg.posture, rg.rates))
    n, y0, y1 = biped.n, st.solution.y[:, 0], st.solution.y[:, -1]
    H = [
        pin.computeCentroidalMomentum(biped.model, biped.model.createData(), y[:n], y[n : 2 * n]).angular[2]
        for y in (y0, y1)
    ]
    assert st.took_off and H[1] - H[0] == pytest.approx(-300.0 * 0.04 / 2, rel=1e-5)
    assert st.quantities["sync_error_rho"] < 1e-8 and st.quantities["sync_error_gamma"] < 1e-8


@pytest.mark.parametrize("drop", [0.21, 0.1, 0.02])
def test_deadbeat_angle_returns_the_template_to_its_apex(default_gait, drop):
    """The SLIP falling ``drop`` [m] further than its gait's apex (the ground lower) lands at the
    deadbeat angle and its next apex is the gait's; the energy regulation takes out the extra."""
    g, p = default_gait, default_gait.params
    policy = TerrainPolicy.for_gait(g)
    com = [0.0, g.apex_height + drop, g.vx, 0.0]
    alpha = policy.touchdown_angle(p, com)
    h = p.leg_length * math.cos(alpha)
    x0 = touchdown_state(p, alpha, g.vx, -math.sqrt(2 * p.gravity * (com[1] - h)))
    slip = policy.stance_slip(p, x0)
    to = polar_to_cartesian(*simulate_slip_stance(slip, x0).takeoff)
    assert to[1] + max(to[3], 0) ** 2 / (2 * p.gravity) == pytest.approx(g.apex_height, abs=1e-6)
    gap = policy.target_energy(p) - specific_energy(p, x0)
    gained = stance_energy_change(slip, x0)
    if abs(slip.hysteresis) < policy.max_hysteresis:  # within the bound: all of it
        assert gained == pytest.approx(gap, abs=1e-8)
    else:  # at the bound: as much as it can, the right way
        assert gained * gap > 0 and abs(gained) < abs(gap)
    assert slip.hysteresis < 0  # more energy (a lower ground): the leg takes it out


def test_deadbeat_keeps_the_gait_on_the_gait_and_never_lands_at_the_reach_edge(default_gait):
    """On the gait, the deadbeat angle is the gait's; for a ground 3 cm higher the angles that can
    reach it start at arccos(apex / l0): no root is taken on that edge."""
    g, p = default_gait, default_gait.params
    policy = TerrainPolicy.for_gait(g)
    assert policy.touchdown_angle(p, [0.0, g.apex_height, g.vx, 0.0]) == pytest.approx(0.33, abs=1e-6)
    edge = math.acos((g.apex_height - 0.03) / p.leg_length)
    assert abs(policy.touchdown_angle(p, [0.0, g.apex_height - 0.03, g.vx, 0.0]) - edge) > 1e-3


# ---------------------------------------------------------------------------- the robot
@pytest.fixture(scope="module")
def parallel():
    return bs.build_biped("parallel")


def test_flat_world_runs_exactly_as_before(parallel, default_gait):
    """A flat ground and no pushes: no policy, the same run bit for bit."""
    a = run(parallel, default_gait, steps=2)
    b = run(parallel, default_gait, steps=2, ground=Ground((3.0,), (0.0,)), pushes=())
    assert a.end == b.end == "completed"
    for k in ("t", "q", "u", "com"):
        assert np.array_equal(a.arrays[k], b.arrays[k])
    assert a.steps[1].slip_hysteresis == 0.0 and a.steps[1].touchdown_angle == 0.33


def test_known_step_down_is_no_impact_and_back_on_the_gait(parallel, default_gait):
    """With the ground known, a 5 cm step down under the second flight lands at rest on the lower
    ground at the deadbeat angle, and the run is back on the gait."""
    r = run(parallel, default_gait, steps=9, ground=parse_ground("3.0:-0.05"), ground_known=True)
    assert r.end == "completed"
    assert all((s.impulse or 0.0) < 1e-6 for s in r.steps)
    assert r.steps[-1].ground_height == pytest.approx(-0.05, abs=1e-6)
    assert any(abs(s.touchdown_angle - 0.33) > 0.01 for s in r.steps)
    assert back_on_gait(r, default_gait)


def test_a_push_in_flight_changes_the_com_velocity_by_its_impulse_and_the_run_returns(parallel, default_gait):
    """In flight the hip push changes the CoM's horizontal velocity by impulse / mass and its
    vertical not at all (momentum balance); the run is back on the gait by its last 5 steps."""
    r = run(parallel, default_gait, steps=12, pushes=(Push(1.0, 20.0),))
    assert r.end == "completed" and back_on_gait(r, default_gait)
    felt = [s for s in r.steps if s.pushes_felt]
    assert len(felt) == 1 and felt[0].pushes_felt == (20.0,)
    t, v, phase = r.arrays["t"], r.arrays["com_velocity"], r.arrays["phase"]
    i = int(np.searchsorted(t, 1.0, side="right")) - 1  # the last sample before the push: at 1.0 s
    assert t[i] == pytest.approx(1.0, abs=1e-12) and phase[i] == phase[i + 1] == 1
    dv = v[i + 1] - v[i]
    g = default_gait.params.gravity
    assert dv[0] == pytest.approx(20.0 / parallel.total_mass, rel=1e-6)
    assert dv[1] == pytest.approx(-g * (t[i + 1] - t[i]), abs=1e-6)


def test_a_push_in_stance_splits_the_record_and_the_run_goes_on(parallel, default_gait):
    r = run(parallel, default_gait, steps=4, pushes=(Push(0.02, 5.0),))
    assert r.steps[0].end == "push" and r.steps[0].pushes_felt == (5.0,)
    assert r.steps[1].ground_height == r.steps[0].ground_height and r.end == "completed"
    assert len([s for s in r.steps if s.pushes_felt]) == 1


def test_blind_step_is_an_impact_whose_impulse_is_the_momentum_change(parallel, default_gait):
    """Blind, a 2 mm step down is a late contact: an impulse, kinetic energy lost, reported; the
    impulse equals the robot's momentum change at the contact (m dv_CoM)."""
    r = run(parallel, default_gait, steps=3, ground=parse_ground("3.0:-0.002"))
    s = r.steps[1]
    assert s.flight_end == "landing_foot_late" and s.impulse > 1.0 and s.kinetic_energy_lost > 0
    a = r.arrays
    i = np.flatnonzero(a["step"] == 2)[0]
    dv = a["com_velocity"][i] - a["com_velocity"][i - 1]
    assert parallel.total_mass * dv == pytest.approx(np.array(s.impulse_vector), abs=1e-6)


@pytest.mark.parametrize("variant", ["parallel", "nospring"])
def test_blind_5cm_step_down_is_survived(variant, default_gait):
    """Blind, a 5 cm step down (7 % of the leg) under the second flight: the reaching leg lands
    with an impact, the next stance's SLIP (stiffness, hysteresis, hip torque chosen at contact)
    takes the robot back to the gait's apex, H_G and energy; the landings after are at rest."""
    r = run(bs.build_biped(variant), default_gait, steps=10, ground=parse_ground("3.0:-0.05"), options=FOLD)
    assert r.end == "completed" and back_on_gait(r, default_gait)
    impacts = [s.index for s in r.steps if (s.impulse or 0.0) > 1e-6]
    assert impacts == [1]
    assert abs(r.steps[2].slip_hip_torque) > 100 and r.steps[2].apex_height == pytest.approx(0.6733, abs=1e-4)
    assert r.steps[3].angular_momentum_about_com == pytest.approx(r.steps[0].angular_momentum_about_com, abs=1e-3)


@pytest.mark.parametrize("variant", ["parallel", "nospring"])
def test_blind_21cm_step_down_is_survived(variant, default_gait):
    """Blind, a 21 cm step down (30 % of the leg) at 3.0 m, the issue's must-show: the impact stance
    leaves the swing leg far behind, and the next flight's plan deepens its swing fold until the
    orientation closes (at -0.8 rad it missed by 0.12 rad, landed 21 ms early at 6.5 m/s and fell);
    20 steps, the last 5 back on the gait; every other flight keeps the rough world's fold."""
    r = run(bs.build_biped(variant), default_gait, steps=20, ground=parse_ground("3.0:-0.21"), options=FOLD)
    assert r.end == "completed" and back_on_gait(r, default_gait)
    fold = RunOptions().rough_swing_fold
    deeper = [s.index for s in r.steps if s.swing_fold < fold - 1e-9]
    assert deeper == [2] and r.steps[2].swing_fold >= RunOptions().rough_fold_limit
    assert all(abs(s.orientation_miss) <= 1e-9 for s in r.steps)
    assert all(s.swing_fold == pytest.approx(fold, abs=1e-12) for s in r.steps if s.index != 2)


def test_fold_ladder():
    from biped_slip.running.planning import fold_ladder

    assert fold_ladder(-0.8, None) == [-0.8]
    assert fold_ladder(-0.8, -0.8) == [-0.8] and fold_ladder(-0.8, 0.0) == [-0.8]
    assert fold_ladder(-0.8, -1.5) == [-0.8, -1.0, -1.2, -1.4]
    assert fold_ladder(-0.8, -2.0)[-1] == -2.0
    with pytest.raises(ParameterError, match="fold_limit"):
        RunOptions(fold_limit=-4.0)


def test_blind_1cm_step_up_is_survived(parallel, default_gait):
    """Blind, a 1 cm step up: the foot meets the higher ground early, still descending, the leg
    long; its SLIP starts unloaded at that length with a rest length that shrinks faster than the
    leg, so the leg unloads at once, the robot flies on and lands at rest on the ground it touched;
    the speed the impact cost comes back (energy regulation) and the run is back on the gait."""
    r = run(parallel, default_gait, steps=14, ground=parse_ground("3.0:0.01"), options=FOLD)
    assert r.end == "completed" and back_on_gait(r, default_gait)
    # a blind contact is found with the foot contact_tolerance (1 um) into the ground
    early = 0.01 - RunOptions().contact_tolerance
    assert r.steps[1].impulse > 1.0 and r.steps[2].ground_height == pytest.approx(early, abs=1e-9)
    assert r.steps[2].stance_time < 1e-9 and r.steps[2].slip_rest_length > 0.69 + 0.01
    assert r.steps[2].impulse < 0.01 and r.steps[3].stance_time > 0.04


def test_a_step_up_met_by_its_face_is_a_trip(parallel, default_gait):
    """A 30 cm step (a wall for the swinging foot): the contact is on its face, a trip."""
    r = run(parallel, default_gait, steps=3, ground=parse_ground("3.0:0.3"))
    assert r.end == "landing_foot_tripped" and r.steps[-1].end == "landing_foot_tripped"


def test_known_5cm_step_up_lands_steep_and_returns(parallel, default_gait):
    """The ground known, a 5 cm step up: the deadbeat angle for the higher ground is 0.5 rad (the
    gait's 0.33 cannot reach it), the landing at rest, and the run back on the gait."""
    r = run(parallel, default_gait, steps=9, ground=parse_ground("3.0:0.05"), ground_known=True)
    assert r.end == "completed" and back_on_gait(r, default_gait)
    assert max(s.touchdown_angle for s in r.steps) > 0.45 and all((s.impulse or 0.0) < 1e-6 for s in r.steps)


# ---------------------------------------------------------------------------- the command line
def test_run_cli_on_a_random_ground(capsys, tmp_path):
    code, out, _ = run_catching(
        capsys,
        [
            "run",
            "--steps",
            "2",
            "--ground-random",
            "0.001",
            "--seed",
            "3",
            "--no-figures",
            "--json",
            "--out",
            str(tmp_path),
        ],
    )
    d = json.loads(out)
    assert code in (0, 1) and len(d["ground"]["heights"]) > 2 and d["pushes"] == []
    assert {"ground_height", "apex_speed", "touchdown_angle", "impulse"} <= set(d["steps"][0])
    saved = json.loads((tmp_path / "run.json").read_text())
    assert saved["inputs"]["ground"] == d["ground"]


@pytest.mark.parametrize(
    "args, words",
    [
        (["--ground", "3:x"], "--ground"),
        (["--push", "1"], "--push"),
        (["--push", "1:3", "--control-rate", "1000"], "sampled"),
    ],
)
def test_run_cli_bad_world_is_one_line(capsys, tmp_path, args, words):
    code, out, err = run_catching(capsys, ["run", "--steps", "1", "--no-figures", "--out", str(tmp_path), *args])
    assert code == 2 and words in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_robustness_study_under_a_motor(tmp_path):
    """The study under a motor: every run's robot gets its limits, the result records them, and a
    motor far too weak for the gait (5 N m against the 80 N m the stance needs) leaves no gait to
    be robust about (the flat run fails, every largest step is None)."""
    from biped_slip.robot.records import ActuatorLimits
    from biped_slip.studies.robustness import robustness_study

    weak = ActuatorLimits(peak_torque=5.0)
    d = robustness_study(
        speeds=(10.0,), variants=("parallel",), rungs=(0.0015,), steps_after=5, workers=1, edges=(1.7,), motor=weak
    )
    assert d["motor"]["peak_torque"] == 5.0 and d["motor"]["stall_torque"] is None
    assert not d["flat"][0]["survived"] and d["cases"] == []  # no gait: its rungs are not run
    assert len(d["largest"]) == 4 and all(r["largest"] is None and r["share_of_leg"] is None for r in d["largest"])
    from biped_slip import plots

    fig = plots.robustness_study(d)
    assert "peak 5 N m" in fig._suptitle.get_text()


def test_robustness_study_shrunk(tmp_path):
    """The study's machinery on one rung each way: a 1 mm step, blind and known, both ways."""
    from biped_slip.studies.robustness import robustness_study

    d = robustness_study(
        speeds=(10.0,), variants=("parallel",), rungs=(0.0015,), steps_after=5, workers=1, edges=(1.7,)
    )
    assert len(d["cases"]) == 4 and len(d["largest"]) == 4 and d["flat"][0]["survived"]
    known_down = next(r for r in d["largest"] if r["ground"] == "known" and r["direction"] == "down")
    assert known_down["largest"] == pytest.approx(0.0015 * 0.69)
    # every row says whether it ran within a motor and the torque it took
    assert all(r["within_motor"] is False and r["peak_torque"] > 10.0 for r in d["cases"])
    # the gait's apex clearance above its touchdown height: 2.1 cm at 10 m/s, 0.33 rad
    assert d["apex_clearance"][10.0] == pytest.approx(0.021, abs=1e-3)
    from biped_slip import plots

    fig = plots.robustness_study(d)
    fig.savefig(tmp_path / "robustness.png")


def test_the_terrain_studies_take_the_series_robot():
    """The series robot in the terrain studies: every spring at the study stiffness (its paper
    springs cannot swap legs), the study's motor on its motors; an unknown robot is refused."""
    from biped_slip import defaults
    from biped_slip.errors import ParameterError
    from biped_slip.robot.records import ActuatorLimits
    from biped_slip.studies.robots import study_robot
    from biped_slip.studies.robustness import apex_clearance, robustness_study

    motor = ActuatorLimits(stall_torque=100.0, no_load_speed=2000.0)
    robot = study_robot("series", motor)
    assert robot.is_series and np.all(robot.springs.k == defaults.SERIES_STUDY_STIFFNESS)
    assert all(lim.stall_torque == 100.0 for lim in robot.motor_limits)
    with pytest.raises(ParameterError, match="terrain studies take"):
        study_robot("torso")
    with pytest.raises(ParameterError, match="variants 'bogus'"):
        robustness_study(speeds=(10.0,), variants=("bogus",))
    # the clearance: 2.4 cm at the 7 m/s, 0.29 rad gait (the template measurement)
    assert apex_clearance(7.0, 0.29) == pytest.approx(0.024, abs=1e-3)


@pytest.mark.parametrize(
    "argv, says",
    [
        (["robustness", "--variants", "bogus"], "from parallel, nospring, series"),
        (["gear-ratio", "--variants", "series"], "no robots to choose"),
        (["random-ground", "--variants", "torso", "--small"], "from parallel, nospring, series"),
    ],
)
def test_study_variants_bad_input_is_one_line(argv, says, capsys, tmp_path):
    from biped_slip.cli import main

    assert main(["study", *argv, "--out", str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert says in err and "Traceback" not in err and len(err.strip().splitlines()) == 1

"""The clearance swing (biped_slip.running.swing): where a higher ground meets the landing foot,
that a shape keeps every flight's end states, and the blind steps it lets both robots survive."""

import json

import numpy as np
import pytest
from test_cli import run_catching
from test_terrain import back_on_gait

import biped_slip as bs
from biped_slip.control.plans import QuinticPlan
from biped_slip.errors import ParameterError
from biped_slip.running import run
from biped_slip.running.options import RunOptions
from biped_slip.running.swing import MEET_HEIGHTS, SPEED_FROM, SwingShape, meetings
from biped_slip.terrain import parse_ground, parse_pushes

#: The fold swing, the default on flat ground (and in MuJoCo), flown on a rough world to compare.
FOLD = RunOptions(swing="fold")


def flew_clearance(r) -> bool:
    """The run took the clearance swing with the energy bound and rest decay that go with it,
    its shape the stored one."""
    o = r.inputs["plan"]
    return (
        o["swing"] == "clearance"
        and o["max_hysteresis"] == 0.5
        and o["rest_decay_margin"] == 1.5
        and r.extra["swing"]["stored"]
    )


def test_meetings_on_a_straight_descent():
    """A foot coming down a straight line (2, -0.1) m/s onto its landing point (2, 0): a ground h
    higher meets it 20 h before the landing point, at the line's speed."""
    t = np.linspace(0.0, 1.0, 1001)
    landing = np.c_[2.0 * t, 0.1 * (1.0 - t)]
    index, speeds, distances = meetings(t, landing, heights=(0.02, 0.05))
    assert np.allclose(t[index], [0.8, 0.5], atol=1.5e-3)
    assert np.allclose(speeds, np.hypot(2.0, 0.1), rtol=1e-9)
    assert np.allclose(distances, [0.4, 1.0], atol=3e-3)


def test_a_swing_shape_keeps_the_end_states():
    """Every flight keeps its take-off and touchdown states (angles, rates, accelerations) under
    a swing shape, and the orientation coordinate's bump stays the closure's."""
    rng = np.random.default_rng(3)
    start, end = (rng.normal(size=3) for _ in range(3)), (rng.normal(size=3) for _ in range(3))
    plan = QuinticPlan.between(0.13, tuple(start), tuple(end), bump=np.array([0.0, 0.2, -0.3]))
    shape = SwingShape(rng.normal(size=3), rng.normal(size=(2, 3)), (), (), (), 0.0, 0.0, 0)
    shaped = shape.apply(plan, orientation_coordinate=1)
    # at touchdown tau = t / T rounds: 9e-12 rad/s and 1.7e-10 rad/s^2 here, 4e-14 of the terms'
    # acceleration scale (64 / T^2 = 3.8e3 rad/s^2 per rad)
    for t in (0.0, plan.duration):
        for a, b in zip(shaped(t), plan(t)):
            assert np.allclose(a, b, rtol=0, atol=1e-9)
    assert shaped.bump[1] == plan.bump[1] and not np.allclose(shaped(0.06)[0], plan(0.06)[0])


@pytest.mark.parametrize("variant", ["parallel", "nospring"])
def test_the_clearance_swing_runs_the_gait_on_flat_ground(variant, default_gait):
    """On flat ground the shaped flights land where and when the plain ones do, at rest: the run
    is the gait. The stored shape's claims: a ground 3 to 9 cm higher would meet the foot at a
    quarter of the plain swing's largest or less, for at most 3 times its peak flight torque."""
    r = run(bs.build_biped(variant), default_gait, steps=3, options=RunOptions(swing="clearance"))
    assert r.end == "completed" and all(s.swing_shaped for s in r.steps)
    for s in r.steps:
        assert s.apex_height == pytest.approx(default_gait.apex_height, abs=1e-6)
        assert s.apex_speed == pytest.approx(default_gait.vx, abs=1e-6) and s.impulse < 1e-6
    swing = r.extra["swing"]
    assert swing["stored"]  # the package's shape, not one searched for minutes
    scored = np.array(swing["meet_heights"]) >= SPEED_FROM - 1e-12
    shaped, plain = np.array(swing["meet_speeds"])[scored], np.array(swing["plain_meet_speeds"])[scored]
    assert np.all(shaped < 0.25 * plain.max()) and np.all(shaped < 6.0) and plain.max() > 15.0
    assert swing["peak_torque"] <= RunOptions().swing_torque_factor * swing["plain_peak_torque"] * (1 + 1e-9)
    assert len(swing["meet_heights"]) == len(MEET_HEIGHTS)


def test_a_run_without_a_stored_shape_finds_its_own(default_gait, monkeypatch):
    """A torque factor no stored shape has: the run finds its shape on its first flight (a short
    search here). The search starts from the plain swing, so its best is no worse; it keeps within
    the torque factor, and the shaped run is still the gait on flat ground."""
    import biped_slip.running.swing as swing

    monkeypatch.setattr(swing, "MAX_ITERATIONS", 12)
    options = RunOptions(swing="clearance", swing_torque_factor=2.0)
    r = run(bs.build_biped("parallel"), default_gait, steps=2, options=options)
    found = r.extra["swing"]
    assert not found["stored"]
    scored = np.array(found["meet_heights"]) >= SPEED_FROM - 1e-12
    assert 12 < found["evaluations"] <= 9 + 12 * 11  # the simplex, then at most n + 2 per iteration
    assert max(np.array(found["meet_speeds"])[scored]) <= max(np.array(found["plain_meet_speeds"])[scored])
    assert found["peak_torque"] <= 2.0 * found["plain_peak_torque"] * (1 + 1e-9)
    assert r.end == "completed" and all(s.swing_shaped for s in r.steps)
    assert all(s.apex_height == pytest.approx(default_gait.apex_height, abs=1e-6) for s in r.steps)


@pytest.mark.parametrize("variant", ["parallel", "nospring"])
def test_blind_7cm_step_up_with_the_clearance_swing(variant, default_gait):
    """The issue's blind 7 cm step up (10 % of the leg) at 3.0 m: with the fold swing the foot
    meets the step's top at 19 m/s or more and the run falls within 4 steps; under the defaults
    (the clearance swing on a rough world) it meets it at under 6 m/s, and the run is back on the
    gait by its last 5 steps."""
    ground = parse_ground("3.0:0.07")
    folded = run(bs.build_biped(variant), default_gait, steps=4, ground=ground, options=FOLD)
    assert folded.end != "completed" and folded.steps[1].landing_foot_speed > 15.0
    r = run(bs.build_biped(variant), default_gait, steps=20, ground=ground)
    assert flew_clearance(r) and r.end == "completed" and back_on_gait(r, default_gait)
    assert r.steps[2].ground_height == pytest.approx(0.07, abs=1e-5) and r.steps[1].landing_foot_speed < 6.0


def test_a_nearly_closed_shaped_plan_carries_the_bounce(default_gait):
    """A blind 6.9 cm step up at 1.7 strides (the robustness ladder's 10 % rung): the long leg's
    stance throws the no-spring robot into a 0.54 s flight whose orientation no fold closes; the
    shaped plan that misses by 2.4 mrad is flown (the plain one landed at 5.3 m/s and fell), and the
    run is back on the gait."""
    from biped_slip.running.planning import SHAPED_NEARLY_CLOSED
    from biped_slip.terrain.ground import Ground

    ground = Ground((1.7 * default_gait.stride_length,), (0.069,))
    r = run(bs.build_biped("nospring"), default_gait, steps=23, ground=ground)
    assert r.end == "completed" and back_on_gait(r, default_gait)
    missed = [s for s in r.steps if abs(s.orientation_miss) > 1e-9]
    assert len(missed) == 1 and missed[0].swing_shaped and abs(missed[0].orientation_miss) <= SHAPED_NEARLY_CLOSED
    assert missed[0].flight_time > 0.4


@pytest.mark.parametrize("variant", ["parallel", "nospring"])
@pytest.mark.parametrize("world", ["3.0:-0.21", "3.0:0.05", "push:1.0:40", "push:1.0:-40"])
def test_the_clearance_swing_keeps_the_other_blind_worlds(variant, world, default_gait):
    """The other must-shows under the defaults, the clearance swing: the 21 cm step down, a 5 cm
    step up and the +-40 N s pushes (a flight planned anew after a push keeps the shape where its
    trailing foot stays above the ground, not above the height it was pushed at)."""
    ground, pushes = parse_ground("100:0.0"), ()
    if world.startswith("push"):
        pushes = parse_pushes([world[5:]])
    else:
        ground = parse_ground(world)
    r = run(bs.build_biped(variant), default_gait, steps=20, ground=ground, pushes=pushes)
    assert flew_clearance(r) and r.end == "completed" and back_on_gait(r, default_gait)


@pytest.mark.parametrize(
    "field, value, words",
    [
        ("swing", "high", "swing = 'high'"),
        ("swing_torque_factor", 0.5, "swing_torque_factor"),
        ("swing_clearance", 0.0, "swing_clearance"),
        ("rest_decay_margin", -1.0, "rest_decay_margin"),
    ],
)
def test_bad_swing_options_name_the_problem(field, value, words):
    with pytest.raises(ParameterError, match=words):
        RunOptions(**{field: value})


def test_cli_blind_7cm_step_up_under_the_defaults(tmp_path, capsys):
    """The issue's must-show as it is typed: ``run --steps 20 --ground 3.0:0.07 --json``."""
    code, out, err = run_catching(
        capsys,
        [
            "run",
            "--steps",
            "20",
            "--ground",
            "3.0:0.07",
            "--no-figures",
            "--json",
            "--out",
            str(tmp_path),
        ],
    )
    assert code == 0, err
    data = json.loads(out)
    assert data["end"] == "completed" and data["steps_completed"] == 20
    assert all(s["swing_shaped"] for s in data["steps"][:2])
    saved = json.loads((tmp_path / "run.json").read_text())
    assert saved["inputs"]["options"]["swing"] == "auto" and saved["inputs"]["plan"]["swing"] == "clearance"
    assert "meet_speeds" in saved["swing"]
    assert all(abs(s["apex_height"] - 0.6733) <= 0.01 and abs(s["apex_speed"] - 10) <= 0.2 for s in data["steps"][-5:])


@pytest.mark.parametrize(
    "variant, rough, swing, hysteresis, margin",
    [
        ("parallel", False, "fold", 0.3, 0.0),  # flat ground: the fold, its runs as they were
        ("parallel", True, "clearance", 0.5, 1.5),  # the 10 m/s gait's stored shape is a default one
        ("torso", True, "fold", 0.3, 0.0),  # no stored shape: no minutes-long search by default
    ],
)
def test_the_auto_swing_resolves_per_world(variant, rough, swing, hysteresis, margin, default_gait):
    from biped_slip.running.plan import resolve_plan

    biped = bs.build_biped(variant)
    plan, shape = resolve_plan(RunOptions(), biped, default_gait, rough=rough)
    assert (plan.swing, plan.max_hysteresis, plan.rest_decay_margin) == (swing, hysteresis, margin)
    assert (shape is not None) == (swing == "clearance") and plan.swing_source == ("stored" if shape else "none")
    assert plan.swing_fold == (RunOptions().rough_swing_fold if rough and swing == "fold" else RunOptions().swing_fold)
    given = RunOptions(max_hysteresis=0.2, rest_decay_margin=0.0)
    plan, _ = resolve_plan(given, bs.build_biped("parallel"), default_gait, rough=True)
    assert (plan.swing, plan.max_hysteresis, plan.rest_decay_margin) == ("clearance", 0.2, 0.0)


def test_the_stored_shapes_ship_with_the_package():
    """The shapes of the robustness study's gaits (the default 10 m/s one among them) are package
    data: a wheel without them would fly the fold swing there (or search for minutes)."""
    from biped_slip.running.swing import _store_path
    from biped_slip.template.gait import most_stable_touchdown_angle

    shapes = json.loads(_store_path().read_text())["shapes"]
    angles = {5.0: most_stable_touchdown_angle(5.0), 7.0: most_stable_touchdown_angle(7.0), 10.0: 0.33}
    angles[12.0] = most_stable_touchdown_angle(12.0)
    assert {(s["variant"], s["speed"], s["touchdown_angle"]) for s in shapes} == {
        (variant, speed, angle) for variant in ("parallel", "nospring") for speed, angle in angles.items()
    }
    # flown by default where the robustness study found them surviving more than the fold swing
    assert {(s["variant"], s["speed"]) for s in shapes if s["default"]} == {
        ("parallel", 10.0),
        ("nospring", 5.0),
        ("nospring", 10.0),
        ("nospring", 12.0),
    }
    for s in shapes:
        assert np.shape(s["terms"]) == (2, 3) and len(s["bump"]) == 3 and len(s["qf"]) == len(s["vf"]) == 6


def test_a_shape_not_flown_by_default_is_flown_when_asked():
    """At 7 m/s (0.29 rad) the stored shape is not a default one (the fold swing survived more in the
    robustness study): on a rough world "auto" flies the fold, "clearance" the stored shape, found
    without a search."""
    from biped_slip.template.gait import find_periodic_gait, most_stable_touchdown_angle

    gait = find_periodic_gait(7.0, touchdown_angle=most_stable_touchdown_angle(7.0))
    far = parse_ground("100:0.01")  # a rough world: a step far ahead
    auto = run(bs.build_biped("parallel"), gait, steps=1, ground=far)
    asked = run(bs.build_biped("parallel"), gait, steps=1, ground=far, options=RunOptions(swing="clearance"))
    assert auto.inputs["plan"]["terrain_policy"] == "deadbeat"  # the world is a rough one
    assert auto.inputs["plan"]["swing"] == "fold" and "swing" not in auto.extra
    assert asked.inputs["plan"]["swing"] == "clearance" and asked.extra["swing"]["stored"]


def test_the_robot_digest_reads_the_files_not_their_paths(tmp_path, monkeypatch):
    """A stored shape is found from any install: the robot's digest hashes its URDF and SRDF by
    contents (the summary holds their paths, which differ between an editable install and a wheel)."""
    import shutil

    from biped_slip.running.swing import _robot_digest

    robot = bs.build_biped("parallel")
    digest, summary = _robot_digest(robot), robot.summary()
    moved = {k: shutil.copy(summary[k], tmp_path) for k in ("urdf", "srdf")}
    monkeypatch.setattr(robot, "summary", lambda: {**summary, **moved})
    assert robot.summary()["urdf"] != summary["urdf"] and _robot_digest(robot) == digest
    assert _robot_digest(bs.build_biped("parallel", rotor_inertia=0.002)) != digest

"""The controller sampled at a fixed rate, on the project's engine and on MuJoCo (biped_slip.plant)."""

import json

import numpy as np
import pinocchio as pin
import pytest
from test_cli import run_catching

import biped_slip as bs
from biped_slip.errors import ParameterError
from biped_slip.plant import run_sampled
from biped_slip.plant.frames import LegFrames
from biped_slip.running.gait import find_robot_gait
from biped_slip.running.options import RunOptions

mujoco = pytest.importorskip("mujoco")

#: [m] the issue's bound on the CoM's distance from the SLIP's in every stance at 1 kHz
SAMPLED_SYNC = 2e-4


@pytest.fixture(scope="module", params=["parallel", "nospring"])
def robot_and_gait(request, default_gait):
    biped = bs.build_biped(request.param)
    return biped, find_robot_gait(biped, default_gait, RunOptions())


@pytest.mark.parametrize("variant", ["parallel", "nospring"])
def test_mujoco_robot_is_the_flight_model(variant, rng):
    """MuJoCo's accelerations (no contact) equal Pinocchio's ABA on the flight model, torques well
    beyond the URDF's placeholder effort (1000 N m at the joint) included."""
    from biped_slip.plant.mujoco_world import build_mujoco_robot

    biped = bs.build_biped(variant)
    model, _, qadr, dadr, _ = build_mujoco_robot(biped)
    data = mujoco.MjData(model)
    fm = biped.flight_model
    fd = fm.createData()
    for _ in range(10):
        q = np.r_[0.0, 1.0, rng.uniform(-1, 1, fm.nq - 2)]  # the feet well above the ground
        v = rng.uniform(-5, 5, fm.nv)
        u = rng.uniform(-100, 100, biped.n_motors)  # up to 5000 N m at the joints
        data.qpos[qadr], data.qvel[dadr], data.ctrl[:] = q, v, u
        mujoco.mj_forward(model, data)
        assert data.ncon == 0
        a = pin.aba(fm, fd, q, v, biped.flight_springs.torque(q) + biped.flight_B @ u)
        assert np.allclose(data.qacc[dadr], a, rtol=1e-9, atol=1e-8 * np.max(np.abs(a)))


def test_leg_frames_swap_and_power(rng):
    """Rooting the state at the other foot twice gives it back; the torques of one labelling in the
    other's deliver the same power at the same motion."""
    biped = bs.build_biped("parallel")
    frames = LegFrames(biped)
    fm = biped.flight_model
    q = np.r_[0.1, 0.2, rng.uniform(-1, 1, fm.nq - 2)]
    v = rng.uniform(-3, 3, fm.nv)
    q2, v2 = frames.swap_root(q, v)
    q1, v1 = frames.swap_root(q2, v2)
    assert np.allclose(q1, q, atol=1e-12) and np.allclose(v1, v, atol=1e-12)
    u1 = rng.uniform(-50, 50, biped.n_motors)
    u2 = frames.torques(u1, 1, 2)
    p1 = u1 @ (biped.flight_B.T @ v)
    p2 = u2 @ (biped.flight_B.T @ v2)
    assert p2 == pytest.approx(p1, rel=1e-12, abs=1e-9)
    assert np.allclose(frames.torques(u2, 2, 1), u1, atol=1e-12)


def test_hold_orders(default_gait):
    """The error of a held torque is first order in the period when the law is evaluated at the
    sample, second order when at the predicted mid-period state (one stance, parallel robot)."""
    biped = bs.build_biped("parallel")
    rg = find_robot_gait(biped, default_gait, RunOptions())
    err = {}
    for hold in ("sample", "midpoint"):
        for rate in (1000.0, 2000.0):
            r = run_sampled(biped, default_gait, steps=1, control_rate=rate, robot_gait=rg, hold=hold)
            err[hold, rate] = r.steps[0].sync_error_rho
    assert 1.6 < err["sample", 1000.0] / err["sample", 2000.0] < 2.5
    assert err["midpoint", 1000.0] / err["midpoint", 2000.0] > 3.2
    assert err["midpoint", 1000.0] < err["sample", 1000.0] / 2


def test_sampled_run_on_own_engine(robot_and_gait, default_gait, tmp_path):
    """At 1 kHz the robot runs (4 steps here; 20 in the README's table), the CoM within 2e-4 m of
    the SLIP in every stance, every apex within 1 cm of the gait's; the saved run replays bit for
    bit."""
    biped, rg = robot_and_gait
    r = run_sampled(biped, default_gait, steps=4, control_rate=1000.0, robot_gait=rg)
    assert r.end == "completed" and r.steps_completed == 4
    apex0 = default_gait.to_dict()["apex_height"]
    for s in r.steps:
        assert s.sync_error_rho <= SAMPLED_SYNC and s.sync_error_gamma * 0.69 <= SAMPLED_SYNC
        assert abs(s.apex_height - apex0) <= 0.01
        assert s.foot_slip == pytest.approx(0.0, abs=1e-12)  # the rigid foot is pinned
        assert s.landing_foot_speed > 0 and s.impulse > 0  # a sampled landing is not at rest
        assert np.isfinite(s.angular_momentum_about_com)
    assert r.extra["control_rate"] == 1000.0 and r.extra["plant"] == "pinocchio"
    # each step counts its own right-hand sides: the first step's are those of a one-step run
    one = run_sampled(biped, default_gait, steps=1, control_rate=1000.0, robot_gait=rg)
    assert 0 < r.steps[0].rhs_evaluations == one.steps[0].rhs_evaluations < sum(s.rhs_evaluations for s in r.steps)
    again = bs.replay(json.loads(json.dumps(r.inputs)))
    assert [s.apex_height for s in again.steps] == [s.apex_height for s in r.steps]


def test_mujoco_stance(default_gait):
    """MuJoCo at 1 kHz control: the first stance follows the SLIP within 1 mm, the foot travels
    less than 1 mm, the contact penetrates less than 0.1 mm."""
    biped = bs.build_biped("parallel")
    rg = find_robot_gait(biped, default_gait, RunOptions())
    r = run_sampled(biped, default_gait, steps=1, control_rate=1000.0, robot_gait=rg, plant="mujoco")
    s = r.steps[0]
    assert s.stance_end == "takeoff"
    assert s.sync_error_rho <= 1e-3 and s.sync_error_gamma * 0.69 <= 1e-3
    assert 0 < s.foot_slip <= 1e-3 and 0 < s.penetration_peak <= 1e-4
    assert abs(s.stance_time - s.slip_stance_time) <= 2e-3


def test_mujoco_runs_twenty_steps(robot_and_gait, default_gait):
    """The issue's must-show on MuJoCo at 1 kHz: 20 steps, every apex within 1 cm of the gait's,
    the stance foot travels at most 1 mm, the CoM within 1 mm of the SLIP in every stance, and the
    peak torques within 20 % of the ideal run's, motor by motor."""
    biped, rg = robot_and_gait
    r = run_sampled(biped, default_gait, steps=20, control_rate=1000.0, robot_gait=rg, plant="mujoco")
    assert r.end == "completed" and r.steps_completed == 20
    apex0 = default_gait.to_dict()["apex_height"]
    for s in r.steps:
        assert abs(s.apex_height - apex0) <= 0.01 and abs(s.apex_speed - default_gait.vx) <= 0.02 * default_gait.vx
        assert 0 < s.foot_slip <= 1e-3
        assert s.sync_error_rho <= 1e-3 and s.sync_error_gamma * 0.69 <= 1e-3
        assert 0 < s.penetration_peak <= 1e-4 and s.contact_force_peak > 0
        assert abs(s.angular_momentum_change_in_stance) <= 0.5  # the soft impact's H_G change is not left to the flight
    ideal = bs.run(biped, default_gait, steps=20, robot_gait=rg)
    peak = np.max([s.peak_torque for s in r.steps], axis=0)
    ideal_peak = np.max([s.peak_torque for s in ideal.steps], axis=0)
    assert np.all(peak <= 1.2 * ideal_peak) and np.all(peak >= 0.8 * ideal_peak), (peak, ideal_peak)


def test_mujoco_stance_foot_is_the_root_after_each_landing(default_gait):
    """MuJoCo leaves J_dot qvel out of a contact's acceleration: the stance foot must be the tree's
    root (no such term), so the plant re-roots at each landing; the re-rooted state is the same
    physical state (the other foot's position, the CoM and the energy unchanged)."""
    from biped_slip.plant.mujoco_world import MujocoPlant

    biped = bs.build_biped("parallel")
    rg = find_robot_gait(biped, default_gait, RunOptions())
    plant = MujocoPlant(biped, rg.posture, rg.rates)
    before = plant.measure(1)
    com0 = np.array(plant.data.subtree_com[0])
    plant._reroot()
    assert plant.root_foot == 2
    after = plant.measure(1)  # the same state, asked rooted at foot 1 again
    np.testing.assert_allclose(after.q, before.q, atol=1e-12)
    np.testing.assert_allclose(after.v, before.v, atol=1e-12)
    np.testing.assert_allclose(plant.data.subtree_com[0], com0, atol=1e-12)


def test_mujoco_world_has_the_ground_and_the_pushes(default_gait):
    """The ground's flat pieces are boxes whose tops are its heights; a push is its impulse on the
    hip exactly (in the air: the robot's momentum changes by it)."""
    from biped_slip.plant.mujoco_world import MujocoPlant, build_mujoco_robot
    from biped_slip.terrain.ground import parse_ground
    from biped_slip.terrain.pushes import Push

    biped = bs.build_biped("parallel")
    model, *_ = build_mujoco_robot(biped, ground=parse_ground("3.0:-0.21,5.0:0.07"))
    boxes = [model.geom(i) for i in range(model.ngeom) if model.geom(i).name.startswith("ground_")]
    tops = [float(g.pos[1] + g.size[1]) for g in boxes]
    assert tops == pytest.approx([0.0, -0.21, 0.07], abs=1e-12)
    assert [float(g.pos[0] + g.size[0]) for g in boxes[:2]] == pytest.approx([3.0, 5.0], abs=1e-9)  # faces at the edges
    rg = find_robot_gait(biped, default_gait, RunOptions())
    plant = MujocoPlant(biped, rg.posture, rg.rates, pushes=(Push(0.0005, 40.0),))
    plant.data.qpos[plant.qadr[1]] += 0.5  # in the air: no ground force
    mujoco.mj_forward(plant.model, plant.data)

    def momentum():
        q, v = np.array(plant.data.qpos[plant.qadr]), np.array(plant.data.qvel[plant.dadr])
        m = biped.flight_model
        return pin.computeCentroidalMomentum(m, m.createData(), q, v).linear[0]

    before = momentum()
    plant.advance(np.zeros(biped.n_motors), 0.001, 1)
    assert momentum() - before == pytest.approx(40.0, rel=1e-6)
    assert [e[0] for e in plant.events if e[0] == "push"] == ["push"]


@pytest.mark.parametrize("variant", ["parallel", "nospring"])
def test_mujoco_blind_21cm_step_down(variant, default_gait):
    """The issue's must-show: a blind 21 cm step down at 3.0 m, in MuJoCo at 1 kHz: the late landing
    reaches for the ground, 20 steps, the last 5 back on the gait (apex above the ground under it
    within 1 cm, speed within 2 %)."""
    from biped_slip.terrain.ground import parse_ground

    biped = bs.build_biped(variant)
    rg = find_robot_gait(biped, default_gait, RunOptions())
    r = run_sampled(
        biped,
        default_gait,
        steps=20,
        control_rate=1000.0,
        robot_gait=rg,
        plant="mujoco",
        ground=parse_ground("3.0:-0.21"),
    )
    assert r.end == "completed" and r.extra["ground"] == {"edges": [3.0], "heights": [-0.21]}
    assert [round(s.ground_height, 3) for s in r.steps][-5:] == [-0.21] * 5
    apex0 = default_gait.to_dict()["apex_height"]
    for s in r.steps[-5:]:
        assert abs(s.apex_height - apex0) <= 0.01 and abs(s.apex_speed - default_gait.vx) <= 0.02 * default_gait.vx


def test_the_sampled_runs_fly_the_fold_swing_by_default(robot_and_gait, default_gait):
    """The "auto" swing is the fold in the sampled runs, MuJoCo's included (there the clearance swing
    does not carry a blind step up yet), with the fold's hysteresis bound and rest decay; the
    clearance swing, asked for, flies the gait's stored shape."""
    from biped_slip.plant.runs import sampled_controller
    from biped_slip.running.plan import resolve_plan

    biped, rg = robot_and_gait
    for plant in ("pinocchio", "mujoco"):
        plan, shape = resolve_plan(RunOptions(), biped, default_gait, engine=plant, rough=True)
        c = sampled_controller(biped, default_gait, rg, plan, shape, "paper")
        assert (c.plan.swing, c.plan.max_hysteresis, c.plan.rest_decay_margin) == ("fold", 0.3, 0.0)
        assert c.policy.max_hysteresis == 0.3 and c.memory.swing is None
        assert c.plan.swing_fold == RunOptions().swing_fold  # the flat fold, not the rough world's
        assert c.plan.guide_foot == "always" and c.plan.lower_guided_foot
    plan, shape = resolve_plan(RunOptions(swing="clearance"), biped, default_gait, engine="mujoco", rough=True)
    c = sampled_controller(biped, default_gait, rg, plan, shape, "paper")
    assert (c.plan.swing, c.plan.max_hysteresis, c.plan.rest_decay_margin) == ("clearance", 0.5, 1.5)
    assert c.memory.swing.stored  # the gait's stored shape, as the continuous run's: no search


def test_bad_inputs():
    biped = bs.build_biped("parallel")
    with pytest.raises(ParameterError, match="plant 'bullet'"):
        run_sampled(biped, plant="bullet")
    with pytest.raises(ParameterError, match="control rate"):
        run_sampled(biped, control_rate=-5.0)
    with pytest.raises(ParameterError, match="hold 'linear'"):
        run_sampled(biped, hold="linear")
    with pytest.raises(ParameterError, match="series"):
        from biped_slip.plant.mujoco_world import build_mujoco_robot

        build_mujoco_robot(bs.build_biped("series"))


def test_cli_sampled_run(capsys, tmp_path):
    code, out, _ = run_catching(
        capsys, ["run", "--control-rate", "1000", "--steps", "2", "--json", "--no-figures", "--out", str(tmp_path)]
    )
    d = json.loads(out)
    assert code == 0 and d["control_rate"] == 1000.0 and d["plant"] == "pinocchio"
    step = d["steps"][0]
    for key in ("foot_slip", "penetration_peak", "contact_force_peak", "apex_height"):
        assert isinstance(step[key], float)
    assert max(step["sync_error"].values()) <= SAMPLED_SYNC
    for args, pattern in (
        (["run", "--plant", "nonsense"], "invalid choice: 'nonsense'"),
        (
            ["run", "--control-rate", "0", "--no-figures", "--out", str(tmp_path)],
            "--control-rate 0 Hz: a rate in (0, 20000]",
        ),
        (["run", "--control-rate", "1000", "--perturb-apex", "0.01", "--out", str(tmp_path)], "--perturb-apex"),
    ):
        code, _, err = run_catching(capsys, args)
        assert code == 2 and len(err.strip().splitlines()) == 1 and pattern in err, err


def test_cli_sampled_simulate(capsys, tmp_path):
    """`simulate --control-rate HZ` (and `--plant mujoco`): one step of the sampled controller from
    the robot's gait, in simulate's JSON shape; what only the continuous step has is refused."""
    for extra in (["--control-rate", "1000"], ["--plant", "mujoco"]):
        code, out, _ = run_catching(capsys, ["simulate", *extra, "--json", "--out", str(tmp_path)])
        d = json.loads(out)
        assert code == 0 and d["stance_end"] == "takeoff" and d["end"] == "touchdown"
        assert max(d["sync_error"].values()) <= (SAMPLED_SYNC if "--control-rate" in extra else 1e-3)
        assert isinstance(d["contact_force_peak"], float) and (tmp_path / "step_parallel.npz").is_file()
    code, _, err = run_catching(
        capsys, ["simulate", "--control-rate", "1000", "--q0", "0.9,-1.1,-0.2,-1.3", "--out", str(tmp_path)]
    )
    assert code == 2 and "--q0" in err and len(err.strip().splitlines()) == 1

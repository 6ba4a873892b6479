"""Real motors: limits from the description and the command line, the null space spent on the
peak torque, the law as a QP within the bounds and the friction cone, and flights that keep
within the bounds. Every check is against something computed another way: a brute-force scan of
the null space, scipy's bounded least squares, the ground force from ABA, the simulated flight."""

import math
import shutil

import numpy as np
import pinocchio as pin
import pytest

import biped_slip as bs
from biped_slip.control.laws import biped_law
from biped_slip.errors import DescriptionError, ParameterError
from biped_slip.robot.actuators import bounds_at, utilization
from biped_slip.robot.records import ActuatorLimits

U60 = ActuatorLimits(peak_torque=60.0)


# ---------------------------------------------------------------------------- the actuator model
def test_torque_speed_line_power_and_peak():
    lim = ActuatorLimits(peak_torque=80.0, stall_torque=100.0, no_load_speed=200.0, peak_power=4000.0)
    assert lim.torque_bounds(0.0) == (-80.0, 80.0)
    # at 100 rad/s the line gives (-150, 50), the power 40: the tightest of each side
    assert lim.torque_bounds(100.0) == (-40.0, 40.0)
    lo, hi = ActuatorLimits(stall_torque=100.0, no_load_speed=200.0).torque_bounds(100.0)
    assert (lo, hi) == (-150.0, 50.0)
    assert ActuatorLimits(stall_torque=100.0, no_load_speed=200.0).torque_bounds(-300.0) == (50.0, 250.0)
    assert lim.largest_torque == 80.0 and ActuatorLimits(stall_torque=30.0).largest_torque == 30.0
    assert ActuatorLimits(stall_torque=30.0, no_load_speed=10.0).largest_torque == 60.0
    assert ActuatorLimits.from_dict(lim.to_dict()) == lim
    assert ActuatorLimits().to_dict()["peak_torque"] is None


def test_past_the_line_the_motor_gives_the_lines_end():
    lim = ActuatorLimits(peak_torque=10.0, stall_torque=100.0, no_load_speed=100.0)
    # at 300 rad/s the line allows (-400, -200), beyond the drive's -10: the line's -200
    assert lim.torque_bounds(300.0)[0] > lim.torque_bounds(300.0)[1]
    assert bounds_at([lim], [300.0]) == ([-200.0], [-200.0])
    assert bounds_at([lim], [-300.0]) == ([200.0], [200.0])


@pytest.mark.parametrize(
    "kwargs", [dict(peak_torque=0.0), dict(peak_power=-1.0), dict(max_speed=math.nan), dict(no_load_speed=10.0)]
)
def test_bad_limits_are_clear_errors(kwargs):
    with pytest.raises(ParameterError, match="peak_torque|peak_power|max_speed|no_load_speed"):
        ActuatorLimits(**kwargs)


def test_utilization_against_the_bounds():
    """1 on each bound, above it beyond; finite past the no-load speed (a rotor spun faster than
    the line allows with no torque at all takes 1.5 of it at 1.5 times the no-load speed)."""
    limits = [
        ActuatorLimits(peak_torque=70.0),
        ActuatorLimits(),
        ActuatorLimits(stall_torque=100.0, no_load_speed=100.0),
        ActuatorLimits(peak_power=1000.0),
    ]
    u = [[35.0, -10.0, 50.0, 10.0], [-70.0, 5.0, -50.0, -20.0], [0.0, 0.0, 0.0, 0.0]]
    omega = [[0.0, 0.0, 50.0, 100.0], [0.0, 0.0, 50.0, 100.0], [0.0, 0.0, -150.0, 0.0]]
    np.testing.assert_allclose(utilization(limits, u, omega), [[0.5, 0, 1, 1], [1, 0, 0, 2], [0, 0, 1.5, 0]])
    # on the line the share is 1 wherever the point sits, and the bounds say the same
    lim = limits[2]
    for w in (-80.0, 0.0, 30.0, 90.0):
        lo, hi = lim.torque_bounds(w)
        np.testing.assert_allclose(utilization([lim], [[hi], [lo]], [[w], [w]]), [[1.0], [1.0]])


def test_the_shipped_placeholders_are_no_limits():
    b = bs.build_biped("parallel")
    assert not b.limited
    assert all(m.effort_limit == math.inf for m in b.motors)
    assert np.all(np.isinf(b.model.effortLimit[[b.model.joints[b.model.getJointId(m.joint)].idx_v for m in b.motors]]))


def _description_copy(tmp_path, srdf_edit):
    from biped_slip.robot.assets import variant_files

    files = variant_files("parallel")
    urdf = tmp_path / "robot.urdf"
    shutil.copy(files.urdf_path, urdf)
    srdf = tmp_path / "robot.srdf"
    srdf.write_text(srdf_edit(files.srdf_path.read_text()))
    return urdf, srdf


def test_urdf_limits_are_joint_side_and_the_srdf_adds_its_own(tmp_path):
    """Without the placeholders' mark, the URDF's 1000 N m, 1000 rad/s are joint-side limits: 20 N m
    and 50000 rad/s rotor side at Kg 50; the SRDF's per-joint limits tighten them; Pinocchio's
    effortLimit / velocityLimit hold the joint-side values."""

    def edit(text):
        return text.replace(
            '<motor_limits urdf_limits="placeholders"/>',
            '<motor_limits><joint name="hip" peak_torque="12" stall_torque="30" no_load_speed="400"/></motor_limits>',
        )

    urdf, srdf = _description_copy(tmp_path, edit)
    b = bs.build_biped(urdf_path=urdf, srdf_path=srdf)
    hip, knee = b.motors[b.motor_index("hip")], b.motors[b.motor_index("stance_knee")]
    assert knee.limits.peak_torque == pytest.approx(1000.0 / 50.0) and knee.limits.max_speed == pytest.approx(50000.0)
    assert hip.limits.peak_torque == 12.0 and hip.limits.stall_torque == 30.0 and hip.limits.no_load_speed == 400.0
    iv = b.model.joints[b.model.getJointId("hip")].idx_v
    assert b.model.effortLimit[iv] == pytest.approx(12.0 * 50.0)
    assert b.model.velocityLimit[iv] == pytest.approx(50000.0 / 50.0)
    # the overrides of build_biped replace the description's, by motor name
    b2 = bs.build_biped(urdf_path=urdf, srdf_path=srdf, limits={"hip": ActuatorLimits(peak_torque=5.0)})
    assert b2.motors[b2.motor_index("hip")].limits.peak_torque == 5.0


def test_bad_srdf_limits_name_the_problem(tmp_path):
    urdf, srdf = _description_copy(
        tmp_path,
        lambda t: t.replace(
            '<motor_limits urdf_limits="placeholders"/>',
            '<motor_limits><joint name="hip" peak_torque="-3"/></motor_limits>',
        ),
    )
    with pytest.raises(DescriptionError, match="motor_limits of 'hip'.*peak_torque"):
        bs.build_biped(urdf_path=urdf, srdf_path=srdf)
    with pytest.raises(ParameterError, match="unknown motor"):
        bs.build_biped("parallel", limits={"elbow": U60})


def test_the_limits_are_recorded_and_rebuilt():
    from biped_slip.running.inputs import build_robot, robot_inputs

    b = bs.build_biped("nospring", limits={"hip": U60, "stance_knee": ActuatorLimits(peak_power=3000.0)})
    again = build_robot(robot_inputs(b))
    assert again.motor_limits == b.motor_limits
    assert b.summary()["motors"][0]["limits"]["peak_torque"] == 60.0


# ---------------------------------------------------------------------------- the null space
@pytest.fixture(scope="module")
def paper_stance():
    """The no-spring robot's paper stance (min-norm law): states to evaluate the laws at."""
    from biped_slip.robot.initial_state import initial_state
    from biped_slip.sim.stance import simulate_robot_stance
    from biped_slip.template.gait import find_periodic_gait

    gait = find_periodic_gait()
    slip = gait.params
    b = bs.build_biped("nospring")
    x = np.array([slip.leg_length, *gait.section_state])
    q, qd = initial_state(b, x, slip)
    st = simulate_robot_stance(b, q, qd, x, slip)
    n = b.n
    pick = np.linspace(0, st.t.size - 1, 9).astype(int)
    return b, slip, [(st.y[:n, i], st.y[n : 2 * n, i]) for i in pick]


def test_minimax_against_a_brute_force_scan_of_the_null_space(paper_stance):
    """At sampled states the minimax u gives the same polar accelerations as the min-norm one
    (1e-9) and no null-space shift on a fine scan does better than it."""
    b, slip, states = paper_stance
    mn, mm = biped_law(b, slip), biped_law(b, slip, allocation="minimax")
    for q, v in states:
        mn(q, v)
        mm(q, v)
        Bp = mn.B_prime
        acc = Bp @ mn.u
        np.testing.assert_allclose(Bp @ mm.u, acc, rtol=1e-9, atol=1e-9 * np.abs(acc).max())
        n = np.linalg.svd(Bp)[2][-1]  # the null direction, by SVD
        s = np.linspace(-200, 200, 400001)  # 1e-3 N m steps
        scan = np.abs(mn.u[None, :] + s[:, None] * n[None, :]).max(axis=1)
        assert np.max(np.abs(mm.u)) <= scan.min() + 1e-9
        assert np.max(np.abs(mm.u)) >= scan.min() - 2e-3  # the scan's own resolution
        assert np.max(np.abs(mm.u)) <= np.max(np.abs(mn.u)) + 1e-12


def test_minimax_in_a_two_dimensional_null_space_is_the_linear_program():
    from biped_slip.control.allocation import minimax_shift

    rng = np.random.default_rng(3)
    u0, N, w = rng.normal(size=5), np.linalg.qr(rng.normal(size=(5, 2)))[0], np.array([1.0, 2.0, 1.0, 3.0, 1.0])
    s = minimax_shift(u0, N, w)
    best = np.max(np.abs(u0 + N @ s) / w)
    grid = np.linspace(-4, 4, 801)
    S = np.stack(np.meshgrid(grid, grid), -1).reshape(-1, 2)
    assert best <= np.min(np.max(np.abs(u0[None] + S @ N.T) / w, axis=1)) + 1e-9


# ---------------------------------------------------------------------------- the QP
def test_qp_is_the_pseudo_inverse_where_no_bound_is_active(paper_stance):
    b, slip, states = paper_stance
    pinv, qp = biped_law(b, slip), biped_law(b, slip, qp=True)
    for q, v in states:
        pinv(q, v)
        qp(q, v)
        np.testing.assert_allclose(qp.u, pinv.u, rtol=1e-9, atol=0)
        assert not qp.solved


def test_qp_within_bounds_is_scipys_bounded_least_squares(paper_stance):
    """Where the bounds bind, the QP's u is the bounded least-squares solution of the weighted
    polar-acceleration error plus the regularization (scipy's BVLS, another algorithm), and within
    the bounds to 1e-9."""
    from scipy.optimize import lsq_linear

    b, slip, states = paper_stance
    law = biped_law(b, slip, qp=True, limits=[U60] * 3)
    solved = 0
    for q, v in states:
        law(q, v)
        assert np.all(np.abs(law.u) <= 60.0 * (1 + 1e-9))
        if not law.solved:
            continue
        solved += 1
        A = law.B_prime.copy()
        A[1] *= law.rho
        r = np.array(law._desired) - np.array(law._f)
        w = np.array([r[0], r[1] * law.rho])
        eps = 1e-6 * np.trace(A.T @ A) / 3
        ref = lsq_linear(
            np.vstack([A, math.sqrt(eps) * np.eye(3)]), np.r_[w, 0, 0, 0], bounds=(-60, 60), method="bvls", tol=1e-14
        ).x
        np.testing.assert_allclose(law.u, ref, rtol=1e-7, atol=1e-7)
    assert solved >= 5


def _ground_force_by_aba(biped, q, v, u):
    """m (a_c + g) from the forward dynamics under u (ABA), not the law's own algebra."""
    tau = biped.B @ u + biped.springs.torque(q)
    a = pin.aba(biped.model, biped.model.createData(), q, v, tau)
    d = biped.model.createData()
    pin.centerOfMass(biped.model, d, q, v, a)
    return biped.total_mass * (d.acom[0][:2] + np.array([0.0, 9.81]))


def test_friction_cone_holds_on_the_ground_force_from_aba():
    """parallel, qp, mu 0.25: along the stance the ground force, recomputed from ABA under the
    recorded torques, is the recorded one and within the cone (1e-9) wherever it pushes; the
    synchronization it costs is small but not zero."""
    b = bs.build_biped("parallel")
    r = bs.simulate_step(b, law="qp", friction=0.25, with_flight=False)
    s = r.steps[0]
    assert s.stance_end == "takeoff"
    stance = r.phase(0, 0)
    n = b.n
    grf = stance["grf"]
    peak = grf[:, 1].max()
    for q_paper, qd_paper, u, f in zip(stance["q"], stance["qd"], stance["u"], grf):
        q, v = b.to_pinocchio(q_paper, qd_paper)
        np.testing.assert_allclose(_ground_force_by_aba(b, q, v, u), f, rtol=1e-6, atol=1e-6 * peak)
        if f[1] > 1e-6 * peak:
            assert abs(f[0]) <= 0.25 * f[1] * (1 + 1e-9)
    assert s.friction_ratio_peak <= 0.25 * (1 + 1e-9)
    paper = bs.simulate_step(b, with_flight=False).steps[0]
    assert paper.friction_ratio_peak > 0.3  # the paper's stance needs more than the cone gives
    assert 1e-9 < s.largest_sync_error < 1e-3
    assert n == 4


def test_qp_simulate_with_a_torque_limit_respects_it_and_reports():
    b = bs.build_biped("nospring", limits=U60)
    s = bs.simulate_step(b, law="qp").steps[0]
    u = np.array([s.peak_torque_stance])
    assert np.all(u <= 60.0 * (1 + 1e-9))
    assert math.isfinite(s.largest_sync_error) and s.largest_sync_error > 1e-6
    assert all(0 < t <= s.stance_time for t in s.saturated_time_stance)


def test_paper_law_clips_to_the_bounds_and_qp_tracks_better():
    b = bs.build_biped("nospring", limits=U60)
    paper, qp = (bs.simulate_step(b, law=law, with_flight=False).steps[0] for law in ("paper", "qp"))
    assert max(paper.peak_torque_stance) <= 60.0 * (1 + 1e-12)
    assert paper.saturated_time_stance[1] > 0  # the stance knee (80.9 N m unbounded) clips
    assert qp.largest_sync_error < paper.largest_sync_error


def test_torque_speed_line_is_respected_along_the_stance():
    lim = ActuatorLimits(stall_torque=70.0, no_load_speed=1200.0)
    b = bs.build_biped("nospring", limits=lim)
    r = bs.simulate_step(b, law="qp", with_flight=False)
    stance = r.phase(0, 0)
    omega = (b.B.T @ np.array([b.to_pinocchio(q, qd)[1] for q, qd in zip(stance["q"], stance["qd"])]).T).T
    lo, hi = np.array([bounds_at([lim] * 3, w) for w in omega]).transpose(1, 0, 2)
    u = stance["u"]
    assert np.all(u <= hi + 1e-9 * 70) and np.all(u >= lo - 1e-9 * 70)
    assert np.any(np.isclose(u, hi, rtol=1e-9)) and np.abs(omega).max() > 300  # the line binds at speed


# ---------------------------------------------------------------------------- flight
def test_predicted_flight_torques_are_the_simulated_ones():
    """The planner's prediction (quadrature of the orientation, inverse dynamics along the plan)
    against the simulated flight's torques (RK45 with the shape tracking), sample for sample."""
    from biped_slip.control.prediction import predict_flight_torques
    from biped_slip.running.gait import find_robot_gait, gait_plan, running_controller
    from biped_slip.running.state import StepState
    from biped_slip.running.step import run_step

    b = bs.build_biped("parallel")
    rg = find_robot_gait(b)
    step = run_step(
        b,
        running_controller(b, rg.gait, rg.posture, gait_plan(b, rg.gait, bs.RunOptions())[0]),
        StepState(rg.posture, rg.rates),
    )
    st, n = step.stance.solution, b.n
    qf, vf = b.stance_to_flight(st.y[:n, -1], st.y[n : 2 * n, -1], (0.0, 0.0), (0.0, 0.0))
    t, u, _ = predict_flight_torques(b, step.flight.plan.shape, qf, vf, samples=201)
    flight = step.flight.samples
    tf = flight["t"] - flight["t"][0]
    inside = tf <= step.flight.plan.duration
    for i in range(b.n_motors):
        predicted = np.interp(tf[inside], t, u[:, i])
        np.testing.assert_allclose(flight["u"][inside, i], predicted, atol=2e-3 * np.abs(u).max())


def test_a_run_under_70_N_m_keeps_every_torque_within_it():
    """parallel, 70 N m: the unbounded flight's trailing knee peaks at 79.9 N m; reshaped, every
    sampled torque of stance and flight is within the bound and no motor saturates."""
    b = bs.build_biped("parallel", limits=ActuatorLimits(peak_torque=70.0))
    r = bs.run(b, steps=2)
    assert r.end == "completed"
    assert np.abs(r.arrays["u"]).max() <= 70.0 * (1 + 1e-9)
    for s in r.steps:
        assert max(s.peak_torque_flight) <= 70.0 and s.largest_sync_error < 1e-8
        assert s.saturated_time == (0.0, 0.0, 0.0)


# ---------------------------------------------------------------------------- the command line
@pytest.mark.parametrize(
    "args, needle",
    [
        (("run", "--torque-limit", "-5", "--steps", "2"), "--torque-limit"),
        (("simulate", "--torque-limit", "60,60"), "2 values for 3 motors"),
        (("simulate", "--no-load-speed", "100"), "no_load_speed"),
        (("simulate", "--friction", "0"), "--friction"),
        (("simulate", "--allocation", "max"), "allocation"),
    ],
)
def test_bad_limit_arguments_are_one_line_and_exit_2(capsys, args, needle, tmp_path):
    from biped_slip.cli import main

    try:
        code = main([*args, "--out", str(tmp_path)])
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert needle in err


def test_the_flight_law_clips_and_its_accelerations_are_abas():
    """Where the plan asks more than a bound, the flight law gives the bound and the motion is the
    forward dynamics under it (ABA, computed here independently), not the plan's."""
    from biped_slip.control.plans import QuinticPlan
    from biped_slip.control.tracking import ShapeTracking

    b = bs.build_biped("parallel", limits=ActuatorLimits(peak_torque=5.0))
    m = b.flight_model
    q, v = pin.neutral(m), np.zeros(m.nv)
    q[b.shape_joints] = [0.3, -0.5, -1.0]
    s = b.shape_joints
    plan = QuinticPlan.between(
        0.1, (q[s], np.zeros(3), np.zeros(3)), (q[s] + [0.5, -0.5, 0.8], np.zeros(3), np.zeros(3))
    )
    law = ShapeTracking(b, plan)
    qdd = law(q, v, 0.02)
    assert any(law.saturated) and np.all(np.abs(law.u) <= 5.0)
    tau = b.flight_B @ law.u + b.flight_springs.torque(q)
    np.testing.assert_allclose(qdd, pin.aba(m, m.createData(), q, v, tau), rtol=1e-12, atol=1e-9)
    free = ShapeTracking(bs.build_biped("parallel"), plan)
    free(q, v, 0.02)
    assert np.max(np.abs(free.u)) > 5.0  # unbounded, the plan needs more


def test_minimax_planned_never_does_worse_and_stays_exact():
    """The planned shift (shrunk: 3 knots, 12 iterations) is at most the instant-by-instant
    minimax's peak, and any shift keeps the synchronization exact."""
    opts = bs.RunOptions(
        feedback_frequency=0.0, allocation="minimax-planned", null_space_knots=3, null_space_iterations=12
    )
    from biped_slip.robot.initial_state import initial_state
    from biped_slip.running.controller import Controller
    from biped_slip.running.null_space import plan_shift_profile
    from biped_slip.running.plan import resolve_plan
    from biped_slip.running.state import StepState
    from biped_slip.running.step import run_step
    from biped_slip.template.gait import find_periodic_gait

    gait = find_periodic_gait()
    slip = gait.params
    b = bs.build_biped("parallel")
    x = np.array([slip.leg_length, *gait.section_state])
    q, qd = initial_state(b, x, slip)
    minimax, _ = resolve_plan(bs.RunOptions(feedback_frequency=0.0, allocation="minimax"), b, gait)
    c = Controller(b, slip, gait.touchdown_angle, minimax, flight="none")
    plan = plan_shift_profile(b, c, StepState(q, qd), x, knots=3, maxiter=12)
    assert plan.peak_planned <= plan.peak_instant and plan.evaluations >= 2
    planned = Controller(b, slip, gait.touchdown_angle, resolve_plan(opts, b, gait)[0], flight="none")
    s = run_step(b, planned, StepState(q, qd), slip_start=x).summary
    assert s.stance_end == "takeoff" and s.largest_sync_error < 1e-9
    assert s.null_space_shift is not None and len(s.null_space_shift) == 3 and s.null_space_shift[0] == 0.0


@pytest.mark.parametrize(
    "field, value",
    [
        ("allocation", "max"),
        ("friction", 0.0),
        ("qp_regularization", -1.0),
        ("limit_margin", 1.5),
        ("null_space_knots", 1),
    ],
)
def test_bad_run_options_are_clear_errors(field, value):
    with pytest.raises(ParameterError, match=field.split("_")[0]):
        bs.RunOptions(**{field: value})

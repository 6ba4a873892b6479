"""One synchronized running step: exact synchronization, simultaneous take-off, events, results."""

import json

import numpy as np
import pinocchio as pin
import pytest

from biped_slip.control.laws import biped_law
from biped_slip.errors import SynchronizationImpossible
from biped_slip.robot.initial_state import InitialStateOptions, initial_state, swing_foot_height
from biped_slip.robot.model import build_biped
from biped_slip.running import load_result, simulate_step
from biped_slip.sim import EVENTS, SimulationOptions


def _polar(points, foot):
    rel = np.asarray(points) - np.asarray(foot)
    return np.hypot(rel[:, 0], rel[:, 1]), np.arctan2(-rel[:, 0], rel[:, 1])


@pytest.fixture(scope="module")
def gait():
    from biped_slip.template.gait import find_periodic_gait

    return find_periodic_gait(10.0, 0.33)


@pytest.fixture(scope="module")
def parallel_step(gait):
    return simulate_step(build_biped("parallel"), gait)


@pytest.mark.parametrize("variant,ir", [("parallel", None), ("parallel", 0.0), ("nospring", None), ("nospring", 0.0)])
def test_robot_and_slip_are_synchronized(variant, ir, gait):
    r = simulate_step(build_biped(variant, rotor_inertia=ir), gait)
    s, step = r.step_summary(), r.steps[0]
    st, fl = r.phase(0, 0), r.phase(0, 1)
    assert step.stance_end == "takeoff" and step.completed and r.end == "completed"
    assert s["sync_error"]["rho"] <= 1e-6 and s["sync_error"]["gamma"] <= 1e-6
    assert s["takeoff_time_difference"] <= 1e-6
    assert s["stance_time"] == pytest.approx(gait.stance_time, abs=1e-6)
    assert np.all(st["grf"][1:-1, 1] > 0)  # the normal force stays positive in stance
    # the ground force is the SLIP's leg force k (l0 - l) along the leg
    l, a = _polar(st["slip_com"], st["stance_foot"])
    f = gait.params.stiffness * (gait.params.leg_length - l)
    np.testing.assert_allclose(st["grf"], np.column_stack([-f * np.sin(a), f * np.cos(a)]), atol=1e-4 * f.max())
    # in flight both CoMs follow the same parabola (until the first touchdown)
    assert step.flight_end == "robot_touchdown"
    t_end = min(step.event_time("robot_touchdown"), step.event_time("slip_touchdown"))
    keep = fl["t"] <= t_end
    tf = fl["t"][keep]
    slip_x = np.interp(tf, r.arrays["slip_t"], r.arrays["slip"][:, 0])
    slip_y = np.interp(tf, r.arrays["slip_t"], r.arrays["slip"][:, 1])
    com = fl["com"][keep]
    assert np.max(np.abs(com[:, 0] - slip_x)) < 1e-5 and np.max(np.abs(com[:, 1] - slip_y)) < 1e-5
    # robot CoM ballistic in flight: vertical acceleration -g
    if tf.size > 5:
        c = np.polyfit(tf, com[:, 1], 2)
        assert c[0] == pytest.approx(-9.81 / 2, rel=1e-6)


def test_initial_state_matches_slip_touchdown(gait):
    b = build_biped("parallel")
    x = [gait.params.leg_length, *gait.section_state]
    for zero_l in (False, True):
        q0, qd0 = initial_state(b, x, gait.params, options=InitialStateOptions(zero_angular_momentum=zero_l))
        q, v = b.to_pinocchio(q0, qd0)
        from biped_slip.robot.com_polar import com_polar

        p = com_polar(b.model, b.data, q, v)
        np.testing.assert_allclose([p.rho, p.gamma, p.rho_dot, p.gamma_dot], x, atol=1e-10)
        assert swing_foot_height(b, q)[0] >= 0.02 - 1e-9
        assert q0[1] <= 0 and q0[3] <= 0
        if zero_l:
            assert abs(pin.computeCentroidalMomentum(b.model, b.data, q, v).angular[2]) < 1e-9
    # minimum kinetic energy: any other velocity with the same CoM velocity has more energy
    q0, qd0 = initial_state(b, x, gait.params)
    q, v = b.to_pinocchio(q0, qd0)
    M = pin.crba(b.model, b.data, q)
    J = pin.jacobianCenterOfMass(b.model, b.data, q)[:2]
    null = np.linalg.svd(J)[2][2:]
    for w in null:
        assert 0.5 * (v + 0.1 * w) @ M @ (v + 0.1 * w) > 0.5 * v @ M @ v


def test_unreachable_target_names_the_range(gait):
    from biped_slip.errors import UnreachableError

    with pytest.raises(UnreachableError, match=r"reachable CoM distance is .* to .* m"):
        initial_state(build_biped("parallel"), [1.3, 0.33, 0.0, 0.0], gait.params)


def test_series_cannot_be_synchronized(gait):
    with pytest.raises(SynchronizationImpossible) as info:
        simulate_step(build_biped("series"), gait)
    assert info.value.b_prime_norm <= 1e-12


class _ScaledLaw:
    """The paper's law with its torques scaled by k: a ControlLaw that does not synchronize."""

    def __init__(self, biped, slip, k):
        self.b, self.law, self.k = biped, biped_law(biped, slip), k
        self.data = biped.model.createData()
        self.condition = 1.0

    def __call__(self, q, v, t=0.0):
        self.law(q, v)
        self.u = self.k * self.law.u
        self.qdd = pin.aba(self.b.model, self.data, q, v, self.b.generalized_forces(q, self.u))
        pin.centerOfMass(self.b.model, self.data, q, v, self.qdd)
        self.com_acceleration = self.data.acom[0][:2].copy()
        return self.qdd


class _NanAfter:
    """The paper's law, returning NaN accelerations after n calls."""

    def __init__(self, biped, slip, n_calls):
        self.law, self.n, self.calls = biped_law(biped, slip), n_calls, 0

    def __getattr__(self, name):  # u, com_acceleration, condition: the wrapped law's
        return getattr(self.law, name)

    def __call__(self, q, v, t=0.0):
        self.calls += 1
        qdd = self.law(q, v)
        return np.full_like(qdd, np.nan) if self.calls > self.n else qdd


def test_custom_laws_follow_the_protocol(gait):
    from biped_slip.control import ControlLaw

    b = build_biped("parallel")
    for law in (biped_law(b, gait.params), _ScaledLaw(b, gait.params, 0.5)):
        law(*b.to_pinocchio(*initial_state(b, [gait.params.leg_length, *gait.section_state], gait.params)))
        assert isinstance(law, ControlLaw)


@pytest.mark.parametrize(
    "name,kwargs",
    [
        ("swing_foot_scuff", dict(q0=[0.87, -1.09, -0.5, -0.2])),
        ("stance_knee_hyperextension", dict(q0=[0.3, -0.02, -0.5, -1.3])),
        ("swing_knee_hyperextension", dict(q0=[0.5, -0.05, -0.17, -1.3])),
        ("b_prime_ill_conditioned", dict(options=SimulationOptions(max_condition=3.0))),
        ("normal_force_negative", dict(law=(_ScaledLaw, 0.5))),
        ("non_finite_state", dict(law=(_NanAfter, 40))),
        ("stance_time_limit", dict(options=SimulationOptions(stance_time_limit=0.01))),
    ],
)
def test_each_terminal_event_is_reported_by_name(name, kwargs, gait):
    b = build_biped("parallel")
    if "law" in kwargs:
        cls, arg = kwargs["law"]
        kwargs = dict(law=cls(b, gait.params, arg))
    r = simulate_step(b, gait, **kwargs)
    step = r.steps[0]
    assert step.stance_end == name == step.end == r.end and not step.completed
    assert name in [e.name for e in step.events] and name in EVENTS
    assert step.flight_end is None and not np.any(r.arrays["phase"] == 1)  # no flight simulated
    assert np.all(np.isfinite(r.arrays["u"])) or name == "non_finite_state"
    # the summaries are valid JSON (no NaN) whatever ended the stance
    json.loads(json.dumps(r.step_summary(), allow_nan=False))
    json.loads(json.dumps(r.summary(), allow_nan=False))
    assert r.summary()["steps"] == [] and r.summary()["failed_step"]["stance_end"] == name


def test_results_save_reload_and_csv(parallel_step, tmp_path):
    r = parallel_step
    path = r.save(tmp_path / "a" / "step.npz")
    z = np.load(path)
    for k in ("t", "q", "qd", "u", "com", "slip", "grf", "slip_com", "stance_foot", "phase", "step"):
        assert k in z.files
    assert json.loads(path.with_suffix(".json").read_text())["trajectory"] == str(path)
    for where in (path, path.parent, path.with_suffix(".json")):  # the file, its folder, its JSON
        r2 = load_result(where)
        for k, v in r.arrays.items():
            np.testing.assert_array_equal(r2.arrays[k], v)
        assert r2.step_summary() == r.step_summary() and r2.summary() == r.summary()
    csv = r.save_csv(tmp_path, "s")
    rows = csv.read_text().splitlines()
    assert rows[0].startswith("t_s,phase,step,q1_rad") and len(rows) == r.arrays["t"].size + 1
    assert "u_stance_knee_Nm" in rows[0]


def test_summary_motor_quantities(parallel_step):
    r = parallel_step
    s = r.step_summary()
    st = r.phase(0, 0)
    u, qd, power = st["u"], st["qd"], st["power"]
    assert s["peak_joint_torque"] == pytest.approx((50 * np.max(np.abs(u), axis=0)).tolist())
    # power = motor torque x rotor speed = joint torque x joint rate (hip: q3 - q1, knees: q2, q4)
    rates = np.column_stack([qd[:, 2] - qd[:, 0], qd[:, 1], qd[:, 3]])
    np.testing.assert_allclose(power, 50 * u * rates, rtol=1e-12, atol=1e-9)
    work = np.array(s["positive_work"]) + np.array(s["negative_work"])
    np.testing.assert_allclose(work, np.trapezoid(power, st["t"], axis=0), rtol=1e-12)
    assert all(p >= 0 for p in s["positive_work"]) and all(n <= 0 for n in s["negative_work"])
    assert max(s["positive_work"]) > 1.0  # the motors do real work (J) in a 10 m/s stance
    assert 0 < s["friction_coefficient_needed"] < 1
    assert s["peak_torque"] == pytest.approx(np.max(np.abs(u), axis=0).tolist())
    assert s["peak_torque_flight"] == [0.0, 0.0, 0.0]  # the paper's flight: motors off
    assert s["motors"] == ["hip", "stance knee", "swing knee"]

"""The series-elastic robot synchronized by the dynamic extension of the law."""

import json

import numpy as np
import pytest
from scipy.interpolate import interp1d

from biped_slip.control.laws import biped_law
from biped_slip.errors import ParameterError
from biped_slip.robot.com_polar import com_polar
from biped_slip.robot.model import build_biped
from biped_slip.running import simulate_step
from biped_slip.running.single import link_touchdown_state
from biped_slip.sim import simulate_robot_stance


def _series(k=None):
    return build_biped(
        "series",
        stiffness=None if k is None else dict.fromkeys(("hip_spring", "stance_knee_spring", "swing_knee_spring"), k),
    )


def simulate_series_step(biped, gait, **kwargs):
    return simulate_step(biped, gait, law="dynamic-extension", **kwargs)


def _sync_errors(r):
    """|rho - l| and |gamma - alpha| at the stance samples of a step's result, and the samples."""
    st = r.phase(0, 0)
    rel, slip = st["com"] - st["stance_foot"], st["slip_com"] - st["stance_foot"]
    rho, gamma = np.hypot(*rel.T), np.arctan2(-rel[:, 0], rel[:, 1])
    l, alpha = np.hypot(*slip.T), np.arctan2(-slip[:, 0], slip[:, 1])
    return np.abs(rho - l), np.abs(gamma - alpha), st


@pytest.mark.parametrize("k", [None, 3000.0])  # the paper's 200/1000/500 and an ATRIAS-like 3000 N m/rad
def test_series_robot_is_synchronized(k, default_gait):
    d = simulate_series_step(_series(k), default_gait).step_summary()
    assert d["stance_end"] == "takeoff"
    assert d["sync_error"]["rho"] <= 1e-6 and d["sync_error"]["gamma"] <= 1e-6
    assert d["takeoff_time_difference"] <= 1e-6
    assert len(d["spring_deflection_peak"]) == 3 and d["spring_energy_peak"] > 0
    json.loads(json.dumps(d, allow_nan=False))


def test_link_motion_and_spring_torques_are_the_no_spring_robots(default_gait):
    b, g = _series(), default_gait
    r = simulate_series_step(b, g, with_flight=False)
    rs = r.phase(0, 0)
    # the no-spring robot without rotor inertia, from the same link state, under the paper's law
    ns = build_biped("nospring", rotor_inertia=0.0)
    q0, qd0 = ns.to_paper(*link_touchdown_state(b, g))
    p = com_polar(b.model, b.model.createData(), *b.to_pinocchio(rs["q"][0], rs["qd"][0]))
    st = simulate_robot_stance(ns, q0, qd0, [p.rho, p.gamma, p.rho_dot, p.gamma_dot], g.params)
    law = biped_law(ns, g.params)
    u = []
    for i in range(st.t.size):
        law(st.y[:4, i], st.y[4:8, i])
        u.append(law.u.copy())
    u = np.array(u)
    q_ns = np.array([ns.to_paper(st.y[:4, i]) for i in range(st.t.size)])
    keep = rs["t"] <= st.t[-1]
    t = rs["t"][keep]
    np.testing.assert_allclose(rs["q"][keep, :4], interp1d(st.t, q_ns, axis=0, kind="cubic")(t), atol=1e-6)
    # spring torque (in the paper senses q3 - q1, q2, q4) = Kg x the no-spring robot's motor torque
    tau = np.array([b.springs.k * b.springs.deflection(b.to_pinocchio(q)) for q in rs["q"][keep]])
    sense = np.array([1.0, -1.0, 1.0])  # the stance knee's URDF angle is -q2
    np.testing.assert_allclose(
        sense * tau, 50.0 * interp1d(st.t, u, axis=0, kind="cubic")(t), rtol=0, atol=1e-5 * np.max(np.abs(tau))
    )


def test_motor_plan_acceleration_matches_finite_differences_along_the_flow(default_gait):
    from biped_slip.control.pinv import SynchronizationLaw
    from biped_slip.control.series import link_model, plan_motor_angles

    b, g = _series(), default_gait
    ql, vl = link_touchdown_state(b, g)
    plan = plan_motor_angles(b, g.params, ql, vl, duration=0.08)
    links, B = link_model(b)
    law = SynchronizationLaw(links, links.createData(), B, None, g.params)
    index = [2, 1, 3]  # the springs' link joints (hip, stance knee, swing knee) in the link model

    def theta(t):  # theta* from the law at the reference state at time t (no spline)
        z = plan.reference(t)
        law(z[:4], z[4:])
        return z[index] + b.springs.free + (B @ law.u)[index] / b.springs.k

    def d1(t, h):
        return (theta(t + h) - theta(t - h)) / (2 * h)

    def d2(t, h):
        return (theta(t + h) - 2 * theta(t) + theta(t - h)) / h**2

    for t in (0.01, 0.02, 0.035):
        h = 2e-4  # central differences with one Richardson step: fourth order in h
        fd1 = (4 * d1(t, h / 2) - d1(t, h)) / 3
        fd2 = (4 * d2(t, h / 2) - d2(t, h)) / 3
        th, thd, thdd = plan(t)
        np.testing.assert_allclose(th, theta(t), atol=1e-10)
        np.testing.assert_allclose(thd, fd1, rtol=0, atol=1e-6 * np.max(np.abs(thd)))
        np.testing.assert_allclose(thdd, fd2, rtol=0, atol=1e-5 * np.max(np.abs(thdd)))


def test_motors_off_their_target_converge(default_gait):
    r = simulate_series_step(_series(), default_gait, motor_offset=0.01, with_flight=False)
    e_rho, e_gamma, st = _sync_errors(r)
    err = np.maximum(e_rho, e_gamma)
    assert err[0] <= 1e-12  # the links start on the SLIP; the motors 10 mrad off
    assert np.max(err[st["t"] >= 0.01]) <= 1e-4
    assert np.max(err) > 1e-7  # the transient is real


def test_bad_requests_are_clear_errors(default_gait, capsys, tmp_path):
    from biped_slip.cli import main

    with pytest.raises(ParameterError, match="springs in series"):
        simulate_series_step(build_biped("parallel"), default_gait)
    with pytest.raises(ParameterError, match="K > 0"):
        simulate_series_step(_series(0.0), default_gait)
    assert main(["simulate", "--variant", "parallel", "--law", "dynamic-extension", "--out", str(tmp_path)]) == 2
    assert (
        main(
            [
                "simulate",
                "--variant",
                "series",
                "--law",
                "dynamic-extension",
                "--series-stiffness",
                "-5",
                "--out",
                str(tmp_path),
            ]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert "springs in series" in err and "must be > 0" in err and "Traceback" not in err


def test_cli_series(capsys, tmp_path):
    from biped_slip.cli import EXIT_NOT_SYNCHRONIZABLE, main

    assert (
        main(
            [
                "simulate",
                "--variant",
                "series",
                "--law",
                "dynamic-extension",
                "--series-stiffness",
                "3000",
                "--out",
                str(tmp_path),
                "--json",
            ]
        )
        == 0
    )
    d = json.loads(capsys.readouterr().out)
    assert d["synchronizable"] is True and d["law"] == "dynamic-extension"
    assert d["series_stiffness"] == [3000.0] * 3 and len(d["spring_deflection_peak"]) == 3
    assert main(["simulate", "--variant", "series", "--out", str(tmp_path), "--json"]) == EXIT_NOT_SYNCHRONIZABLE
    out, err = capsys.readouterr()
    assert json.loads(out)["synchronizable"] is False and "dynamic-extension" in err

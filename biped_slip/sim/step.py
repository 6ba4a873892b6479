"""One running step of the synchronized robot beside the SLIP (section IV, Fig. 3a).

Touchdown state (IK + minimum-kinetic-energy rates, or a given posture) -> synchronized stance
(:mod:`biped_slip.sim.stance`) -> flight (:mod:`biped_slip.sim.flight`) -> :class:`StepResult`.
Paper coordinates at the boundary (inputs and results); Pinocchio coordinates inside.
"""

from __future__ import annotations

from dataclasses import asdict

import numpy as np
import pinocchio as pin

from ..com_polar import com_polar
from ..control import ControlLaw, biped_law
from ..gait import PeriodicGait, find_periodic_gait
from ..initial_state import InitialStateOptions, initial_state
from ..model import Biped, ground_force
from ..slip import SlipParams, polar_to_cartesian
from .flight import FlightSolution, simulate_robot_flight
from .options import SimulationOptions
from .results import StepResult
from .stance import StanceSolution, simulate_robot_stance


def stance_outputs(biped: Biped, slip: SlipParams, stance: StanceSolution, law: ControlLaw, on_slip_state=None) -> dict:
    """The stance's time series at the solver's samples (paper coordinates, SI units): u and the
    ground force as recorded during the integration (``record=True``), else the law evaluated
    again at the sample (``on_slip_state`` first receives the sample's SLIP state, as in the
    integration); the CoM's polar state from :func:`~biped_slip.com_polar.com_polar` on a data of
    its own (not the law's)."""
    n = biped.n
    N = stance.t.size
    data = biped.model.createData()
    u = np.empty((N, 3))
    grf = np.empty((N, 2))
    com = np.empty((N, 2))
    comv = np.empty((N, 2))
    rho = np.empty(N)
    gamma = np.empty(N)
    power = np.empty((N, 3))
    q_pap = np.empty((N, n))
    qd_pap = np.empty((N, n))
    for i in range(N):
        y = stance.y[:, i]
        q, v = y[:n], y[n : 2 * n]
        known = stance.law_outputs(i)
        if known is None:  # not recorded (or an event's interpolated state): evaluate the law there
            if on_slip_state is not None:
                on_slip_state(y[2 * n :])
            law(q, v, float(stance.t[i]))
            known = (law.u, law.com_acceleration)
        u[i], grf[i] = known[0], ground_force(biped.total_mass, known[1])
        p = com_polar(biped.model, data, q, v)
        com[i], comv[i], rho[i], gamma[i] = p.com, p.com_velocity, p.rho, p.gamma
        power[i] = u[i] * (biped.B.T @ v)  # u_i times its rotor speed Kg * (relative rate)
        q_pap[i], qd_pap[i] = biped.to_paper(q, v)
    return dict(
        t=stance.t,
        q=q_pap,
        qd=qd_pap,
        u=u,
        joint_torque=u * biped.gear_ratio,
        motor_power=power,
        grf=grf,
        com=com,
        com_velocity=comv,
        rho=rho,
        gamma=gamma,
        slip_state=stance.y[2 * n :].T.copy(),
    )


def flight_outputs(biped: Biped, flight: FlightSolution) -> dict:
    """The flight's time series (paper coordinates): foot A, q, qd and the CoM in the world."""
    nf = biped.flight_model.nv
    data = biped.flight_model.createData()
    K = flight.t.size
    q = np.empty((K, biped.n))
    qd = np.empty((K, biped.n))
    foot = np.empty((K, 2))
    com = np.empty((K, 2))
    for i in range(K):
        qf, vf = flight.y[:nf, i], flight.y[nf : 2 * nf, i]
        foot[i], _, q[i], qd[i] = biped.flight_to_paper(qf, vf)
        com[i] = pin.centerOfMass(biped.flight_model, data, qf)[:2]
    return dict(t_flight=flight.t, q_flight=q, qd_flight=qd, foot_flight=foot, com_flight=com)


def slip_stance_end(stance: StanceSolution) -> float:
    """When the SLIP's stance ended [s]: its own take-off (which may be at t = 0.0), or the
    robot's last sample when the SLIP did not take off."""
    return float(stance.t[-1]) if stance.slip_takeoff_time is None else float(stance.slip_takeoff_time)


def ballistic(state, dt: float, gravity: float) -> np.ndarray:
    """A CoM state [x, y, vx, vy] carried ``dt`` [s] along its parabola."""
    x, y, vx, vy = state
    return np.array([x + vx * dt, y + vy * dt - 0.5 * gravity * dt * dt, vx, vy - gravity * dt])


def simulate_robot_step(
    biped: Biped,
    gait: PeriodicGait | None = None,
    q0=None,
    options: SimulationOptions = SimulationOptions(),
    initial: InitialStateOptions = InitialStateOptions(),
    law: ControlLaw | None = None,
    with_flight: bool = True,
) -> StepResult:
    """Simulate one running step of ``biped`` synchronized with the SLIP gait ``gait``.

    Parameters
    ----------
    gait : the periodic SLIP gait (default: :func:`find_periodic_gait` at 10 m/s, 0.33 rad).
    q0 : explicit touchdown posture (paper coordinates) instead of the IK; the SLIP then starts
        from the robot's own CoM position, with the gait's CoM velocity.
    law : the stance's control law (a :class:`~biped_slip.control.ControlLaw`); default the
        paper's, :func:`~biped_slip.control.biped_law`.
    with_flight : also simulate the flight phase (motors off).

    Raises
    ------
    SynchronizationImpossible : series variant (B' = 0).
    UnreachableError : no posture reaches the SLIP's CoM at touchdown.
    """
    gait = gait or find_periodic_gait()
    slip = gait.params
    slip_td = np.array([slip.leg_length, *gait.section_state])
    explicit_q0 = q0 is not None
    q0, qd0 = initial_state(biped, slip_td, slip, q0, initial)
    if explicit_q0:
        # the SLIP starts from the robot's own CoM state, so both start together
        p = com_polar(biped.model, biped.model.createData(), *biped.to_pinocchio(q0, qd0))
        slip_td = np.array([p.rho, p.gamma, p.rho_dot, p.gamma_dot])
    law = biped_law(biped, slip) if law is None else law
    return step_from_state(biped, gait, q0, qd0, slip_td, law, options, with_flight)


def step_from_state(
    biped: Biped,
    gait: PeriodicGait,
    q0,
    qd0,
    slip_td,
    law: ControlLaw,
    options: SimulationOptions = SimulationOptions(),
    with_flight: bool = True,
) -> StepResult:
    """One step from a given touchdown state: the robot at (q0, qd0) (paper coordinates), the SLIP
    at ``slip_td`` = [l, alpha, l_dot, alpha_dot], the stance driven by ``law``."""
    slip = gait.params
    stance = simulate_robot_stance(biped, q0, qd0, slip_td, slip, options, law)
    out = stance_outputs(biped, slip, stance, law)
    n = biped.n
    events = list(stance.events)
    slip_stance_t = stance.t[stance.t <= slip_stance_end(stance)]
    slip_stance_xy = polar_to_cartesian(*stance.y[2 * n :, : slip_stance_t.size]).T
    empty2 = np.zeros((0, 2))
    flight = dict(
        t_flight=np.zeros(0),
        q_flight=np.zeros((0, n)),
        qd_flight=np.zeros((0, n)),
        foot_flight=empty2,
        com_flight=empty2,
    )
    slip_t, slip_xy = slip_stance_t, slip_stance_xy
    flight_end, nfev, flight_ode = "not_simulated", stance.nfev, None
    if with_flight and stance.end == "takeoff":
        qe, ve = stance.y[:n, -1], stance.y[n : 2 * n, -1]
        # the SLIP's flight starts at its own take-off; bring it to the robot's take-off time
        slip_c = ballistic(
            polar_to_cartesian(*stance.slip_takeoff_state), stance.t[-1] - stance.slip_takeoff_time, slip.gravity
        )
        fl = simulate_robot_flight(
            biped, *biped.stance_to_flight(qe, ve), slip_c, slip, gait.touchdown_angle, options, t0=float(stance.t[-1])
        )
        flight = flight_outputs(biped, fl)
        slip_t = np.concatenate([slip_stance_t, fl.slip_t[1:]])
        slip_xy = np.vstack([slip_stance_xy, fl.slip_y[:, 1:].T])
        events += fl.events
        flight_end, nfev, flight_ode = fl.end, nfev + fl.nfev, fl.ode
    events.sort(key=lambda e: e.time)
    return StepResult(
        variant=biped.variant,
        rotor_inertia=biped.rotor_inertia,
        gear_ratio=biped.gear_ratio,
        gait=gait.to_dict(),
        options=asdict(options),
        events=events,
        slip_t=slip_t,
        slip=slip_xy,
        q0=q0,
        qd0=qd0,
        stance_end=stance.end,
        flight_end=flight_end,
        nfev=nfev,
        stance_ode=stance.ode,
        flight_ode=flight_ode,
        **out,
        **flight,
    )

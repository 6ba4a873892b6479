"""A swing shaped for ground the controller does not see (``RunOptions.swing`` "clearance").

The plain flight plan (:func:`~biped_slip.running.planning.plan_flight`) brings the landing foot to
rest on its landing point at touchdown, but on its way it skims the ground: at 10 m/s it is below
7 cm for the last 35 % of the flight, still moving at 18 m/s, so a blind 7 cm step up meets it at
that speed (1.9 kJ of kinetic energy lost in the impact, and the run falls). The clearance swing
keeps the foot high until it is nearly over its landing point and brings it down nearly vertically
and slowly: the speed at which a ground h higher would meet it, for h in :data:`MEET_HEIGHTS`,
drops from 9.6 to 22.5 m/s to 3.4 to 5.3 m/s on the parallel robot, and from 8.7 to 20.4 m/s to 3.0
to 3.2 m/s on the one without springs (the stored shapes).

The swing is a shape added to every flight's plan: a bump on each shape coordinate but the
orientation motor's, and :data:`~biped_slip.running.planning.FIT_TERMS` shape terms per coordinate
(:class:`~biped_slip.control.plans.QuinticPlan`'s ``terms``); they vanish with their first two
derivatives at take-off and at touchdown, so every flight keeps its end states (the torques stay
continuous across both) and the orientation motor's bump still closes the orientation. A shape is
found on a run's first flight (Nelder-Mead, :func:`shape_swing`): it minimizes the largest meeting
speed (from :data:`SPEED_FROM` up) plus :data:`DISTANCE_WEIGHT` times the largest horizontal
distance of a meeting point from the landing point, subject to: the predicted flight torques at
most ``torque_factor`` times the plain plan's, the landing foot above ``clearance`` until its last
descent and never below its landing height before touchdown, and the trailing foot never below
the ground it left. The shapes of the robustness study's gaits are stored (:func:`gait_swing`,
:func:`~biped_slip.studies.swing_store.store_swing`), so that every machine and every run path flies the same one. A flight whose shaped plan would
put a foot below its ground (one far from the flight the shape was found on: after an impact, or
planned anew from mid-flight after a push) flies its plain plan (:func:`swing_is_clear`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..control.orientation import close_orientation
from ..control.plans import QuinticPlan
from ..control.prediction import predict_feet, predict_flight_torques
from ..robot.model import Biped

#: [m] the heights above the landing point at which a higher ground would meet the foot: the
#: meeting points' distance from the landing point is scored at all, their speed from
#: :data:`SPEED_FROM` on (lower, the foot is nearly down and slow in any swing).
MEET_HEIGHTS = (0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09)
SPEED_FROM = 0.03
#: [m/s per m] the weight of a meeting point's horizontal distance from the landing point.
DISTANCE_WEIGHT = 20.0
#: the predicted flight's samples in the search.
SAMPLES = 301
#: the Nelder-Mead iterations of :func:`shape_swing` at most.
MAX_ITERATIONS = 600
#: [m] how far below its reference a foot may dip and still count as clear (numerical noise).
CLEAR_TOLERANCE = 1e-4
#: [m] the clearance a shape is found at where none is given (the stored ones: 0.10 m for the
#: parallel robot, 0.12 m for the one without springs, the clearances whose shapes survive a blind
#: 7 cm step up; at 0.12 m the parallel robot's foot dips under 7 cm and rises again before its last
#: descent, and trips on the step's face).
DEFAULT_CLEARANCE = 0.10
#: shape terms per coordinate (as the limit fit's, :data:`~biped_slip.running.planning.FIT_TERMS`).
TERMS = 2


@dataclass(frozen=True)
class SwingShape:
    """A swing shape and what it does on the flight it was found on (SI units).

    bump : (m,) [rad] added to a plan's bump on every shape coordinate (the orientation motor's is
    then the closure's); terms : (TERMS, m) [rad] the shape terms; meet_speeds, plain_meet_speeds :
    [m/s] the landing foot's speed where a ground :data:`MEET_HEIGHTS` higher would meet it, shaped
    and plain; meet_distances : [m] those meeting points' horizontal distance before the landing
    point (shaped); peak_torque, plain_peak_torque : [N m] the largest predicted motor torque of
    the flight, shaped and plain; evaluations : the flights predicted in the search; qf, vf : the
    take-off state (flight model) it was found on; stored : read from ``swing_shapes.json`` (False:
    found by this run); clearance : [m] the clearance it was found at (None: not recorded)."""

    bump: np.ndarray
    terms: np.ndarray
    meet_speeds: tuple
    plain_meet_speeds: tuple
    meet_distances: tuple
    peak_torque: float
    plain_peak_torque: float
    evaluations: int
    qf: tuple = ()
    vf: tuple = ()
    stored: bool = False
    clearance: float | None = None

    def apply(self, plan: QuinticPlan, orientation_coordinate: int) -> QuinticPlan:
        """``plan`` with this swing (the orientation coordinate's bump left as it was)."""
        bump = np.array(plan.bump, float)
        free = np.arange(bump.size) != orientation_coordinate
        bump[free] += self.bump[free]
        return plan.with_bump(bump).with_terms(self.terms)

    def to_dict(self) -> dict:
        return {
            "bump": self.bump.tolist(),
            "terms": self.terms.tolist(),
            "qf": list(self.qf),
            "vf": list(self.vf),
            "meet_heights": list(MEET_HEIGHTS),
            "meet_speeds": list(self.meet_speeds),
            "plain_meet_speeds": list(self.plain_meet_speeds),
            "meet_distances": list(self.meet_distances),
            "peak_torque": self.peak_torque,
            "plain_peak_torque": self.plain_peak_torque,
            "evaluations": self.evaluations,
            "stored": self.stored,
            "clearance": self.clearance,
        }


def swing_from_dict(data: dict) -> SwingShape:
    """The stored :class:`SwingShape` of :meth:`SwingShape.to_dict` (an entry of the store)."""
    return SwingShape(
        np.array(data["bump"], float),
        np.array(data["terms"], float),
        tuple(data["meet_speeds"]),
        tuple(data["plain_meet_speeds"]),
        tuple(data["meet_distances"]),
        float(data["peak_torque"]),
        float(data["plain_peak_torque"]),
        int(data["evaluations"]),
        tuple(data["qf"]),
        tuple(data["vf"]),
        stored=True,
        clearance=data.get("clearance"),
    )


def meetings(t, landing, heights=MEET_HEIGHTS):
    """For each height h [m] above the landing point: the sample where the landing foot last comes
    down through h (a ground h higher meets it there), its speed [m/s] and its horizontal distance
    [m] before the landing point. Returns (indices, speeds, distances)."""
    velocity = np.gradient(landing, t, axis=0)
    y = landing[:, 1] - landing[-1, 1]
    index = []
    for h in heights:
        above = np.flatnonzero(y > h)
        index.append(int(above[-1]) + 1 if above.size else 0)
    index = np.array(index)
    return index, np.hypot(*velocity[index].T), landing[-1, 0] - landing[index, 0]


def _dips(landing, trailing, floor: float) -> tuple[float, float]:
    """[m] how deep the landing foot goes below its landing height before touchdown, and the
    trailing foot below ``floor`` after take-off (negative: they stay above)."""
    return float(landing[-1, 1] - landing[:-1, 1].min()), float(floor - trailing[1:, 1].min())


def _clearance_miss(landing, trailing, clearance: float) -> float:
    """[m] how far the feet break the swing's constraints (0: none): the landing foot below
    ``clearance`` before its last descent through it or below its landing height before touchdown,
    the trailing foot below the height it left."""
    y = landing[:, 1] - landing[-1, 1]
    above = np.flatnonzero(y > clearance)
    early = y[: above[-1]] if above.size else y[:0]
    miss = max(0.0, clearance - float(early.min())) if early.size else 0.0
    landing_dip, trailing_dip = _dips(landing, trailing, float(trailing[0, 1]))
    return miss + max(0.0, landing_dip) + max(0.0, trailing_dip)


def swing_is_clear(
    model: Biped, plan: QuinticPlan, qf, vf, ground_height: float = -np.inf, samples: int = SAMPLES
) -> bool:
    """Whether ``plan`` keeps the landing foot above its landing height until touchdown and the
    trailing foot above the height it starts at or ``ground_height`` [m], whichever is lower (a
    plan from mid-flight, after a push: the trailing foot may come down toward the ground), within
    :data:`CLEAR_TOLERANCE`."""
    _, landing, trailing, _ = predict_feet(model, plan, qf, vf, samples)
    landing_dip, trailing_dip = _dips(landing, trailing, min(float(trailing[0, 1]), ground_height))
    return landing_dip < CLEAR_TOLERANCE and trailing_dip < CLEAR_TOLERANCE


def shape_swing(
    model: Biped,
    plan: QuinticPlan,
    qf,
    vf,
    theta_target: float,
    angular_momentum: float,
    orientation_coordinate: int,
    torque_factor: float = 3.0,
    clearance: float = DEFAULT_CLEARANCE,
    maxiter: int | None = None,
) -> SwingShape:
    """The swing shape for the flight of the closed plain ``plan`` from the take-off state (qf, vf)
    on the model's model (``theta_target`` [rad] the touchdown orientation, ``angular_momentum``
    [kg m^2/s] its H_G, ``orientation_coordinate`` the shape coordinate whose bump closes it). See
    the module's docstring for the objective and the constraints; ``maxiter``: the Nelder-Mead
    iterations at most (None: :data:`MAX_ITERATIONS`)."""
    from scipy.optimize import minimize

    m = plan.bump.size
    free = np.arange(m) != orientation_coordinate  # the closure sets the orientation coordinate's bump

    def unpack(p):
        bump = np.zeros(m)
        bump[free] = p[: m - 1]
        return bump, np.reshape(p[m - 1 :], (TERMS, m))

    def shaped(p):
        swing = SwingShape(*unpack(p), (), (), (), 0.0, 0.0, 0)
        candidate = swing.apply(plan, orientation_coordinate)
        return close_orientation(model, candidate, float(qf[2]), angular_momentum, theta_target, orientation_coordinate)

    def score(candidate):
        t, landing, trailing, _ = predict_feet(model, candidate, qf, vf, SAMPLES)
        _, speeds, distances = meetings(t, landing)
        torque = float(np.max(np.abs(predict_flight_torques(model, candidate, qf, vf)[1])))
        return speeds, distances, torque, _clearance_miss(landing, trailing, clearance)

    plain_speeds, _, plain_torque, _ = score(plan)
    scored = np.array(MEET_HEIGHTS) >= SPEED_FROM - 1e-12
    x0 = np.zeros(m - 1 + TERMS * m)
    best: dict = {"value": np.inf, "p": x0, "n": 0}

    def cost(p):
        p = np.array(p)
        best["n"] += 1
        candidate, miss = shaped(p)
        speeds, distances, torque, broken = score(candidate)
        value = (
            float(np.max(speeds[scored]))
            + DISTANCE_WEIGHT * float(np.max(np.abs(distances)))
            + 100.0 * max(torque / plain_torque - torque_factor, 0.0)
            + 1000.0 * (abs(miss) + broken)
        )
        if value < best["value"]:
            best.update(value=value, p=p, speeds=speeds, distances=distances, torque=torque)
        return value

    simplex = np.vstack([x0] + [x0 + 0.3 * e for e in np.eye(x0.size)])
    maxiter = MAX_ITERATIONS if maxiter is None else maxiter
    minimize(cost, x0, method="Nelder-Mead", options={"maxiter": maxiter, "initial_simplex": simplex})
    bump, terms = unpack(best["p"])
    return SwingShape(
        bump,
        terms.copy(),
        tuple(float(v) for v in best["speeds"]),
        tuple(float(v) for v in plain_speeds),
        tuple(float(v) for v in best["distances"]),
        float(best["torque"]),
        plain_torque,
        int(best["n"]),
        tuple(float(x) for x in qf),
        tuple(float(x) for x in vf),
    )


#: The stored swing shapes (:func:`gait_swing`), found by :func:`~biped_slip.studies.swing_store.store_swing`.
STORE = "swing_shapes.json"


def _robot_digest(biped: Biped) -> str:
    """A digest of the robot: its summary, with its URDF and SRDF files by their contents (their
    paths differ between installs)."""
    import hashlib
    import json
    from pathlib import Path

    summary = dict(biped.summary())
    for key in ("urdf", "srdf"):
        if isinstance(summary.get(key), str) and Path(summary[key]).is_file():
            summary[key] = hashlib.sha256(Path(summary[key]).read_bytes()).hexdigest()
    return hashlib.sha256(json.dumps(summary, sort_keys=True).encode()).hexdigest()[:16]


def _store_path():
    from importlib.resources import files

    return files("biped_slip").joinpath(STORE)


def _entry_matches(entry: dict, digest: str, torque_factor: float, clearance: float | None) -> bool:
    """Whether a stored ``entry`` is the robot's (``digest``) with these options (``clearance`` None:
    any)."""
    return (
        entry["robot"] == digest
        and entry["torque_factor"] == torque_factor
        and (clearance is None or entry["clearance"] == clearance)
    )


def gait_swing(
    biped: Biped,
    speed: float,
    touchdown_angle: float,
    torque_factor: float,
    clearance: float | None,
    by_default: bool = False,
):
    """The stored swing shape of this robot at the gait of ``speed`` [m/s] and ``touchdown_angle``
    [rad] with these options (``clearance`` None: at any clearance), found on that gait's first
    flight; None where none is stored, or, ``by_default``, where the stored one is not flown by
    default (its entry's ``default`` false: the robustness study found the fold swing surviving as
    much or more there). A run of that gait flies it whatever its own first take-off (the shape is
    added to every flight's plan, each from its own take-off)."""
    import json

    digest = _robot_digest(biped)
    for entry in json.loads(_store_path().read_text())["shapes"]:
        if _entry_matches(entry, digest, torque_factor, clearance) and _same_gait(entry, speed, touchdown_angle):
            return swing_from_dict(entry) if entry["default"] or not by_default else None
    return None


def _same_gait(entry: dict, speed: float, touchdown_angle: float) -> bool:
    return bool(np.isclose(entry["speed"], speed, rtol=0, atol=1e-9)) and bool(
        np.isclose(entry["touchdown_angle"], touchdown_angle, rtol=0, atol=1e-9)
    )

"""Pushes: horizontal impulses on the hip, each at a time of the run."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..defaults import MAX_PUSH_SPEED
from ..errors import ParameterError
from ..robot.dynamics import frame_motion
from .ground import colon_pairs


@dataclass(frozen=True)
class Push:
    """A horizontal impulse ``impulse`` [N s] (positive forward) on the hip at ``time`` [s] from the
    run's start. The robot's velocity jumps by M^-1 J_hip^T p (in stance the stance foot stays
    pinned, so the ground takes its share of the impulse)."""

    time: float
    impulse: float

    def __post_init__(self):
        if not (math.isfinite(self.time) and self.time >= 0):
            raise ParameterError(f"push time {self.time!r} s: it must be finite and >= 0")
        if not math.isfinite(self.impulse):
            raise ParameterError(f"push impulse {self.impulse!r} N s: it must be finite")

    def to_dict(self) -> dict:
        return {"time": self.time, "impulse": self.impulse}


def parse_pushes(specs) -> tuple[Push, ...]:
    """Pushes from ``T:IMPULSE`` strings ([s]:[N s]; each may list several, comma-separated),
    sorted by time."""
    meaning = "--push is T:IMPULSE, a time [s] and a horizontal impulse [N s] on the hip"
    pushes = [Push(t, p) for spec in specs or () for t, p in colon_pairs(spec, meaning)]
    return tuple(sorted(pushes, key=lambda p: p.time))


def pushed_velocity(model, q, v, frame_id: int, impulse: float):
    """The velocity just after a horizontal ``impulse`` [N s] on frame ``frame_id`` of the Pinocchio
    ``model`` at (q, v): v + M^-1 J^T (impulse, 0). On a stance model (the foot a pinned joint) the
    ground's impulse at the foot is the constraint's, implicit in M."""
    import numpy as np
    import pinocchio as pin

    d = model.createData()
    _, _, J = frame_motion(model, d, frame_id, q)
    M = pin.crba(model, d, q)
    M = np.triu(M) + np.triu(M, 1).T
    return np.asarray(v, float) + np.linalg.solve(M, J.T @ np.array([float(impulse), 0.0]))


def pushes_between(pushes, start: float, end: float) -> list:
    """The pushes with start <= time < end [s]."""
    return [p for p in pushes if start <= p.time < end]


def check_pushes(pushes, mass: float | None = None) -> tuple:
    """``pushes`` as a tuple of :class:`Push`, sorted by time; with the robot's ``mass`` [kg], each
    checked to change its speed by at most :data:`~biped_slip.defaults.MAX_PUSH_SPEED`."""
    pushes = tuple(pushes or ())
    if not all(isinstance(p, Push) for p in pushes):
        raise ParameterError(f"pushes = {pushes!r}: biped_slip.terrain.Push records")
    for p in pushes:
        if mass is not None and abs(p.impulse) > MAX_PUSH_SPEED * mass:
            raise ParameterError(
                f"push {p.impulse:g} N s at {p.time:g} s: it would change the {mass:g} kg robot's speed by "
                f"{abs(p.impulse) / mass:.3g} m/s; a push takes at most {MAX_PUSH_SPEED:g} m/s "
                f"({MAX_PUSH_SPEED * mass:g} N s)"
            )
    return tuple(sorted(pushes, key=lambda p: p.time))

"""Events of the simulated phases: named records for ``solve_ivp`` and what they report.

An :class:`EventSpec` is the event function together with its name, whether it ends the phase
(``terminal``), the crossing direction it watches and whether a state that already violates it
at the phase's start ends the phase at once. ``solve_ivp`` reads ``terminal`` and ``direction``
from the record itself, so names and functions can never get out of step. An :class:`Event` is
one occurrence: name, time, phase.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

#: Every event a phase can report, with what it means.
EVENTS = {
    "takeoff": "the robot's normal ground force reached zero as the SLIP leg unloaded",
    "slip_takeoff": "the SLIP leg reached its free length (l = l0, l_dot > 0)",
    "normal_force_negative": "the robot's normal ground force reached zero before the SLIP leg unloaded",
    "swing_foot_scuff": "the swing foot touched the ground during stance",
    "stance_knee_hyperextension": "the stance knee extended past straight (q2 > 0)",
    "swing_knee_hyperextension": "the swing knee extended past straight (q4 > 0)",
    "b_prime_ill_conditioned": "B' became ill-conditioned (condition number above the limit)",
    "non_finite_state": "the state or its derivative became non-finite",
    "stance_time_limit": "stance did not end within the time limit",
    "robot_touchdown": "the robot's swing foot reached the ground (end of flight)",
    "slip_touchdown": "the SLIP leg, at its touchdown angle, reached the ground",
    "stance_foot_below_ground": "the robot's trailing foot dipped 1 mm below the ground in flight",
    "flight_time_limit": "the robot did not touch down within the time limit",
    "planned_touchdown": "the flight reached the SLIP's touchdown time, where the plan lands the swing foot",
    "landing_foot_late": "at the planned touchdown time the landing foot was still above the ground",
    "push": "a push on the hip (the step's record ends there; the next starts from the pushed state)",
    "landing_foot_tripped": "the landing foot met a step's face (the ground rose above it)",
    "orientation_not_closed": "no flight plan closes the orientation at touchdown (landing with an impact)",
}


@dataclass(frozen=True)
class EventSpec:
    """One event function for ``solve_ivp``: it fires where ``function(t, y)`` crosses zero.

    terminal : the phase ends there.  direction : -1 (falling through zero), +1 or 0 (both).
    check_at_start : a negative value at the phase's start ends the phase at t = 0 (terminal
    events only; off where a negative start value means something else).
    """

    name: str
    function: Callable[[float, np.ndarray], float]
    terminal: bool = True
    direction: float = -1.0
    check_at_start: bool = True

    def __post_init__(self):
        if self.name not in EVENTS:
            raise KeyError(f"unknown event {self.name!r}; events: {', '.join(EVENTS)}")

    def __call__(self, t, y) -> float:
        return self.function(t, y)


@dataclass(frozen=True)
class Event:
    """An event that happened: its name, time [s] from the step's touchdown and phase."""

    name: str
    time: float
    phase: str  # "stance" or "flight"

    @property
    def description(self) -> str:
        return EVENTS[self.name]


def violated_at_start(specs, t0: float, y0: np.ndarray) -> EventSpec | None:
    """The first terminal event (in order) whose condition the start state already violates."""
    for spec in specs:
        if spec.terminal and spec.check_at_start and spec(t0, y0) < 0:
            return spec
    return None


def occurrences(specs, sol, phase: str) -> list[Event]:
    """Every event ``solve_ivp`` located, as :class:`Event` records."""
    return [Event(spec.name, float(t), phase) for spec, times in zip(specs, sol.t_events) for t in times]


def first_time(specs, sol, name: str):
    """(time, state) of the first occurrence of event ``name``, or (None, None)."""
    for spec, times, states in zip(specs, sol.t_events, sol.y_events):
        if spec.name == name and len(times):
            return float(times[0]), states[0]
    return None, None

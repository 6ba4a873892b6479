"""Playback of a result: the robot and the SLIP at any time, for meshcat (:mod:`biped_slip.viz.meshcat`) and
GIFs (:mod:`biped_slip.viz.gif`). One class for a step and for a run.

Within a phase the samples are interpolated; across a phase change (where a touchdown swaps the
legs' labels) the nearest sample is taken, never a blend of two labellings. A single step's SLIP
flies on to its own touchdown after the robot has landed: the robot then holds its last sample.
"""

from __future__ import annotations

import numpy as np


class Playback:
    """Samples a :class:`~biped_slip.running.result.Result` at any time [s] from its start.

    Attributes
    ----------
    duration : [s] until the later of the robot's and the SLIP's last sample.
    robot_com, slip_com : (N, 2), (M, 2) the two CoM paths [m] (traces).
    follow : whether a camera should follow the robot (a run is long; one step fits the view).
    """

    def __init__(self, result):
        a = result.arrays
        self.result = result
        self.t0 = float(a["t"][0])
        self.t = a["t"] - self.t0
        self.slip_t = a["slip_t"] - self.t0
        self.duration = float(max(self.t[-1], self.slip_t[-1] if self.slip_t.size else 0.0))
        self.robot_com, self.slip_com = a["com"], a["slip"][:, :2]
        self.follow = result.kind == "run"
        self._segment = a["step"].astype(np.int64) * 2 + a["phase"]
        self._slip_segment = np.r_[0, np.cumsum(np.diff(a["slip_phase"].astype(int)) != 0)]

    @staticmethod
    def _at(t, times, values, segment):
        i = int(np.clip(np.searchsorted(times, t), 1, times.size - 1)) if times.size > 1 else 0
        if times.size < 2:
            return values[0]
        if segment[i] != segment[i - 1] or times[i] == times[i - 1]:
            return values[i] if t >= times[i] else values[i - 1]
        w = min(max((t - times[i - 1]) / (times[i] - times[i - 1]), 0.0), 1.0)
        return (1 - w) * values[i - 1] + w * values[i]

    def robot(self, t):
        """(stance foot A position [m], paper q [rad], ground force [N]) at time ``t`` [s]."""
        a, seg = self.result.arrays, self._segment
        t = min(t, float(self.t[-1]))
        return (
            self._at(t, self.t, a["stance_foot"], seg),
            self._at(t, self.t, a["q"], seg),
            self._at(t, self.t, a["grf"], seg),
        )

    def slip(self, t):
        """(the SLIP's foot, its CoM) [m] at time ``t`` [s]."""
        a, seg = self.result.arrays, self._slip_segment
        t = min(t, float(self.slip_t[-1]))
        return self._at(t, self.slip_t, a["slip_foot"], seg), self._at(t, self.slip_t, a["slip"][:, :2], seg)

    def camera_x(self, t) -> float:
        """[m] the robot's CoM x at ``t``: where a following camera looks."""
        return float(self._at(min(t, float(self.t[-1])), self.t, self.result.arrays["com"], self._segment)[0])

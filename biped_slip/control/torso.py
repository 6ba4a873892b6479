"""The torso task: the torso pitch follows a PD toward its reference, in the null space of B'.

A robot with a torso (four motors) has B' = J M^-1 B of shape 2 x 4: the CoM's polar accelerations
use two directions of u and leave two. The torso pitch theta_T (absolute, from the vertical) is a
sum of joint angles on the chain from the stance foot to the torso, theta_T = r . q, so

    theta_T_ddot = r M^-1 (B u - h) = b_T u + f_T.

Task priority: the CoM follows the SLIP exactly (first, u0 = pinv(B') (C' - D^-1 C)); the torso
follows theta_T_ddot* = -w^2 (theta_T - theta_ref) - 2 zeta w theta_T_dot (second) with
u = u0 + N z, N an orthonormal basis of B''s null space and z the least-norm solution of
(b_T N) z = theta_T_ddot* - f_T - b_T u0; the last direction of u is spent by the allocation
(least norm: u is then the least-norm u that meets both tasks). Where b_T N is (nearly) zero the
torso cannot be moved without moving the CoM: the CoM task is kept, the torso task dropped, and
:attr:`TorsoTaskState.reachable` says so; :attr:`TorsoTaskState.condition` is ``norm(b_T N) / norm(b_T)``
(1: the torso is free of the CoM task, 0: it is not reachable at all).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..robot.records import TorsoTask
from .allocation import null_basis

__all__ = ["TorsoTask", "TorsoLawTask", "TorsoTaskState", "TORSO_CONDITION_TOLERANCE"]

#: Below this ``norm(b_T N) / norm(b_T)`` the torso task is taken as unreachable in the null space.
TORSO_CONDITION_TOLERANCE = 1e-6


@dataclass
class TorsoTaskState:
    """What the torso task did at the last evaluation: the pitch [rad], its rate [rad/s], the
    condition ``norm(b_T N) / norm(b_T)`` and whether the task was met."""

    pitch: float = 0.0
    pitch_rate: float = 0.0
    condition: float = 1.0
    reachable: bool = True


class TorsoLawTask:
    """The torso task of one model (the law calls :meth:`apply` at each evaluation)."""

    def __init__(self, row: np.ndarray, task: TorsoTask, nu: int):
        self.row = np.asarray(row, float)
        self.task = task
        self.kp, self.kd = task.frequency**2, 2.0 * task.damping * task.frequency
        self.nu = nu
        self.state = TorsoTaskState()
        self.b = np.zeros(nu)

    def apply(self, u, br, bg, MinvBh: np.ndarray, q, v) -> list:
        """u0 (the CoM task's least-norm torques) plus the torso task in B''s null space."""
        nu = self.nu
        bt_h = self.row @ MinvBh  # [b_T | r M^-1 h]
        bt, f_t = bt_h[:nu], -float(bt_h[nu])
        pitch, rate = float(self.row @ q), float(self.row @ v)
        desired = -self.kp * (pitch - self.task.pitch) - self.kd * rate
        N = null_basis(np.array([br, bg]))
        a = bt @ N
        norm_b = float(np.linalg.norm(bt))
        cond = float(np.linalg.norm(a)) / norm_b if norm_b > 0 else 0.0
        self.b = bt
        self.state = TorsoTaskState(pitch, rate, cond, cond > TORSO_CONDITION_TOLERANCE)
        if not self.state.reachable:
            return list(u)
        u0 = np.asarray(u, float)
        z = a * ((desired - f_t - float(bt @ u0)) / float(a @ a))
        return (u0 + N @ z).tolist()

"""Store the clearance swing's shapes (a developer's tool: it rewrites the package's
``swing_shapes.json``): ``python -m biped_slip.studies.swing_store VARIANT [CLEARANCE [SPEED ANGLE]]``
finds the shape of a robot's default run at a gait (its first flight) and stores it, so every run
path and every machine flies the same one (:func:`biped_slip.running.swing.gait_swing`)."""

from __future__ import annotations

import json

from ..robot.model import build_biped
from ..running.options import RunOptions
from ..running.runs import run
from ..running.swing import DEFAULT_CLEARANCE, _entry_matches, _robot_digest, _same_gait, _store_path
from ..template.gait import find_periodic_gait


def store_swing(
    variant: str = "parallel",
    speed: float = 10.0,
    touchdown_angle: float = 0.33,
    torque_factor: float = 3.0,
    clearance: float = DEFAULT_CLEARANCE,
    default: bool | None = None,
) -> dict:
    """Find the swing shape of ``variant``'s default run at ``speed`` [m/s] and ``touchdown_angle``
    [rad] (its first flight) and store it in ``swing_shapes.json`` (replacing any stored for the
    same robot, options and gait); ``default``: the "auto" swing flies it on a rough world (set it
    where the robustness study shows it surviving more than the fold; None: the replaced entry's,
    False for a new one). Returns the entry. A developer's tool: the file is part of the package."""
    biped = build_biped(variant)
    gait = find_periodic_gait(speed, touchdown_angle=touchdown_angle)
    options = RunOptions(swing="clearance", swing_torque_factor=torque_factor, swing_clearance=clearance)
    path = _store_path()
    data = json.loads(path.read_text())
    digest = _robot_digest(biped)
    same = [
        _entry_matches(e, digest, torque_factor, clearance) and _same_gait(e, speed, touchdown_angle)
        for e in data["shapes"]
    ]
    kept = [e for e, s in zip(data["shapes"], same) if not s]
    if default is None:
        default = any(e["default"] for e, s in zip(data["shapes"], same) if s)
    path.write_text(json.dumps({**data, "shapes": kept}, indent=1) + "\n")  # so the run finds it anew
    found = run(biped, gait, steps=1, options=options).extra["swing"]
    found.pop("stored")
    found.pop("clearance")
    entry = {
        "robot": digest,
        "variant": variant,
        "speed": speed,
        "touchdown_angle": touchdown_angle,
        "torque_factor": torque_factor,
        "clearance": clearance,
        "default": default,
        **found,
    }
    path.write_text(json.dumps({**data, "shapes": [*kept, entry]}, indent=1) + "\n")
    return entry


if __name__ == "__main__":  # python -m biped_slip.studies.swing_store VARIANT [CLEARANCE [SPEED ANGLE]]
    import sys

    args = sys.argv[1:] or ["parallel"]
    clearance = float(args[1]) if len(args) > 1 else DEFAULT_CLEARANCE
    gait = {"speed": float(args[2]), "touchdown_angle": float(args[3])} if len(args) > 3 else {}
    print(store_swing(args[0], clearance=clearance, **gait)["meet_speeds"])

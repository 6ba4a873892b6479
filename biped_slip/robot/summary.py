"""The JSON-ready description of a built robot (``biped-slip model --json``)."""

from __future__ import annotations

from .description import coordinate_expression


def robot_summary(biped) -> dict:
    """A JSON-ready description of the robot (paper coordinates)."""
    arm = {}
    for j in biped.description.joints:
        jid = biped.model.getJointId(j)
        arm[j] = float(biped.model.armature[biped.model.joints[jid].idx_v])
    names = biped.coordinate_names
    springs = []
    for s, k in zip(biped.description.springs, biped.springs.k):
        link, sense = coordinate_expression(biped.description.coordinate_map[s.joint], names)
        motor = (
            coordinate_expression(biped.description.coordinate_map[s.motor_joint], names)[0] if s.motor_joint else None
        )
        coord = (f"{motor} - ({link})" if " " in link else f"{motor} - {link}") if motor else link
        springs.append(
            {
                "name": s.name,
                "joint": s.joint,
                "motor_joint": s.motor_joint,
                "coordinate": coord,
                "stiffness": float(k),
                "stiffness_stance": s.stiffness_stance,
                "stiffness_swing": s.stiffness_swing,
                "free_angle": float(sense * s.free_angle) if not s.motor_joint else float(s.free_angle),
                "free_angle_urdf": s.free_angle,
            }
        )
    torso = None
    if biped.has_torso:  # the torso link's mass, its CoM above the hip and its inertia, from the description
        body = next(b for b in biped.description.bodies if b.link == "torso")
        hip = biped.description.joint_origins["stance_hip"]
        torso = {
            "pitch_coordinate": biped.coordinate_names[int((biped.T.T @ biped.torso_row).argmax())],
            "mass": body.mass,
            "com_above_hip": body.com[1] - hip[1],
            "inertia_about_com": body.izz,
        }
    return {
        "variant": biped.variant,
        "n_stance_coordinates": biped.n,
        "coordinates": list(names),
        "total_mass": biped.total_mass,
        "gear_ratio": biped.gear_ratio,
        "rotor_inertia": biped.rotor_inertia,
        "armature": arm,
        "motors": [
            {
                "name": m.name,
                "joint": m.joint,
                "acts_on": m.acts_on,
                "gear_ratio": m.gear_ratio,
                "rotor_inertia": m.rotor_inertia,
                "limits": m.limits.to_dict(),
            }
            for m in biped.motors
        ],
        "springs": springs,
        "torso": torso,
        "postures": sorted(biped.description.postures),
        "urdf": str(biped.description.urdf_path),
        "srdf": str(biped.description.srdf_path),
    }

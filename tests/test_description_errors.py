"""Bad descriptions and bad parameters give biped_slip errors that name the file or parameter."""

import re

import pytest

from biped_slip.errors import BipedSlipError, DescriptionError, ParameterError, UnknownVariantError
from biped_slip.robot.assets import variant_files
from biped_slip.robot.description import load_description
from biped_slip.robot.model import build_biped

PAR = variant_files("parallel")


def write_variant(tmp_path, urdf_edit=None, srdf_edit=None, base="parallel"):
    files = variant_files(base)
    u = files.urdf_path.read_text()
    s = files.srdf_path.read_text()
    if urdf_edit:
        u = urdf_edit(u)
    if srdf_edit:
        s = srdf_edit(s)
    up, sp = tmp_path / "robot.urdf", tmp_path / "robot.srdf"
    up.write_text(u)
    sp.write_text(s)
    return up, sp


def build(tmp_path, base="parallel", **edits):
    up, sp = write_variant(tmp_path, base=base, **edits)
    return build_biped(base, urdf_path=up, srdf_path=sp)


def expect(exc_type, pattern, fn):
    with pytest.raises(exc_type) as info:
        fn()
    assert isinstance(info.value, BipedSlipError)
    assert re.search(pattern, str(info.value)), str(info.value)
    assert info.value.__cause__ is None or isinstance(info.value.__cause__, BipedSlipError)
    return info.value


def test_missing_file(tmp_path):
    expect(
        DescriptionError,
        r"URDF file not found: .*nothere\.urdf",
        lambda: build_biped("parallel", urdf_path=tmp_path / "nothere.urdf"),
    )


def test_malformed_xml(tmp_path):
    expect(
        DescriptionError,
        r"robot\.urdf: malformed XML",
        lambda: build(tmp_path, urdf_edit=lambda u: u.replace("</robot>", "<robot>")),
    )
    expect(DescriptionError, r"robot\.srdf: malformed XML", lambda: build(tmp_path, srdf_edit=lambda s: s[:-20]))


def test_missing_joint_and_frame(tmp_path):
    expect(
        DescriptionError,
        r"missing joint\(s\) hip\b.*has",
        lambda: build(
            tmp_path,
            urdf_edit=lambda u: (
                u.replace('joint name="hip"', 'joint name="hip_renamed"')
                .replace('<spring name="hip_spring" joint="hip"', '<spring name="hip_spring" joint="hip_renamed"')
                .replace('<joint name="hip">', '<joint name="hip_renamed">')
            ),
        ),
    )
    expect(
        DescriptionError,
        r"missing foot frame\(s\) swing_foot",
        lambda: build(tmp_path, urdf_edit=lambda u: u.replace('"swing_foot"', '"toe"')),
    )


def test_non_positive_mass_and_length(tmp_path):
    expect(
        DescriptionError,
        r"link 'stance_thigh' has mass .*must be > 0",
        lambda: build(tmp_path, urdf_edit=lambda u: u.replace('<mass value="8.0"/>', '<mass value="-8.0"/>', 1)),
    )
    expect(
        DescriptionError,
        r"stance_knee.*segment length of 0.0 m",
        lambda: build(
            tmp_path,
            urdf_edit=lambda u: u.replace(
                '<child link="stance_thigh"/>\n    <origin xyz="0 0.5 0"/>',
                '<child link="stance_thigh"/>\n    <origin xyz="0 0 0"/>',
            ),
        ),
    )


def test_negative_stiffness_and_rotor_inertia(tmp_path):
    expect(
        DescriptionError,
        r"spring 'hip_spring' has stiffness_stance = -200.0",
        lambda: build(tmp_path, urdf_edit=lambda u: u.replace('stiffness="200"', 'stiffness="-200"')),
    )
    expect(
        DescriptionError,
        r"robot\.srdf: rotor inertia of 'hip' is -0.0015",
        lambda: build(tmp_path, srdf_edit=lambda s: s.replace('name="hip" mass="0.0015"', 'name="hip" mass="-0.0015"')),
    )
    expect(ParameterError, r"rotor_inertia = -1.*>= 0", lambda: build_biped("parallel", rotor_inertia=-1.0))
    expect(
        ParameterError, r"stiffness of hip_spring = -3", lambda: build_biped("parallel", stiffness={"hip_spring": -3})
    )
    expect(
        ParameterError, r"unknown spring\(s\) knee.*springs are", lambda: build_biped("parallel", stiffness={"knee": 3})
    )
    expect(ParameterError, r"gear_ratio = 0", lambda: build_biped("parallel", gear_ratio=0.0))


def test_gear_ratio_mismatch_is_named(tmp_path):
    e = expect(
        DescriptionError,
        r"gear ratio mismatch on joint 'hip': robot\.urdf transmission says 50, robot\.srdf",
        lambda: build(
            tmp_path,
            srdf_edit=lambda s: s.replace(
                'name="hip" mass="0.0015" gear_ratio="50"', 'name="hip" mass="0.0015" gear_ratio="40"'
            ),
        ),
    )
    assert "40" in str(e)


def test_unknown_variant():
    expect(
        UnknownVariantError,
        r"unknown variant 'hopper': valid variants are parallel, nospring, series",
        lambda: build_biped("hopper"),
    )


def test_series_without_rotors_is_refused():
    expect(ParameterError, r"series variant needs rotor_inertia > 0", lambda: build_biped("series", rotor_inertia=0.0))


def test_description_contents():
    d = load_description(PAR.urdf_path, PAR.srdf_path)
    assert d.gear_ratio == 50.0
    assert {s.name: s.stiffness for s in d.springs} == {
        "hip_spring": 200.0,
        "stance_knee_spring": 1000.0,
        "swing_knee_spring": 500.0,
    }
    assert {r.joint: r.inertia for r in d.rotors} == {"hip": 1.5e-3, "stance_knee": 1.5e-3, "swing_knee": 1.5e-3}
    assert "touchdown" in d.postures

"""The engine's contracts: the law's pseudo-inverse, singular postures, descriptions, events."""

import json
import shutil

import numpy as np
import pinocchio as pin
import pytest
from lxml import etree

from biped_slip.control import ControlLaw, SynchronizationLaw
from biped_slip.control.laws import biped_law
from biped_slip.errors import DescriptionError
from biped_slip.robot.assets import variant_files
from biped_slip.robot.model import build_biped
from biped_slip.template.slip import SlipParams, stance_accelerations


def _state(b, rng):
    q = np.array([rng.uniform(0.5, 1.0), rng.uniform(-1.3, -0.6), rng.uniform(-0.5, 0.2), rng.uniform(-1.5, -0.8)])
    return b.to_pinocchio(q, rng.uniform(-3, 3, 4))


def test_law_is_the_pseudo_inverse_when_b_prime_loses_rank(rng):
    b, slip = build_biped("parallel"), SlipParams()
    one_motor = b.B[:, :1]  # only the hip motor: B' is 2 x 1, rank 1
    law = SynchronizationLaw(b.model, b.model.createData(), one_motor, b.springs.torque, slip)
    for _ in range(5):
        q, v = _state(b, rng)
        qdd = law(q, v)
        t = law.terms()
        assert t.pseudo_inverse == "svd" and np.all(np.isfinite(t.u))
        p = t.polar
        desired = np.array(stance_accelerations(slip, p.rho, p.gamma, p.rho_dot, p.gamma_dot))
        np.testing.assert_allclose(t.u, np.linalg.pinv(t.B_prime) @ (desired - t.f), rtol=1e-10)
        # and qdd is what the robot does under that torque
        M = pin.crba(b.model, b.model.createData(), q)
        tau = b.springs.torque(q) + one_motor @ t.u
        np.testing.assert_allclose(qdd, pin.aba(b.model, b.model.createData(), q, v, tau), rtol=1e-9, atol=1e-9)
        assert M.shape == (4, 4)
    full = biped_law(b, slip)
    full(*_state(b, rng))
    assert full.terms().pseudo_inverse == "closed_form"
    assert isinstance(full, ControlLaw)


def test_singular_posture_is_a_one_line_error(capsys, tmp_path):
    from biped_slip.cli import main

    code = main(["simulate", "--q0", "0,0,0,0", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "q = (0, 0, 0, 0) rad is singular" in err and "Traceback" not in err


def test_slip_takeoff_at_time_zero_is_not_missing():
    from biped_slip.sim.stance import StanceSolution

    s = StanceSolution(np.array([0.0, 0.01, 0.02]), np.zeros((12, 3)), [], "takeoff", None, np.zeros(4), 0.0, 0)
    assert s.slip_stance_end == 0.0
    s.slip_takeoff_time = None
    assert s.slip_stance_end == 0.02


def _copy_variant(tmp_path, variant="parallel"):
    f = variant_files(variant)
    urdf, srdf = tmp_path / f.urdf_path.name, tmp_path / f.srdf_path.name
    shutil.copy(f.urdf_path, urdf)
    shutil.copy(f.srdf_path, srdf)
    return urdf, srdf


def test_edited_description_is_read_again_and_postures_are_read_only(tmp_path):
    urdf, srdf = _copy_variant(tmp_path)
    a = build_biped(urdf_path=urdf)
    assert a.total_mass == pytest.approx(80.0)
    urdf.write_text(urdf.read_text().replace('<mass value="50.0"/>', '<mass value="60.0"/>'))
    b = build_biped(urdf_path=urdf)
    assert b.total_mass == pytest.approx(90.0)  # not the cached 80 kg
    with pytest.raises(TypeError):
        a.description.postures["touchdown"] = {}
    with pytest.raises(TypeError):
        a.description.postures["touchdown"]["hip"] = 1.0
    assert a.variant == "kneed_biped_parallel"


def test_mixed_series_and_parallel_springs_are_an_error(tmp_path):
    urdf, _ = _copy_variant(tmp_path, "series")
    text = urdf.read_text().replace('joint="hip" motor_joint="hip_motor"', 'joint="hip"')
    urdf.write_text(text)
    with pytest.raises(DescriptionError, match=r"mix series .* and parallel \(hip_spring"):
        build_biped(urdf_path=urdf)


def modified_description(tmp_path, thigh=0.5, thigh_mass=9.0, shank_mass=6.0, hip_mass=55.0):
    """A shipped parallel description with other lengths and masses (both legs alike)."""
    urdf, srdf = _copy_variant(tmp_path)
    tree = etree.parse(str(urdf))
    root = tree.getroot()
    root.set("name", "my_biped")

    def origin_y(el, y):
        el.find("origin").set("xyz", f"0 {y!r} 0")

    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        name = link.get("name")
        if name.endswith("thigh"):
            inertial.find("mass").set("value", repr(thigh_mass))
            izz = thigh_mass * thigh**2 / 12
            inertial.find("inertia").set("izz", repr(izz))
            inertial.find("inertia").set("ixx", repr(izz))
            origin_y(inertial, thigh / 2 if name.startswith("stance") else -thigh / 2)
        elif name.endswith("shank"):
            inertial.find("mass").set("value", repr(shank_mass))
        elif name == "hip_mass":
            inertial.find("mass").set("value", repr(hip_mass))
    for joint in root.findall("joint"):
        if joint.get("name") in ("hip", "hip_mass_joint"):
            origin_y(joint, thigh)
        elif joint.get("name") == "swing_knee":
            origin_y(joint, -thigh)
    tree.write(str(urdf))
    mine = tmp_path / "my_biped.urdf"
    urdf.rename(mine)
    srdf.rename(tmp_path / "my_biped.srdf")
    return mine


def test_check_runs_on_a_users_description(tmp_path, capsys):
    from biped_slip.cli import main

    urdf = modified_description(tmp_path)
    code = main(["check", "--urdf", str(urdf), "--states", "20", "--json"])
    report = json.loads(capsys.readouterr().out)
    assert code == 0 and report["ok"] and report["robot"] == "my_biped"
    refs = {r["reference"] for r in report["rows"]}
    assert refs == {"sympy", "mujoco"} and all(r["max_relative_error"] <= 1e-9 for r in report["rows"])
    assert {"mass matrix D", "rho", "drift of gamma", "bias forces"} <= {r["quantity"] for r in report["rows"]}
    # the symbolic model really has the user's numbers, not Table I's
    from biped_slip.verification.symbolic import SymbolicParams

    p = SymbolicParams.from_biped(build_biped(urdf_path=urdf))
    assert (p.l1, p.m1, p.m2, p.mh) == pytest.approx((0.5, 9.0, 6.0, 55.0))
    # a tolerance nobody meets: exit 1, the table says FAIL
    assert main(["check", "--urdf", str(urdf), "--states", "2", "--tolerance", "1e-30", "--no-mujoco"]) == 1
    assert "FAIL" in capsys.readouterr().out
    # model and simulate take the same description
    assert main(["model", "--urdf", str(urdf), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["total_mass"] == pytest.approx(2 * 9 + 2 * 6 + 55)
    assert main(["simulate", "--urdf", str(urdf), "--out", str(tmp_path / "r"), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["variant"] == "my_biped" and s["sync_error"]["rho"] < 1e-6


def test_symbolic_reference_refuses_what_it_cannot_model(tmp_path):
    from biped_slip.verification.symbolic import SymbolicParams

    urdf = modified_description(tmp_path)
    text = urdf.read_text()
    # make the swing thigh heavier than the stance thigh: the legs differ
    i = text.index('<link name="swing_thigh">')
    urdf.write_text(text[:i] + text[i:].replace('<mass value="9.0"/>', '<mass value="9.5"/>', 1))
    with pytest.raises(DescriptionError, match="identical legs"):
        SymbolicParams.from_biped(build_biped(urdf_path=urdf))


@pytest.mark.parametrize("variant", ["parallel", "nospring", "series"])
def test_mujoco_agrees_with_pinocchio(variant):
    from biped_slip.verification.crosscheck import compare_mujoco

    err = compare_mujoco(build_biped(variant), states=50, seed=1)
    assert set(err) == {"mass matrix", "bias forces", "CoM"}
    assert max(err.values()) <= 1e-9, err


def test_mujoco_element_is_ignored_by_the_other_parsers():
    import yourdfpy

    for variant in ("parallel", "nospring", "series"):
        path = variant_files(variant).urdf_path
        assert "<mujoco>" in path.read_text()
        assert yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False).validate()
        model = pin.buildModelFromUrdf(str(path))
        assert model.nq == (7 if variant == "series" else 4)


def test_figures_leave_matplotlib_global_state_alone(default_gait):
    import matplotlib

    before_backend = matplotlib.get_backend()
    before = dict(matplotlib.rcParams)
    from biped_slip import plots
    from biped_slip.running import simulate_step
    from biped_slip.template.gait import stability_map

    r = simulate_step(build_biped("parallel"), default_gait)
    plots.com_trajectories(r)
    plots.motor_series(r, "torque")
    plots.stability_map(stability_map([0.3, 0.33], speeds=[9.0, 10.0]))
    assert matplotlib.get_backend() == before_backend
    changed = {k for k, v in matplotlib.rcParams.items() if before.get(k) != v}
    assert not changed, changed
    import matplotlib.pyplot as plt

    assert plt.get_fignums() == []  # no figure was registered with pyplot either


def test_every_figure_function_draws_in_the_package_style():
    """Every public figure function of plots runs inside the style's rc_context (the test above
    calls only three of them; run_com once lost its decorator to a helper put above it)."""
    import inspect

    from biped_slip import plots

    figures = [
        name
        for name, fn in inspect.getmembers(plots, inspect.isfunction)
        if fn.__module__.startswith(plots.__name__ + ".") and not name.startswith("_") and name != "save"
    ]
    assert len(figures) >= 15 and set(figures) <= set(plots.__all__)
    unstyled = [name for name in figures if not hasattr(getattr(plots, name), "__wrapped__")]
    assert not unstyled, unstyled

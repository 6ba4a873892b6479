"""A run's options are resolved once into a plan: every field concrete, the same rule for the
continuous and the sampled runs, and both kept in run.json."""

import json
import math

import pytest

import biped_slip as bs
from biped_slip.errors import ParameterError
from biped_slip.running.options import RunOptions
from biped_slip.running.plan import ENGINES, RunPlan, plan_from_dict, resolve_plan


def _nulls_and_autos(d, path="plan"):
    """Every (path, value) in a JSON tree that is null or the string "auto"."""
    if isinstance(d, dict):
        return [x for k, v in d.items() for x in _nulls_and_autos(v, f"{path}.{k}")]
    if isinstance(d, list):
        return [x for i, v in enumerate(d) for x in _nulls_and_autos(v, f"{path}[{i}]")]
    return [(path, d)] if d is None or d == "auto" else []


@pytest.fixture(scope="module")
def parallel():
    return bs.build_biped("parallel")


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("rough", [False, True])
def test_every_plan_field_is_concrete(parallel, default_gait, engine, rough):
    options = RunOptions()
    assert "auto" in json.dumps(options.to_dict()) and None in options.to_dict().values()  # the test can fail
    plan, _ = resolve_plan(options, parallel, default_gait, engine=engine, rough=rough)
    d = plan.to_dict()
    assert not _nulls_and_autos(d), _nulls_and_autos(d)
    assert plan_from_dict(json.loads(json.dumps(d))) == plan


@pytest.mark.parametrize(
    "engine, rough, policy, late, guide, swing, fold",
    [
        ("continuous", False, "off", "lower", "late", "fold", -0.3),
        ("continuous", True, "deadbeat", "reach", "late", "clearance", -0.3),  # the stored default shape
        ("pinocchio", False, "off", "lower", "always", "fold", -0.3),
        ("mujoco", False, "deadbeat", "lower", "always", "fold", -0.3),  # a world the controller does not model
        ("mujoco", True, "deadbeat", "reach", "always", "fold", -0.3),  # the sampled runs keep the flat fold
    ],
)
def test_auto_resolves_by_world_and_engine(parallel, default_gait, engine, rough, policy, late, guide, swing, fold):
    plan, shape = resolve_plan(RunOptions(), parallel, default_gait, engine=engine, rough=rough)
    assert (plan.terrain_policy, plan.late_landing, plan.guide_foot, plan.swing) == (policy, late, guide, swing)
    assert plan.swing_fold == fold and plan.orientation_motor == "hip"
    assert plan.fold_limit == (RunOptions().rough_fold_limit if rough else plan.swing_fold)
    assert plan.lower_guided_foot == (engine != "continuous")
    assert (shape is not None) == (swing == "clearance")


def test_the_rough_fold_is_the_continuous_fold_swings(parallel, default_gait):
    """On a rough world the fold swing takes rough_swing_fold (the clearance swing is shaped on the
    flat fold)."""
    plan, _ = resolve_plan(RunOptions(swing="fold"), parallel, default_gait, rough=True)
    assert plan.swing_fold == RunOptions().rough_swing_fold
    assert (plan.max_hysteresis, plan.rest_decay_margin) == (0.3, 0.0)


def test_what_the_user_chose_is_kept(parallel, default_gait):
    chosen = RunOptions(late_landing="lower", touchdown_policy="fixed", guide_foot="never", swing_clearance=0.2)
    plan, _ = resolve_plan(chosen, parallel, default_gait, engine="mujoco", rough=True)
    assert (plan.late_landing, plan.terrain_policy, plan.guide_foot, plan.swing_clearance) == (
        "lower",
        "fixed",  # fixed angle, but a rough world still starts each stance's SLIP at the leg's length
        "never",
        0.2,
    )
    torso = bs.build_biped("torso")
    assert resolve_plan(RunOptions(), torso, default_gait)[0].orientation_motor == "swing_hip"


def test_a_plan_refuses_what_is_not_concrete(parallel, default_gait):
    plan, _ = resolve_plan(RunOptions(), parallel, default_gait)
    d = plan.to_dict()
    with pytest.raises(ParameterError, match="plan swing = 'auto'"):
        plan_from_dict({**d, "swing": "auto"})
    with pytest.raises(ParameterError, match="late_landing"):
        plan_from_dict({**d, "late_landing": None})
    with pytest.raises(ParameterError, match="engine"):
        resolve_plan(RunOptions(), parallel, default_gait, engine="bullet")
    assert isinstance(plan, RunPlan) and math.isinf(plan.friction) and d["friction"] == "inf"


def test_run_json_has_options_and_plan(tmp_path, capsys):
    from biped_slip.cli import main

    out = tmp_path / "r"
    assert main(["run", "--steps", "1", "--ground", "3.0:-0.05", "--no-figures", "--out", str(out)]) in (0, 1)
    capsys.readouterr()
    saved = json.loads((out / "run.json").read_text())["inputs"]
    assert saved["options"]["swing"] == "auto" and saved["options"]["max_hysteresis"] is None  # as asked
    assert saved["plan"]["swing"] == "clearance" and saved["plan"]["max_hysteresis"] == 0.5  # as it ran
    assert not _nulls_and_autos(saved["plan"])

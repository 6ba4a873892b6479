"""The house: one run package and one result, robot knowledge from the description, the CLI by
command with the library's defaults, sweeps that lose no row, and the package's size limits."""

import ast
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "biped_slip"


def test_no_module_over_500_lines_and_no_function_over_100():
    big_modules, big_functions = [], []
    for path in PACKAGE.rglob("*.py"):
        text = path.read_text()
        if len(text.splitlines()) > 500:
            big_modules.append((path.name, len(text.splitlines())))
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.end_lineno - node.lineno + 1 > 100:
                big_functions.append((f"{path.relative_to(ROOT)}:{node.name}", node.end_lineno - node.lineno + 1))
    assert not big_modules and not big_functions, (big_modules, big_functions)


def _options():
    from biped_slip.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name, p in sub.choices.items():
        for action in p._actions:
            if action.option_strings and action.dest != "help":
                yield name, p, action


#: Options whose default is the command line's own (an output path, a display choice), not a
#: library parameter's.
CLI_ONLY = {"out", "axis", "html", "gif"}


def test_every_sub_package_is_installed():
    """Every folder of biped_slip with an __init__.py is in pyproject's package list (an editable
    install finds an unlisted one, a wheel does not: CI would fail on import)."""
    import re

    root = Path(__file__).resolve().parent.parent
    block = re.search(r"\[tool\.setuptools\]\s*packages = \[(.*?)\]", (root / "pyproject.toml").read_text(), re.S)
    listed = set(re.findall(r'"([^"]+)"', block.group(1)))
    found = {
        ".".join(p.parent.relative_to(root).parts)
        for p in (root / "biped_slip").rglob("__init__.py")
        if "__pycache__" not in p.parts
    }
    assert found <= listed, sorted(found - listed)


def test_every_help_default_is_the_librarys():
    """A default that is a number or names a library choice is read from the library
    (``option(source=..., field=...)``), never retyped; the help text shows it."""
    from biped_slip import defaults

    checked = 0
    for command, p, action in _options():
        default = action.default
        if default is None or isinstance(default, bool) or action.dest in CLI_ONLY or default == []:
            continue
        assert hasattr(action, "library_source"), f"{command} {action.option_strings[0]}: default {default!r} retyped"
        owner, field, value = action.library_source
        assert default == value
        current = getattr(defaults, field) if owner == defaults.__name__ else _dataclass_default(owner, field)
        assert default == current, (command, action.option_strings[0], default, current)
        text = p.format_help()
        shown = f"{default:g}" if isinstance(default, float) else str(default)
        if not isinstance(default, (tuple, list)):
            assert shown in text, (command, action.option_strings[0], shown)
        checked += 1
    assert checked >= 30


def _dataclass_default(owner: str, field: str):
    from biped_slip.running.options import RunOptions
    from biped_slip.sim.options import SimulationOptions

    cls = {"RunOptions": RunOptions, "SimulationOptions": SimulationOptions}[owner]
    return getattr(cls(), field)


def test_the_public_api_is_at_the_top_and_light():
    code = (
        "import sys, biped_slip as bs; heavy = [m for m in ('pinocchio', 'scipy', 'matplotlib') if m in sys.modules]; "
        "assert not heavy, heavy; print(bs.run.__module__, bs.simulate_step.__module__, bs.build_biped.__module__)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["biped_slip.running.runs", "biped_slip.running.single", "biped_slip.robot.model"]
    import biped_slip

    for name in biped_slip.__all__:
        assert getattr(biped_slip, name) is not None
    with pytest.raises(AttributeError, match="no attribute 'nonsense'"):
        biped_slip.nonsense  # noqa: B018 - the lookup is the test


def test_passive_forces_none_is_no_nan(rng):
    from biped_slip.control.pinv import synchronizing_control
    from biped_slip.errors import ParameterError
    from biped_slip.robot.model import build_biped
    from biped_slip.template.slip import SlipParams

    b = build_biped("nospring")
    q, v = b.to_pinocchio(np.array([0.8, -1.1, -0.2, -1.3]), rng.normal(size=4))
    none = synchronizing_control(b.model, b.data, q, v, b.B, None, SlipParams())
    zero = synchronizing_control(b.model, b.data, q, v, b.B, np.zeros(4), SlipParams())
    assert np.all(np.isfinite(none.u)) and np.allclose(none.u, zero.u, rtol=1e-14, atol=1e-12)
    with pytest.raises(ParameterError, match="tau_passive must be 4 finite"):
        synchronizing_control(b.model, b.data, q, v, b.B, [np.nan] * 4, SlipParams())


def test_motors_and_their_order_come_from_the_transmissions(tmp_path):
    """Reorder the URDF's transmissions and the motors (and u, and B) follow; nothing else is edited."""
    from lxml import etree

    from biped_slip.robot.assets import variant_files
    from biped_slip.robot.model import build_biped

    f = variant_files("parallel")
    root = etree.parse(str(f.urdf_path)).getroot()
    trans = root.findall("transmission")
    for t in trans:
        root.remove(t)
    for t in reversed(trans):
        root.append(t)
    urdf = tmp_path / "reordered.urdf"
    urdf.write_bytes(etree.tostring(root))
    (tmp_path / "reordered.srdf").write_bytes(f.srdf_path.read_bytes())
    a, b = build_biped("parallel"), build_biped(urdf_path=urdf)
    assert a.motor_names == ("hip", "stance_knee", "swing_knee") and b.motor_names == a.motor_names[::-1]
    np.testing.assert_array_equal(b.B_paper, a.B_paper[:, ::-1])
    assert [m["acts_on"] for m in b.summary()["motors"]] == ["q4", "q2", "q3 - q1"]


def test_a_run_is_replayed_from_its_file_alone(tmp_path, capsys):
    """``run --replay`` rebuilds robot, gait, perturbations and every option (nested ones too) from
    run.json and gives the same steps. Same machine, same inputs: bit for bit."""
    from biped_slip.cli import main

    args = ["run", "--variant", "nospring", "--steps", "3", "--speed", "9", "--touchdown-angle", "0.3"]
    args += ["--perturb-apex", "0.004", "--model-error", "0.02", "--swing-fold", "-0.25", "--feedback-frequency", "50"]
    args += ["--guide-foot", "off_path", "--guide-foot-from", "0.7", "--no-figures", "--json"]
    assert main([*args, "--out", str(tmp_path / "a")]) == 0
    first = json.loads(capsys.readouterr().out)
    saved = json.loads((tmp_path / "a" / "run.json").read_text())
    options = saved["inputs"]["options"]
    assert options["swing_fold"] == -0.25 and options["guide_foot"] == "off_path"
    assert options["simulation"]["rtol"] == 1e-8 and options["simulation"]["takeoff_tolerance"] == 1e-2
    assert main(["run", "--replay", str(tmp_path / "a"), "--out", str(tmp_path / "b"), "--no-figures", "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert len(again["steps"]) == 3 and again["inputs"] == first["inputs"]
    for a, b in zip(first["steps"], again["steps"]):
        assert a == b
    assert main(["run", "--replay", str(tmp_path / "missing")]) == 2
    assert "no result file" in capsys.readouterr().err


def _sweep(out, values, *extra):
    cmd = [sys.executable, "-m", "biped_slip.cli", "sweep", "--param", f"gear_ratio={values}", "--workers", "1"]
    return subprocess.Popen([*cmd, "--out", str(out), "--quiet", *extra], stderr=subprocess.PIPE, text=True)


def test_two_sweeps_into_one_file_lose_no_row(tmp_path):
    """Two processes with 13 different cases each and one --out: with --lock-timeout the second waits
    and the file holds all 26 rows; without, the second refuses at once, naming the file and its
    holder, and the first's rows are all there."""
    import pandas as pd

    out = tmp_path / "both.parquet"
    grid_a, grid_b = "10:40:13", "41:70:13"
    a, b = (_sweep(out, g, "--lock-timeout", "600") for g in (grid_a, grid_b))
    assert a.wait(600) == 0 and b.wait(600) == 0, (a.stderr.read(), b.stderr.read())
    assert len(pd.read_parquet(out)) == 26 and pd.read_parquet(out)["key"].is_unique

    out = tmp_path / "refused.parquet"
    first = _sweep(out, "10:70:300")  # long enough to still hold the file when the second starts
    holder = out.with_name(out.name + ".lock.holder")
    deadline = time.time() + 120
    while time.time() < deadline and not holder.exists():
        time.sleep(0.05)
    second = _sweep(out, grid_b)
    assert second.wait(600) == 2
    err = second.stderr.read()
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert str(out) in err and f"pid {first.pid}" in err and "--lock-timeout" in err
    assert first.wait(600) == 0
    rows = pd.read_parquet(out)
    assert len(rows) == 300 and not holder.exists()


def test_an_unreachable_scheduler_is_one_line(tmp_path):
    t = time.perf_counter()
    cmd = [sys.executable, "-m", "biped_slip.cli", "sweep", "--param", "gear_ratio=40,50", "--out", str(tmp_path / "s")]
    p = subprocess.run(
        [*cmd, "--scheduler", "tcp://127.0.0.1:1", "--scheduler-timeout", "2", "--quiet"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 2 and "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1
    assert "cannot reach the Dask scheduler at tcp://127.0.0.1:1 within 2 s" in p.stderr
    assert time.perf_counter() - t < 60


def test_show_plays_a_saved_step_and_a_saved_run(tmp_path, capsys):
    from biped_slip.cli import main
    from biped_slip.running import load_result
    from biped_slip.viz.playback import Playback

    assert main(["simulate", "--out", str(tmp_path / "step")]) == 0
    assert main(["run", "--steps", "2", "--no-figures", "--out", str(tmp_path / "run")]) == 0
    for kind, folder in (("step", tmp_path / "step"), ("run", tmp_path / "run")):
        result = load_result(folder)
        assert result.kind == kind
        play = Playback(result)
        assert play.follow == (kind == "run") and play.duration > 0.1
        foot, q, grf = play.robot(0.5 * play.duration)
        assert np.all(np.isfinite(q)) and q.shape == (4,)
        assert main(["show", "--run", str(folder), "--html", str(tmp_path / f"{kind}.html")]) == 0
        assert (tmp_path / f"{kind}.html").stat().st_size > 1e5
    capsys.readouterr()


def test_a_step_result_is_the_same_type_as_a_run(tmp_path):
    """One result type: a step is a one-step result with the same summary fields as a run's steps."""
    from biped_slip import build_biped, run, simulate_step

    b = build_biped("parallel")
    step, many = simulate_step(b), run(b, steps=1)
    assert type(step) is type(many) and type(step.steps[0]) is type(many.steps[0])
    assert set(step.steps[0].to_dict()) == set(many.steps[0].to_dict())
    assert set(step.header()) <= set(many.header())  # a run's header adds its perturbations
    assert set(step.arrays) == set(many.arrays)
    assert isinstance(step.step_summary()["sync_error"], dict) and isinstance(
        many.summary()["steps"][0]["sync_error"], dict
    )
    assert math.isfinite(many.steps[0].largest_sync_error)


def test_python_m_cli_runs():
    p = subprocess.run([sys.executable, "-m", "biped_slip.cli", "--version"], capture_output=True, text=True)
    assert p.returncode == 0 and p.stdout.startswith("biped-slip ")

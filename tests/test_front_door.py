"""The front door: what a new user meets. Every input a user gets wrong is one line on stderr and
exit 2 (never a traceback, a hang or a silently wrong result), a valid input that used to crash
gives its result, and a failed command never destroys or mixes earlier output."""

import json
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from test_cli import run_catching

ROOT = Path(__file__).resolve().parents[1]


def one_line_error(capsys, args, pattern):
    """Run ``args``: exit 2, exactly one line on stderr, containing ``pattern``; returns it."""
    code, _, err = run_catching(capsys, args)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "Traceback" not in err and pattern in err, (code, err)
    return lines[0]


def run_json(capsys, args):
    code, out, err = run_catching(capsys, [*args, "--json"])
    assert code in (0, 1) and "Traceback" not in err, err
    return code, json.loads(out), err


# ---------------------------------------------------------------------------- valid inputs that crashed
@pytest.mark.parametrize(
    "flags",
    [
        ["--torque-limit", "50"],
        ["--torque-limit", "50,50,50,50"],
        ["--allocation", "minimax"],
        ["--guide-foot", "always"],
    ],
)
def test_the_torso_robot_takes_every_run_option(capsys, tmp_path, flags):
    """The guided landing foot solved a 3 x 4 system on the torso robot (four motors): every shape
    coordinate but the landing leg's hip and knee now keeps its plan, a square system."""
    _, d, _ = run_json(
        capsys, ["run", "--variant", "torso", "--steps", "2", *flags, "--no-figures", "--out", str(tmp_path)]
    )
    assert d["steps_completed"] >= 1 and d["variant"] == "torso"


# ---------------------------------------------------------------------------- bad inputs: one line, exit 2
@pytest.mark.parametrize(
    "args, pattern",
    [
        (["run", "--ground-random", "0.05", "--seed", "-1"], "random ground seed -1: an integer >= 0"),
        (["run", "--push", "1.0:1e9"], "at most 20 m/s"),
        (["run", "--ground=-1.0:0.1"], "the ground must be 0 m high for x <= 0"),
        (["run", "--ground", "-1.0:0.1"], "the ground must be 0 m high for x <= 0"),  # the minus sign is a value
        (["run", "--seed", "3"], "--seed 3: the seed of a random ground; give --ground-random"),
        (["run", "--control-rate", "1e9", "--steps", "1"], "--control-rate 1e+09 Hz: a rate in (0, 20000]"),
        (["run", "--plant", "mujoco", "--control-rate", "15000"], "faster than MuJoCo's step"),
        (["run", "--variant", "torso", "--urdf", str(ROOT / "urdf/kneed_biped_parallel.urdf")], "name two robots"),
        (["gait-map", "--resolution", "100000"], "--resolution 100000: cells per axis in [2, 400]"),
        (["show", "--fps", "1e6", "--html", "x.html"], "--fps 1e+06: frames per second in (0, 120]"),
        (["reproduce", "--claim-speeds=-4,6"], "claim speeds -4, 6 m/s"),
        (["reproduce", "--claim-speeds", "-4,6"], "claim speeds -4, 6 m/s"),
        (["reproduce", "--claim-steps", "0"], "claim steps 0: an integer >= 1"),
        (["study", "speed", "--speeds=-5,10"], "the speed study's speeds"),
        (["study", "speed", "--speeds", "-5,10"], "the speed study's speeds"),
        (["sweep", "--param", "gear_ratio=40,50", "--out", "/proc/x.parquet"], "cannot write into /proc"),
        (["sweep", "--controller", "dynamic-extension", "--param", "gear_ratio=40,50"], "variant series, not parallel"),
    ],
)
def test_bad_inputs_are_one_line(capsys, tmp_path, monkeypatch, args, pattern):
    monkeypatch.chdir(tmp_path)  # nothing is written where the test runs
    one_line_error(capsys, [*args, *(["--out", str(tmp_path / "o")] if args[0] in ("run",) else [])], pattern)
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_a_sweep_into_a_folder_is_refused_before_any_case(capsys, tmp_path):
    one_line_error(capsys, ["sweep", "--param", "gear_ratio=40,50", "--out", str(tmp_path)], "a folder; a sweep writes")
    assert not list(tmp_path.iterdir())  # no case was computed, no lock left


def test_a_ground_file_with_a_word_for_a_height(capsys, tmp_path):
    path = tmp_path / "ground.json"
    path.write_text(json.dumps({"edges": [3.0], "heights": ["high"]}))
    one_line_error(
        capsys, ["run", "--ground-file", str(path), "--out", str(tmp_path / "o")], "every edge and height a number"
    )


def test_a_urdf_without_a_link(capsys, tmp_path):
    from lxml import etree

    root = etree.parse(str(ROOT / "urdf/kneed_biped_parallel.urdf")).getroot()
    root.remove(next(link for link in root.findall("link") if link.get("name") == "stance_thigh"))
    (tmp_path / "broken.urdf").write_bytes(etree.tostring(root))
    shutil.copy(ROOT / "urdf/kneed_biped_parallel.srdf", tmp_path / "broken.srdf")
    for command in (["check"], ["run", "--steps", "1", "--out", str(tmp_path / "o")]):
        one_line_error(capsys, [*command, "--urdf", str(tmp_path / "broken.urdf")], "names child link 'stance_thigh'")


def test_broken_result_files(capsys, tmp_path):
    from biped_slip.cli import main

    assert main(["run", "--steps", "1", "--no-figures", "--out", str(tmp_path / "a")]) == 0
    capsys.readouterr()
    npz = tmp_path / "a" / "run.npz"
    truncated = tmp_path / "t"
    truncated.mkdir()
    (truncated / "run.npz").write_bytes(npz.read_bytes()[:2000])
    for command in (
        ["run", "--replay", str(truncated), "--out", str(tmp_path / "b")],
        ["show", "--run", str(truncated)],
    ):
        one_line_error(capsys, command, "is not a biped_slip result")
    # an npz whose meta lacks the steps
    with np.load(npz) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays.pop("meta")))
    del meta["all_steps"]
    (tmp_path / "m").mkdir()
    np.savez(tmp_path / "m" / "run.npz", meta=json.dumps(meta), **arrays)
    one_line_error(capsys, ["show", "--run", str(tmp_path / "m")], "is not a biped_slip result (KeyError")
    assert zipfile.is_zipfile(npz)


def test_hangs_are_refused_at_once(tmp_path):
    """A control rate with no upper bound ran for minutes: it is refused before any work."""
    cmd = [sys.executable, "-m", "biped_slip.cli", "run", "--control-rate", "1e9", "--steps", "1"]
    p = subprocess.run([*cmd, "--out", str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "20000" in p.stderr


# ---------------------------------------------------------------------------- silently wrong, now right
def test_a_pushed_run_is_replayed_with_its_push(capsys, tmp_path):
    """run.json kept the pushes still to come (none, at the end): a replay ran without the push.
    Same machine, same inputs: the same steps to 1e-9 relative (bit for bit, in fact)."""
    from biped_slip.cli import main

    args = ["run", "--push", "1.0:40", "--no-figures", "--json", "--quiet"]
    assert main([*args, "--out", str(tmp_path / "a")]) == 0
    first = json.loads(capsys.readouterr().out)
    assert first["pushes"] == [{"time": 1.0, "impulse": 40.0}]
    assert any(s["pushes_felt"] for s in first["steps"])
    assert main(["run", "--replay", str(tmp_path / "a"), "--out", str(tmp_path / "b"), "--no-figures", "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert len(again["steps"]) == len(first["steps"]) == 20 and again["pushes"] == first["pushes"]
    for a, b in zip(first["steps"], again["steps"]):
        for key in ("apex_height", "apex_speed", "stance_time", "impulse"):
            assert b[key] == pytest.approx(a[key], rel=1e-9, abs=1e-12), key
        assert max(b["peak_torque"]) == pytest.approx(max(a["peak_torque"]), rel=1e-9)


def test_a_replay_from_run_json_alone(capsys, tmp_path):
    from biped_slip.cli import main

    assert main(["run", "--steps", "2", "--no-figures", "--out", str(tmp_path / "a")]) == 0
    capsys.readouterr()
    (tmp_path / "a" / "run.npz").unlink()
    assert main(["run", "--replay", str(tmp_path / "a"), "--out", str(tmp_path / "b"), "--no-figures", "--json"]) == 0
    assert len(json.loads(capsys.readouterr().out)["steps"]) == 2
    (tmp_path / "a" / "run.json").write_text("{ not json")
    one_line_error(
        capsys, ["run", "--replay", str(tmp_path / "a"), "--out", str(tmp_path / "c")], "not a biped_slip result"
    )


def test_a_push_after_the_run_ends_is_said(capsys, tmp_path):
    code, d, err = run_json(capsys, ["run", "--steps", "2", "--push", "30:20", "--no-figures", "--out", str(tmp_path)])
    assert d["pushes_not_felt"] == [{"time": 30.0, "impulse": 20.0}]
    assert "warning: the push at 30 s (20 N s) came after the run ended" in err and len(err.strip().splitlines()) == 1


def test_a_failed_run_does_not_mix_with_the_last_one(capsys, tmp_path):
    """A run that falls in its first step writes no figures: the last run's figures go, so the
    folder holds one run's files only."""
    from biped_slip.cli import main

    out = tmp_path / "r"
    assert main(["run", "--steps", "2", "--out", str(out), "--quiet"]) == 0
    capsys.readouterr()
    (out / "notes.txt").write_text("mine")  # not the run's: kept
    assert len(list(out.glob("run_*.png"))) == 4
    code, d, _ = run_json(
        capsys,
        ["run", "--variant", "nospring", "--stall-torque", "100", "--no-load-speed", "2000", "--out", str(out)],
    )
    assert code == 1 and d["steps_completed"] == 0 and d["figures"] == []
    assert not list(out.glob("run_*.png")) and (out / "notes.txt").read_text() == "mine"
    assert json.loads((out / "run.json").read_text())["end"] == d["end"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging folder left


def test_a_bad_reproduce_does_not_touch_earlier_results(capsys, tmp_path):
    out = tmp_path / "results"
    out.mkdir()
    (out / "results.json").write_text('{"earlier": true}')
    (out / "results.md").write_text("earlier")
    one_line_error(capsys, ["reproduce", "--claim-steps", "0", "--out", str(out)], "claim steps 0")
    assert (out / "results.json").read_text() == '{"earlier": true}' and (out / "results.md").read_text() == "earlier"


def test_negative_values_are_taken_as_values(capsys):
    from biped_slip.cli import build_parser

    args = build_parser().parse_args(["run", "--ground", "-1.0:0.1", "--perturb-apex", "-0.005", "--no-figures"])
    assert args.ground == "-1.0:0.1" and args.perturb_apex == -0.005 and args.no_figures

"""The design studies, shrunk: each runs, writes its figure and JSON, and says something checkable."""

import json

import numpy as np
import pytest

from biped_slip.cli import main


@pytest.mark.parametrize("name", ["gear-ratio", "speed", "springs", "paper-posture", "robustness", "random-ground"])
def test_study_command_writes_json_and_figure(name, tmp_path, capsys):
    assert main(["study", name, "--small", "--out", str(tmp_path), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert (tmp_path / f"study_{name.replace('-', '_')}.png").stat().st_size > 10_000
    assert json.loads((tmp_path / f"study_{name.replace('-', '_')}.json").read_text())["figure"] == d["figure"]
    if name == "gear-ratio":
        for r in d["variants"].values():
            t = np.array(r["peak_torque"])
            assert r["optimal_peak_torque"] == pytest.approx(np.nanmin(t))
            assert t[0] > r["optimal_peak_torque"] and t[-1] > r["optimal_peak_torque"]  # a minimum inside
            share, speed = np.array(r["peak_utilization"], float), np.array(r["peak_rotor_speed"])
            # the rotor spins Kg times faster: at Kg 100 the stance passes the motor's 2000 rad/s
            assert speed[-1] > d["motor"]["no_load_speed"] and share[-1] > 1
            fits = [k for k, u in zip(d["gear_ratios"], share) if u <= 1]
            assert r["feasible_gear_ratios"] == fits and (r["feasible_range"] is None) == (not fits)
    if name == "speed":
        assert d["motor"]["largest_power"] == 50e3 and all(a is not None for a in d["touchdown_angles"])
        for r in d["variants"].values():
            p = [x for x in r["peak_power"] if x is not None]
            assert p == sorted(p)  # faster costs more power
            for n, share in zip(r["steps_completed"], r["peak_utilization_bounded"]):
                assert n is not None and 0 <= n <= d["steps"]
                assert share is None or share <= 1 + 1e-9  # the motor's bounds hold, stance and flight
    if name == "springs":
        for r in d["studies"]:
            assert r["optimum"][r["objective"]] <= r["paper"][r["objective"]] + 1e-9
    if name == "paper-posture":
        assert len(d["best_posture"]) == 4 and len(d["best_peaks"]) == 2
    if name == "random-ground":
        (row,) = d["cases"]
        assert row["steps_completed"] == d["steps"] == 5 and row["survived"] and row["end"] == "completed"
        assert d["largest"] == [
            {
                "variant": "parallel",
                "largest": 0.005,
                "ladder": [{"amplitude": 0.005, "survived": 1, "seeds": 1, "fewest_steps": 5}],
            }
        ]


def test_the_gear_ratio_trade_off_has_the_expected_limits():
    from biped_slip.studies.motors import gear_ratio_study

    d = gear_ratio_study(ratios=[5.0, 200.0], variants=("nospring",), workers=1)
    low, high = d["variants"]["nospring"]["peak_torque"]
    power_low, power_high = d["variants"]["nospring"]["peak_power"]
    # low Kg: the joint torque needs large motor torques; high Kg: the reflected inertia Ir Kg^2 does
    assert low > 100 and high > 100 and power_high > 10 * power_low


def test_the_motor_and_the_rule_are_checked(capsys, tmp_path):
    from biped_slip.studies.motors import paper_motor
    from biped_slip.template.gait import most_stable_touchdown_angle

    m = paper_motor()
    assert m.stall_torque * m.no_load_speed / 4 == pytest.approx(50e3)  # the paper's 50 kW at the line's peak
    assert main(["study", "speed", "--small", "--torque-limit", "60,70,80", "--out", str(tmp_path)]) == 2
    assert "one value" in capsys.readouterr().err
    a = most_stable_touchdown_angle(10.0)
    assert 0.3 < a < 0.4  # at 10 m/s the most self-stable SLIP gait touches down near 0.33 rad


def test_the_robustness_study_takes_its_speeds(capsys, tmp_path):
    """``--speeds`` chooses the robustness (and speed) study's speeds; a study without speeds, or a
    speed that is not one, is one line on stderr and exit 2."""
    assert main(["study", "robustness", "--small", "--speeds", "7", "--out", str(tmp_path), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["speeds"] == [7.0] and {r["speed"] for r in d["largest"]} == {7.0}
    assert main(["study", "springs", "--speeds", "5", "--out", str(tmp_path)]) == 2
    assert "springs study has no speeds" in capsys.readouterr().err
    assert main(["study", "robustness", "--speeds", "0", "--out", str(tmp_path)]) == 2
    assert "finite and > 0" in capsys.readouterr().err


def test_random_ground_largest_amplitude_is_below_the_first_failing_seed():
    """The largest amplitude is the rung below the first at which any seed fails, even where a
    higher rung happens to survive every seed; a robot failing the lowest rung gets 0."""
    from biped_slip.studies.random_ground import largest_amplitude

    def row(variant, a, seed, ok):
        return {"variant": variant, "amplitude": a, "seed": seed, "survived": ok, "steps_completed": 100 if ok else 7}

    rows = [row("parallel", a, s, ok) for a, s, ok in [(0.01, 0, True), (0.01, 1, True), (0.02, 0, True)]]
    rows += [row("parallel", 0.02, 1, False), row("parallel", 0.05, 0, True), row("parallel", 0.05, 1, True)]
    rows += [row("nospring", 0.01, 0, False), row("nospring", 0.01, 1, True)]
    out = {r["variant"]: r for r in largest_amplitude(rows)}
    assert out["parallel"]["largest"] == 0.01 and out["nospring"]["largest"] == 0.0
    assert out["parallel"]["ladder"][1] == {"amplitude": 0.02, "survived": 1, "seeds": 2, "fewest_steps": 7}


def test_random_ground_study_runs_the_command_lines_ground(capsys, tmp_path):
    """A study row's run is the must-show's ``biped-slip run --ground-random H --seed S``: the same
    ground, the same steps; bad amplitudes are a clear error."""
    from biped_slip.errors import ParameterError
    from biped_slip.studies.random_ground import random_ground_run, random_ground_study

    r = random_ground_run("parallel", 0.004, 4, 3, 10.0, 0.33)
    args = ["run", "--steps", "3", "--ground-random", "0.004", "--seed", "4", "--no-figures", "--json"]
    main([*args, "--out", str(tmp_path)])
    d = json.loads(capsys.readouterr().out)
    assert r.inputs["ground"] == d["ground"] and r.steps_completed == d["steps_completed"]
    assert [s.apex_height for s in r.steps] == [s["apex_height"] for s in d["steps"]]
    for bad in [(0.0,), (0.5,), (float("nan"),), ()]:
        with pytest.raises(ParameterError, match=r"\(0, 0.3\]"):
            random_ground_study(amplitudes=bad, workers=1)
    with pytest.raises(ParameterError, match="seeds"):
        random_ground_study(amplitudes=(0.01,), seeds=(-1,), workers=1)


def test_the_terrain_pages_random_ground_table_is_the_committed_study():
    """The terrain page's random-ground table (docs/terrain.md) is the committed study's (counts of seeds and steps, exact
    integers), and the study's summary is what its own rows give."""
    from pathlib import Path

    from biped_slip.studies.random_ground import largest_amplitude

    root = Path(__file__).resolve().parents[1]
    d = json.loads((root / "docs/terrain/random_ground.json").read_text())
    assert largest_amplitude(d["cases"]) == d["largest"]
    readme = (root / "docs" / "terrain.md").read_text()
    names = {"parallel": "parallel", "nospring": "no springs"}
    for r in d["largest"]:
        ladder = {x["amplitude"]: x for x in r["ladder"]}
        survived = " / ".join(str(x["survived"]) for x in r["ladder"])
        fewest = " / ".join(str(ladder[a]["fewest_steps"]) for a in (0.01, 0.02, 0.05))
        row = f"| {names[r['variant']]} | **+-{100 * r['largest']:g} cm** | {survived} | {fewest} |"
        assert row in readme, row


def test_the_claims_spread_table_is_the_committed_measurement():
    """docs/studies.md's spread of the claim's steps is benchmarks/claim_spread.py's committed output,
    and the runs that complete under every rounding are the ones the page calls robust."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    d = json.loads((root / "docs/results/claim_spread.json").read_text())
    page = (root / "docs/studies.md").read_text()
    block = page.split("<!-- claim-spread:start -->\n", 1)[1].split("\n<!-- claim-spread:end -->", 1)[0]
    rows = block.splitlines()[2:]
    entries = [(robot, e) for robot, es in d["spread"].items() for e in es]
    assert len(rows) == len(entries) == 8
    names = {"parallel": "parallel", "nospring": "no springs"}
    for row, (robot, e) in zip(rows, entries):
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert cells[0] == names[robot]
        span = str(e["steps_min"]) if e["steps_min"] == e["steps_max"] else f"{e['steps_min']} to {e['steps_max']}"
        assert cells[1] == f"{e['speed']:g}" and cells[2] == span
        assert len(e["steps"]) == len(d["variants"])
    robust = {(r, e["speed"]) for r, e in entries if e["steps_min"] == e["steps_max"] == 20}
    assert robust == {(r, v) for r in ("parallel", "nospring") for v in (6.0, 8.0)}

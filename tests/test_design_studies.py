"""The design studies, shrunk: each runs, writes its figure and JSON, and says something checkable."""

import json

import numpy as np
import pytest

from biped_slip.cli import main


@pytest.mark.parametrize("name", ["gear-ratio", "speed", "springs", "paper-posture", "robustness"])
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


def test_the_gear_ratio_trade_off_has_the_expected_limits():
    from biped_slip.design_studies import gear_ratio_study

    d = gear_ratio_study(ratios=[5.0, 200.0], variants=("nospring",), workers=1)
    low, high = d["variants"]["nospring"]["peak_torque"]
    power_low, power_high = d["variants"]["nospring"]["peak_power"]
    # low Kg: the joint torque needs large motor torques; high Kg: the reflected inertia Ir Kg^2 does
    assert low > 100 and high > 100 and power_high > 10 * power_low


def test_the_motor_and_the_rule_are_checked(capsys, tmp_path):
    from biped_slip.design_studies import most_stable_touchdown_angle, paper_motor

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

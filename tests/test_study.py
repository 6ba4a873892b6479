"""`biped-slip reproduce`: the paper's study end to end (it takes seconds: nothing to shrink)."""

import json
import re
from pathlib import Path

import pytest

from biped_slip.cli import main
from biped_slip.studies.reproduce import OUR_FILES

README = Path(__file__).resolve().parent.parent / "README.md"
#: one reproduce for the module's tests: they share one xdist worker (--dist loadgroup)
pytestmark = pytest.mark.xdist_group("reproduce")


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("rep")
    (out / "my_notes.txt").write_text("keep me")
    (out / "results.md").write_text("stale")
    # the claim shrunk to one speed and 3 steps (the full one runs 4 speeds, 20 steps, in ~40 s)
    assert main(["reproduce", "--out", str(out), "--quiet", "--claim-speeds", "8", "--claim-steps", "3"]) == 0
    return out


def test_every_file_is_written(reproduced):
    for name in OUR_FILES + (
        "step.html",
        "parallel_rotor.npz",
        "parallel_norotor.npz",
        "nospring_rotor.npz",
        "nospring_norotor.npz",
    ):
        assert (reproduced / name).stat().st_size > 0, name
    assert (reproduced / "my_notes.txt").read_text() == "keep me"  # the user's files survive
    assert (reproduced / "results.md").read_text() != "stale"  # ours are overwritten


def test_results_json_has_every_case_and_the_physics(reproduced):
    d = json.loads((reproduced / "results.json").read_text())
    cases = d["cases"]
    assert set(cases) == {"parallel_rotor", "parallel_norotor", "nospring_rotor", "nospring_norotor", "series_rotor"}
    for name in ("parallel_rotor", "parallel_norotor", "nospring_rotor", "nospring_norotor"):
        c = cases[name]
        assert c["synchronizable"] and c["stance_end"] == "takeoff"
        assert max(c["sync_error"].values()) < 1e-6
        assert len(c["peak_torque"]) == len(c["peak_power"]) == len(c["positive_work"]) == 3
    assert max(cases["parallel_rotor"]["peak_torque"]) < max(cases["nospring_rotor"]["peak_torque"])
    assert max(cases["parallel_norotor"]["peak_torque"]) < max(cases["parallel_rotor"]["peak_torque"])
    assert cases["series_rotor"]["synchronizable"] is False and cases["series_rotor"]["b_prime_norm"] <= 1e-12
    assert cases["series_rotor"]["b_prime_norm_max_random_states"] <= 1e-12
    assert len(d["comparison"]) >= 5 and d["assumptions"]


def test_the_paper_claim_is_answered(reproduced):
    """At 8 m/s both variants need about the motor's whole envelope (share near 1); with the motor's
    bounds applied every torque stays within them (share <= 1, stance and flight) and the answer,
    steps run, is in results.md and results.json."""
    d = json.loads((reproduced / "results.json").read_text())["paper_claim"]
    assert d["speeds"] == [8.0] and d["steps"] == 3 and d["motor"]["largest_power"] == 50e3
    for r in d["variants"].values():
        assert 0.5 < r["peak_utilization"][0] < 2.0
        assert r["steps_completed"][0] in (0, 1, 2, 3)
        if r["steps_completed"][0]:
            assert r["peak_utilization_bounded"][0] <= 1.0 + 1e-9
    md = (reproduced / "results.md").read_text()
    assert "## The paper's claim" in md and "| parallel (50) | 8 |" in md and "| nospring (50) | 8 |" in md


def test_results_md_lists_table_and_assumptions(reproduced):
    md = (reproduced / "results.md").read_text()
    assert "| Quantity | Paper | biped_slip |" in md and "74" in md and "27" in md
    assert "## Assumptions not in the paper" in md and "0.33 rad" in md


def test_readme_table_matches_the_command(reproduced):
    readme = README.read_text()
    block = re.search(r"<!-- results-table:start -->\n(.*?)\n<!-- results-table:end -->", readme, re.S)
    assert block, "README lacks the results table markers"
    md = (reproduced / "results.md").read_text()
    table = md.split("## Comparison with the paper\n\n", 1)[1].split("\n\n", 1)[0]
    assert block.group(1).strip() == table.strip()
    assert (README.parent / "docs" / "results" / "fig3a.png").is_file()


def test_the_torso_robot_beside_the_point_mass_robot(reproduced):
    d = json.loads((reproduced / "results.json").read_text())
    torso = d["torso"]
    assert set(torso) == {"torso_rotor", "torso_norotor", "torso_nospring_rotor", "torso_nospring_norotor"}
    for c in torso.values():
        assert c["stance_end"] == "takeoff" and max(c["sync_error"].values()) <= 1e-9
        assert c["motors"] == ["stance hip", "swing hip", "stance knee", "swing knee"]
        assert c["torso_pitch_peak_error"] <= 1e-9  # it starts upright and at rest: the PD holds it there
        # the torso task's share: what it adds to the CoM task's least-norm torque (it may exceed a
        # motor's own peak where the two have opposite signs)
        assert all(0 <= share < 1e3 for share in c["torso_share"])
        assert max(c["torso_share"]) > 1.0  # holding the torso costs something
    # parallel springs lower the peak torque of the torso robot too (with rotor inertia)
    assert max(torso["torso_rotor"]["peak_torque"]) < max(torso["torso_nospring_rotor"]["peak_torque"])
    md = (reproduced / "results.md").read_text()
    assert "## Beyond the paper: a robot with a torso" in md and "| torso, parallel springs, with rotor inertia |" in md
    torso_page = README.parent / "docs" / "torso.md"
    block = re.search(r"<!-- torso-table:start -->\n(.*?)\n<!-- torso-table:end -->", torso_page.read_text(), re.S)
    assert block, "docs/torso.md lacks the torso table markers"
    table = md.split("## Beyond the paper: a robot with a torso", 1)[1].split("\n\n", 2)[2].split("\n\n", 1)[0]
    assert block.group(1).strip() == table.strip()


def test_unwritable_folder_is_one_line(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["reproduce", "--out", str(blocker / "sub"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "cannot write into" in err

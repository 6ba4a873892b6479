"""The command line, called in-process through main([...])."""

import json

import numpy as np
import pytest

from biped_slip.cli import EXIT_NOT_SYNCHRONIZABLE, main


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("variant,n", [("parallel", 4), ("nospring", 4), ("series", 7)])
def test_model_json(capsys, variant, n):
    code, out, _ = run(capsys, "model", "--variant", variant, "--rotor-inertia", "1.5e-3", "--json")
    d = json.loads(out)
    assert code == 0 and d["variant"] == variant and d["n_stance_coordinates"] == n
    assert d["total_mass"] == 80.0 and d["gear_ratio"] == 50.0
    assert max(d["armature"].values()) == pytest.approx(3.75)
    assert {s["name"] for s in d["springs"]} == {"hip_spring", "stance_knee_spring", "swing_knee_spring"}
    assert d["urdf"].endswith(f"kneed_biped_{variant}.urdf") and d["srdf"].endswith(".srdf")
    if variant == "parallel":
        knee = next(s for s in d["springs"] if s["name"] == "stance_knee_spring")
        assert knee["coordinate"] == "q2" and knee["free_angle"] == pytest.approx(-np.pi / 4)


@pytest.mark.parametrize(
    "args,pattern",
    [
        (["model", "--variant", "nonsense"], "unknown variant 'nonsense'"),
        (["model", "--rotor-inertia", "-1"], "rotor_inertia = -1.0"),
        (["model", "--rotor-inertia", "abc"], "invalid float value"),
        (["gait", "--speed", "-1"], "speed = -1.0"),
        (["gait", "--touchdown-angle", "2"], "touchdown_angle = 2.0"),
        (["simulate", "--q0", "1,2"], "--q0 must be 4"),
    ],
)
def test_errors_are_one_line(capsys, args, pattern):
    code, _, err = run_catching(capsys, args)
    assert code != 0
    assert len(err.strip().splitlines()) == 1 and pattern in err and "Traceback" not in err


def run_catching(capsys, args):
    try:
        code = main(args)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def test_gait_json(capsys):
    code, out, _ = run(capsys, "gait", "--speed", "10", "--touchdown-angle", "0.33", "--policy", "fixed", "--json")
    d = json.loads(out)
    assert code == 0 and set(d["touchdown"]) >= {"alpha", "l_dot", "alpha_dot", "vx", "vy"}
    assert d["stable"] is True and d["verdict"] == "stable"
    assert isinstance(d["eigenvalues"], list) and len(d["eigenvalues"]) == 3


def test_gait_map_writes_png(capsys, tmp_path):
    code, out, _ = run(
        capsys, "gait-map", "--out", str(tmp_path / "m.png"), "--resolution", "3", "--processes", "1", "--quiet"
    )
    assert code == 0 and (tmp_path / "m.png").stat().st_size > 1000


def test_simulate_json_and_series(capsys, tmp_path):
    code, out, _ = run(capsys, "simulate", "--variant", "parallel", "--out", str(tmp_path), "--json")
    d = json.loads(out)
    assert code == 0 and d["synchronizable"] is True and len(d["peak_torque"]) == 3 and len(d["q0"]) == 4
    assert d["sync_error"]["rho"] < 1e-6
    z = np.load(d["trajectory"])
    assert {"t", "q", "qd", "u", "com", "slip", "grf"} <= set(z.files)
    code, out, err = run(capsys, "simulate", "--variant", "series", "--out", str(tmp_path), "--json")
    d = json.loads(out)
    assert code == EXIT_NOT_SYNCHRONIZABLE and d["synchronizable"] is False
    assert d["b_prime_norm"] <= 1e-12 and "motor" in d["reason"]
    assert len(err.strip().splitlines()) == 1


def test_unwritable_output_is_one_line(capsys, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code, _, err = run(capsys, "simulate", "--out", str(blocker / "sub"))
    assert code == 2 and len(err.strip().splitlines()) == 1 and "cannot write" in err


def test_version_is_the_package_metadata(capsys):
    from importlib.metadata import version

    import biped_slip

    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert (
        capsys.readouterr().out.strip()
        == f"biped-slip {version('biped_slip')}"
        == f"biped-slip {biped_slip.__version__}"
    )

"""The documentation site builds with warnings as errors, and its pages render offline."""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

#: one build of the site for the module's tests: they share one xdist worker (--dist loadgroup)
pytestmark = pytest.mark.xdist_group("docs")

ROOT = Path(__file__).resolve().parents[1]
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("docs") / "html"
    env = {**os.environ, "BIPED_SLIP_TEST": "1", "MPLBACKEND": "Agg"}  # the notebooks run shrunk
    proc = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "-E", "-q", "-b", "html", str(ROOT / "docs"), str(out)],
        capture_output=True,
        text=True,
        timeout=900,
        env=env,
    )
    assert proc.returncode == 0, proc.stderr[-4000:]
    return out


def _local_assets(page: Path):
    html = page.read_text()
    refs = re.findall(r'(?:src|href)="([^"#?]+)', html)
    return [r for r in refs if not urlparse(r).scheme and not r.startswith("//") and not r.startswith("mailto")]


@pytest.mark.parametrize(
    "page",
    ["index.html", "notebooks/06_running.html", "study.html", "cli.html", "api.html", "terrain.html", "series.html"],
)
def test_pages_have_no_missing_assets(site, page):
    path = site / page
    assert path.is_file()
    missing = [r for r in _local_assets(path) if not (path.parent / unquote(r)).exists()]
    assert not missing, missing
    text = path.read_text()
    assert "http://" not in re.sub(r'href="http[^"]*"', "", text).split("<body", 1)[0]  # nothing fetched
    if page == "cli.html":  # generated from the parser: every subcommand is there
        for command in ("reproduce", "run", "sweep", "study", "check", "simulate"):
            assert command in text
    if page == "notebooks/06_running.html":
        assert text.count("<img") >= 3 and "completed 3 steps" in text  # executed, with outputs
    if page == "api.html":
        assert "SynchronizationLaw" in text and "run_sweep" in text


@pytest.mark.parametrize("page", ["index.html", "notebooks/06_running.html"])
def test_pages_render_in_headless_chromium_without_console_errors(site, page, tmp_path):
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    assert exe, "headless Chromium is needed (Debian package 'chromium'; .ci/run installs it)"
    shot = tmp_path / "page.png"
    proc = subprocess.run(
        [
            exe,
            *FLAGS,
            f"--user-data-dir={tmp_path / 'profile'}",
            "--enable-logging=stderr",
            "--v=0",
            "--window-size=1100,1400",
            "--virtual-time-budget=3000",
            f"--screenshot={shot}",
            (site / page).as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    console = [ln for ln in proc.stderr.splitlines() if "CONSOLE" in ln]
    errors = [ln for ln in console if "Uncaught" in ln or "Error" in ln.split("CONSOLE", 1)[1].split("source:")[0]]
    assert not errors, errors
    assert not [ln for ln in proc.stderr.splitlines() if "ERR_FILE_NOT_FOUND" in ln]
    import matplotlib.image as mpimg
    import numpy as np

    img = (mpimg.imread(shot)[:, :, :3] * 255).astype(int)
    assert len(np.unique(img.reshape(-1, 3) // 8, axis=0)) > 30, "a blank page"


NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_every_notebook_ran_in_the_build_without_errors(site, path):
    """The build executes every notebook (nb_execution_mode "force", errors raise); myst-nb leaves the
    executed copies beside the site: every code cell ran, none printed an error."""
    import nbformat

    executed = site.parent / "jupyter_execute" / "notebooks" / path.name
    nb = nbformat.read(executed, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and all(c.get("execution_count") for c in code)
    errors = [o for c in code for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors
    assert any(c.get("outputs") for c in code)

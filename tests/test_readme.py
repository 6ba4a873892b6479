"""The README is the front page: at most 250 lines, its quickstart two commands (the second is what CI
runs), every command named, and every capability's chapter on the docs site."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_quickstart_has_two_commands_and_ci_runs_the_second():
    readme = (ROOT / "README.md").read_text()
    quick = readme.split("## Quickstart", 1)[1].split("##", 1)[0]
    block = re.search(r"```bash\n(.*?)```", quick, re.S).group(1).strip().splitlines()
    assert block == ["pip install . && biped-slip reproduce", 'pip install ".[test]" && pytest']
    ci = (ROOT / ".ci" / "run").read_text()
    assert block[1] in ci


def test_readme_names_every_subcommand():
    from biped_slip.cli import build_parser

    readme = (ROOT / "README.md").read_text()
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    for name in sub.choices:
        assert f"biped-slip {name}" in readme


#: The capabilities whose chapters the docs site must have (docs/<page>.md, in its toctree).
CAPABILITY_PAGES = ("running", "motors", "plant", "terrain", "torso", "series", "studies", "own_robot", "performance")


def test_the_readme_is_a_front_page():
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= 250
    index = (ROOT / "docs" / "index.md").read_text()
    for page in (*CAPABILITY_PAGES, "notes", "changelog", "assumptions"):
        assert (ROOT / "docs" / f"{page}.md").is_file(), page
        assert f"\n{page}\n" in index, f"{page} not in the docs' toctree"
    for page in CAPABILITY_PAGES:
        assert f"docs/{page}.md" in readme, f"the README does not point at docs/{page}.md"

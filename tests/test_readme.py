"""The README's quickstart: two commands, the second is what CI runs."""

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

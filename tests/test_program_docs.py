"""agents/README.md's table of programs agrees with the programs: every one is listed, and every
option a row shows is one its parser takes, with the choices the parser gives."""

import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
AGENTS_README = ROOT / "agents" / "README.md"
# Programs without options: they rewrite their CSV files.
NO_OPTIONS = {"agents.references.figure_eight", "agents.references.rounded_square"}


def program_rows() -> dict[str, str]:
    """Each ``python -m agents.X`` of the table's first column, with that row's first cell."""
    rows = {}
    for line in AGENTS_README.read_text().splitlines():
        if not line.startswith("| `python -m agents."):
            continue
        cell = line.split(" | ")[0]
        for module in re.findall(r"python -m (agents(?:\.\w+)+)", cell):
            rows[module] = cell
    return rows


def runnable_modules() -> set[str]:
    """Every module under agents/ that runs as a program."""
    found = set()
    for path in (ROOT / "agents").rglob("*.py"):
        if 'if __name__ == "__main__":' in path.read_text():
            found.add(".".join(path.relative_to(ROOT).with_suffix("").parts))
    return found


def help_text(module: str, capsys) -> str:
    with pytest.raises(SystemExit) as exit_:
        importlib.import_module(module).main(["--help"])
    assert exit_.value.code == 0
    return capsys.readouterr().out


def test_the_table_lists_every_program():
    assert runnable_modules() - set(program_rows()) == set()


@pytest.mark.parametrize("module", sorted(set(program_rows()) - NO_OPTIONS))
def test_a_rows_options_and_choices_are_the_programs(module, capsys):
    text = help_text(module, capsys)
    cell = program_rows()[module].replace("\\|", "|")
    for option in re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", cell):
        assert re.search(rf"(?<![\w-]){option}(?![\w-])", text), f"{module}: {option}"
    # Choices a row spells out, `--opt {a,b}` or `--opt a|b`, are all the parser's;
    # `{a,b,...}` shows some of them.
    pattern = r"(--[a-z-]+) (?:\{([a-z_0-9,.]+)\}|([a-z_0-9]+(?:\|[a-z_0-9]+)+))"
    for option, braced, piped in re.findall(pattern, cell):
        shown = set(re.split("[,|]", braced or piped))
        listed = re.search(rf"{option} \{{([^}}]*)\}}", text)
        assert listed, f"{module}: {option} has no choices"
        choices = set(listed.group(1).split(","))
        if "..." in shown:
            assert shown - {"..."} < choices, f"{module}: {option}"
        else:
            assert shown == choices, f"{module}: {option}"

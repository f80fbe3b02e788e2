"""The docs as a user reads them: every Python block of README.md and docs/ runs as it stands
(or is marked ``<!-- fragment ... -->`` on the line before it), a ``print(...)`` whose comment
starts with a number prints that number, and no page quotes a make target's time except the
README's table, which is generated from docs/times.csv."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import pytest

from hexagait.infra import times

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^(\s*)```python\s*$")
PROMISE = re.compile(r"^\s*print\((.*)\)\s*#\s*(-?\d+(?:\.\d+)?)\b")


def python_blocks(path: Path) -> list[tuple[int, str, bool]]:
    """(line, code, is_fragment) for every ```python block of a page."""
    lines = path.read_text().splitlines()
    out = []
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        indent, start = len(m.group(1)), i + 1
        fragment = i > 0 and lines[i - 1].strip().startswith("<!-- fragment")
        body = []
        i += 1
        while i < len(lines) and lines[i].strip() != "```":
            body.append(lines[i][indent:])
            i += 1
        out.append((start, "\n".join(body) + "\n", fragment))
        i += 1
    return out


BLOCKS = [
    pytest.param(code, id=f"{path.relative_to(ROOT)}:{line}")
    for path in PAGES
    for line, code, fragment in python_blocks(path)
    if not fragment
]


def test_the_pages_have_blocks_to_run():
    assert len(BLOCKS) >= 5


@pytest.mark.parametrize("code", BLOCKS)
def test_python_block_runs_as_it_stands(code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # files the block writes stay in the test's directory
    promised = [m.group(2) for line in code.splitlines() if (m := PROMISE.match(line))]
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "<docs block>", "exec"), {"__name__": "__docs__"})
    printed = out.getvalue().split()
    for number in promised:
        assert number in printed, f"the block promises {number}; it printed {out.getvalue()!r}"


#: A make target's time quoted in prose ("about 15 minutes", "12 min on 2 cores").
TIME_QUOTE = re.compile(r"\babout \d+(?:\.\d+)? ?(?:minutes|min|hours|h|seconds)\b")


@pytest.mark.parametrize("path", [ROOT / "Makefile", *PAGES], ids=lambda p: p.name)
def test_no_page_quotes_an_estimated_time(path):
    text = path.read_text()
    if path.name == "README.md":
        text = text.replace(times.block(text), "")
    assert not TIME_QUOTE.findall(text), f"{path.name}: a time not from docs/times.csv"


def test_readme_table_is_the_times_file():
    readme = (ROOT / "README.md").read_text()
    recorded = times.read_times(ROOT / "docs" / "times.csv")
    table = times.markdown_table(recorded, times.block_targets(readme))
    assert times.block(readme) == table, "README's table differs from docs/times.csv"


def test_timed_records_a_row_and_the_readme(tmp_path):
    """``hexagait timed`` writes the target's row and rewrites the README's block from it."""
    from click.testing import CliRunner

    from hexagait.cli import main

    readme = tmp_path / "README.md"
    readme.write_text(
        f"intro\n{times.BEGIN}\n| target | what it does |\n|---|---|\n"
        f"| `make demo` | a demo | x |\n{times.END}\nafter\n"
    )
    csv_file = tmp_path / "times.csv"
    args = ["timed", "demo", "--file", str(csv_file), "--readme", str(readme), "--"]
    result = CliRunner().invoke(main, [*args, "python", "-c", "pass"])
    assert result.exit_code == 0, result.output
    row = times.read_times(csv_file)["demo"]
    assert row.status == 0 and row.wall_s >= 0 and row.bench_eps > 0
    text = readme.read_text()
    assert text.startswith("intro\n") and text.endswith("after\n")
    assert "| `make demo` | a demo | " in times.block(text)
    failed = CliRunner().invoke(main, [*args, "python", "-c", "raise SystemExit(4)"])
    assert failed.exit_code == 4
    assert times.read_times(csv_file)["demo"].status == 4
    assert "failed (4)" in times.block(readme.read_text())


def test_a_damaged_times_file_is_named(tmp_path):
    bad = tmp_path / "times.csv"
    bad.write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="not a times file"):
        times.read_times(bad)

"""One writer for every JSON sidecar (``infra.logs.write_sidecar``): ``format`` first, so a
sidecar and one written before sidecars carried their format differ by that one line; readers
take both (a resume reads old directories)."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from hexagait.cli import main
from hexagait.infra import logs
from hexagait.methods.evolution.run import FORMAT as EVOLUTION_FORMAT
from hexagait.sim.episode import LOG_FORMAT

SECTIONS = {"summary": {"r_gp": 1.5, "phases": [None, 0.25]}, "config": {"seed": 1}, "log": "x"}


def _without_format_line(text: str) -> str:
    lines = text.splitlines(keepends=True)
    assert lines[1].startswith('  "format": ')
    return "".join(lines[:1] + lines[2:])


def test_format_is_the_first_key_and_its_line_is_all_that_is_added(tmp_path):
    new = logs.write_sidecar(tmp_path / "new.json", "hexagait-test/1", **SECTIONS)
    old = logs.write_json(tmp_path / "old.json", SECTIONS)
    data = json.loads(new.read_text())
    assert list(data) == ["format", *SECTIONS]  # the sections in the order given
    assert data["format"] == "hexagait-test/1"
    assert _without_format_line(new.read_text()) == old.read_text()


@pytest.mark.parametrize("fmt", ["", "test/1", "hexagait-test", "hexagait-Test/1", "hexagait-x/0"])
def test_a_format_not_of_the_form_kind_and_version_is_refused(fmt, tmp_path):
    with pytest.raises(ValueError, match="hexagait-<kind>/<n>"):
        logs.write_sidecar(tmp_path / "s.json", fmt, **SECTIONS)
    with pytest.raises(ValueError, match="`format`"):
        logs.write_sidecar(tmp_path / "s.json", "hexagait-test/1", format="hexagait-test/2")
    assert not (tmp_path / "s.json").exists()


def test_readers_take_an_old_sidecar_without_format_and_refuse_another_format(tmp_path):
    new = logs.write_sidecar(tmp_path / "new.json", "hexagait-test/1", **SECTIONS)
    old = logs.write_json(tmp_path / "old.json", SECTIONS)
    assert logs.read_sidecar(new, "hexagait-test/1")["summary"] == SECTIONS["summary"]
    assert logs.read_sidecar(old, "hexagait-test/1") == SECTIONS
    with pytest.raises(ValueError, match=r"new\.json.*hexagait-test/1.*hexagait-other/1"):
        logs.read_sidecar(new, "hexagait-other/1")
    logs.write_text(tmp_path / "list.json", "[1, 2]\n")
    with pytest.raises(ValueError, match=r"list\.json: not a readable sidecar"):
        logs.read_sidecar(tmp_path / "list.json", "hexagait-test/1")


def test_the_commands_sidecars_carry_their_format_first(tmp_path):
    """score's log.json and evolve's evolve.json, read back by the reader that checks it."""
    runner = CliRunner()
    r = runner.invoke(main, ["score", "--gait", "tripod", "--out", str(tmp_path / "score")])
    assert r.exit_code == 0, r.stderr
    args = ["evolve", "--leg", "0", "--generations", "1", "--population", "4"]
    args += ["--min-population", "4", "--executor", "inline", "--out", str(tmp_path / "evo")]
    r = runner.invoke(main, args)
    assert r.exit_code == 0, r.stderr
    for path, fmt in (
        (tmp_path / "score" / "log.json", LOG_FORMAT),
        (tmp_path / "evo" / "evolve.json", EVOLUTION_FORMAT),
    ):
        data = json.loads(path.read_text())
        assert next(iter(data)) == "format" and data["format"] == fmt
        assert logs.read_sidecar(path, fmt) == data

"""The thesis's findings checked on study results (hexagait.study.findings, `hexagait findings`)."""

from __future__ import annotations

from click.testing import CliRunner

from hexagait.cli import main
from hexagait.study import write_results
from hexagait.study.findings import findings_table, study_findings


def _rows(scores: dict[tuple[str, str], list[float | None]]) -> list[dict]:
    return [
        {"method": m, "legs": legs, "r_gp": r}
        for (m, legs), values in scores.items()
        for r in values
    ]


def test_findings_compare_medians_spreads_and_worst_runs():
    rows = _rows(
        {
            ("evolve", "0"): [30.0, 31.0, 32.0],
            ("adapt", "0"): [20.0, 21.0, 22.0],
            ("miguel", "0"): [0.0, 10.0, 35.0],
            ("evolve", "4"): [30.0, 31.0],
            ("adapt", "4"): [5.0, 25.0, 26.0],
            ("miguel", "4"): [10.0, 11.0, None],  # one failed run
        }
    )
    f = study_findings(rows)
    assert f["evolution_upper_bound"] == {"0": True, "4": True}
    assert f["evolution_beats_every_online_run"] == {"0": False, "4": True}
    assert f["proposed_beats_competitor"] == {"0": True, "4": True}
    assert f["proposed_half_spread"] == {"0": True, "4": False}
    # a failed competitor run is worse than any scored run
    assert f["proposed_better_worst"] == {"0": True, "4": True}
    table = findings_table({"here": rows})
    assert "| proposed method's std at most half the competitor's | 4 | yes | **no** |" in table


def test_findings_command_reads_studies(tmp_path):
    rows = _rows({("evolve", "2"): [3.0], ("adapt", "2"): [2.0], ("miguel", "2"): [1.0]})
    for name in ("a", "b"):
        d = tmp_path / name
        d.mkdir()
        write_results(
            d / "results.csv",
            [
                {**r, "run": i, "seed": i, "status": "ok" if r["r_gp"] is not None else "blew_up"}
                for i, r in enumerate(rows)
            ],
        )
    out = tmp_path / "f.md"
    r = CliRunner().invoke(
        main, ["findings", str(tmp_path / "a"), str(tmp_path / "b"), "--out", str(out)]
    )
    assert r.exit_code == 0, r.output
    assert "| leg lost | method | a | b |" in r.output and out.read_text() == r.output
    r = CliRunner().invoke(main, ["findings", str(tmp_path)])
    assert r.exit_code == 2 and "no results.csv" in r.output

"""``hexagait findings``: which of the thesis's findings hold in one or more studies."""

from __future__ import annotations

from pathlib import Path

import click

from hexagait.cli import base
from hexagait.infra import logs


def _results(path: Path) -> Path:
    results = path / "results.csv" if path.is_dir() else path
    if not results.is_file():
        raise ValueError(f"{path}: no results.csv (run `hexagait experiment` first)")
    return results


@base.main.command()
@click.argument("studies", nargs=-1, required=True, metavar="STUDY...")
@click.option(
    "--name",
    "names",
    multiple=True,
    help="Column name for each study, in order [default: the study directory's name]; "
    "studies given the same name are combined (e.g. one per method).",
)
@base.output_option("Also write the Markdown tables to this file.", directory=False)
@click.option(
    "--power",
    is_flag=True,
    help="Also estimate, for every pair left not settled, how many runs per method would "
    "settle it with 80 % power at the 5 % level (Holm-adjusted), by resampling the measured "
    "runs (seeded).",
)
@base.json_option
@base.user_errors
def findings(studies, names, out, power, as_json) -> None:
    """Check the thesis's findings on studies (directories or results.csv files).

    Prints two Markdown tables: the median r_GP [95 % bootstrap interval] per scenario and
    method in each study, and for each finding and scenario its verdict: holds, reversed or
    not settled (Holm-adjusted Mann-Whitney p >= 0.05 over the study's pairs), with A12
    [interval] and the adjusted p; the spread finding by the interval of the std ratio; the
    worst-run findings as extremes (yes / no, no test). docs/robustness.md explains them.
    A severity study (experiment --damage) gives a table of drop against keep at every damage
    point and method instead.
    """
    from hexagait.study import (
        findings_table,
        holding,
        medians_table,
        policy_table,
        read_results,
        score_rows,
        settle_table,
        study_findings,
    )

    paths = [_results(Path(s)) for s in studies]
    if names and len(names) != len(paths):
        raise ValueError(f"--name given {len(names)} times for {len(paths)} studies")
    labels = list(names) or [p.parent.name if p.name == "results.csv" else p.stem for p in paths]
    rows: dict[str, list] = {}
    runs: dict[str, list] = {}
    for label, p in zip(labels, paths, strict=True):  # studies given one name are combined
        read = read_results(p)
        runs.setdefault(label, []).extend(read)
        rows.setdefault(label, []).extend(score_rows(read))
    text = ""
    if any(rows.values()):
        text = medians_table(rows) + "\n" + findings_table(rows)
    for label, mine in runs.items():  # a severity study: drop against keep
        table = policy_table(mine)
        if table:
            text += ("\n" if text else "") + (f"{label}: " if len(runs) > 1 else "") + table
    if power:
        text += "\n" + settle_table(rows)
    if out is not None:
        logs.write_text(out, text)
    data = {label: holding(study_findings(r)) for label, r in rows.items()}
    base.emit(data, as_json, lambda: click.echo(text, nl=False))

"""``hexagait plot``: the study's figures and Table 1, or the figure of one run."""

from __future__ import annotations

from pathlib import Path

import click

from hexagait.cli import base


def _kind(path: Path) -> tuple[str, Path]:
    """('study', results.csv) or ('run', log.csv); ValueError for anything else."""
    from hexagait.infra import read_header
    from hexagait.sim import is_log_header
    from hexagait.study import is_results_header

    if path.is_dir():
        results = path / "results.csv"
        if not results.is_file():
            raise ValueError(f"{path}: a directory without a results.csv (not a study)")
        return "study", results
    if not path.exists():
        raise ValueError(f"{path}: no such file or directory")
    header = read_header(path)
    if is_results_header(header):
        return "study", path
    if is_log_header(header):
        return "run", path
    raise ValueError(f"{path}: neither a study's results.csv nor a run's CSV log")


@base.main.command()
@click.argument("inputs", nargs=-1, required=True, metavar="FILE_OR_DIR...")
@base.output_option("Output directory (default: <study>/figures, or beside a run's log).")
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["png", "svg", "pdf"]),
    default="png",
    show_default=True,
    help="Figure file format.",
)
@base.user_errors
def plot(inputs: tuple[str, ...], out: Path | None, fmt: str) -> None:
    """Draw the figures of a study (its directory or results.csv) or of a run's CSV log.

    A study gives Table 1 (table1.md, table1.csv) and the thesis's figures 2 and 6-21; a
    figure whose data the study lacks is skipped with a notice on stderr. A run's log gives
    its adaptation figure. The written files are printed, one per line.
    """
    from hexagait.figures import check_format, plot_run, plot_study
    from hexagait.sim import read_log
    from hexagait.study import load_study

    check_format(fmt)
    # read and check every input before writing anything
    items = [_kind(Path(p)) for p in inputs]
    studies = [p for kind, p in items if kind == "study"]
    if out is not None and len({p.resolve() for p in studies}) > 1:
        raise ValueError("--out with several studies would overwrite their figures; plot one")
    loaded = {p: load_study(p) for p in studies}
    for kind, path in items:
        if kind == "run":
            read_log(path)
    for kind, path in items:
        if kind == "study":
            written = plot_study(loaded[path].root, out, fmt, study=loaded[path])
        else:
            written = plot_run(path, out, fmt)
        for w in written:
            click.echo(str(w))

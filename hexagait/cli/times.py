"""``hexagait timed``: run a make target's commands and record what they cost in the times
file (``infra.times``), and the README's table of make targets with it."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import click

from hexagait.cli import base

#: Episodes of the machine's bench figure: enough for a CPU-time reading within a few percent.
BENCH_EPISODES = 3


def bench_figure(episodes: int = BENCH_EPISODES) -> float:
    """PyBullet episodes of the intact tripod (5 MCs, lean sensing, as the evolution scores
    them) per CPU-second of this process, after one warm-up episode."""
    from hexagait.methods import score_rhythm
    from hexagait.model import TRIPOD

    score_rhythm(TRIPOD, full=False)
    start = time.process_time()
    for _ in range(episodes):
        score_rhythm(TRIPOD, full=False)
    return episodes / (time.process_time() - start)


@base.main.command(context_settings={"ignore_unknown_options": True})
@click.argument("target")
@click.argument("command", nargs=-1, required=True, type=click.UNPROCESSED)
@click.option(
    "--file",
    "times_file",
    type=click.Path(dir_okay=False, path_type=Path),
    default=Path("docs/times.csv"),
    show_default=True,
    help="The times file to record the run in (one row per target).",
)
@click.option(
    "--readme",
    type=click.Path(dir_okay=False, path_type=Path),
    default=Path("README.md"),
    show_default=True,
    help="The README whose generated table of make targets is rewritten from the file.",
)
@base.user_errors
def timed(target: str, command: tuple[str, ...], times_file: Path, readme: Path) -> None:
    """Run COMMAND as make target TARGET and record its wall time, CPU time, load and the
    machine's bench figure in the times file; exit with COMMAND's status.

    Every make target that takes minutes runs through this, so the times that README.md
    quotes are the ones its runs wrote (docs/times.csv).
    """
    from hexagait.infra import measure, read_times, update_readme, write_times

    times = read_times(times_file)
    row = measure(target, command, bench_figure, Path.cwd())
    times[target] = row
    write_times(times_file, times)
    if readme.exists():  # from the file as written, so the table shows its rounded values
        update_readme(readme, read_times(times_file))
    sys.exit(row.status)

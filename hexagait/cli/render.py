"""``hexagait render``: a logged walk as an animated GIF (headless software renderer)."""

from __future__ import annotations

from pathlib import Path

import click

from hexagait.cli import base


@base.main.command()
@click.argument("log", type=click.Path(dir_okay=False, path_type=Path))
@base.output_option("GIF to write (default: next to the log, <log>.gif).", directory=False)
@click.option(
    "--start",
    "start_mc",
    type=float,
    default=0.0,
    show_default=True,
    help="First MC to render (0 = the beginning).",
)
@click.option("--end", "end_mc", type=float, default=None, help="Stop before this MC.")
@click.option(
    "--speed",
    type=click.FloatRange(min=0.05),
    default=2.0,
    show_default=True,
    help="Simulated seconds per second of GIF.",
)
@click.option("--fps", type=click.FloatRange(1, 50), default=15.0, show_default=True)
@click.option("--size", type=(int, int), default=(480, 360), show_default=True, metavar="W H")
@click.option("--max-frames", type=click.IntRange(1), default=600, show_default=True)
@base.damage_option
@base.user_errors
def render(log, out, start_mc, end_mc, speed, fps, size, max_frames, damage) -> None:
    """Render a run's CSV log (from score, adapt, miguel) to an animated GIF.

    The robot is drawn as the run's sidecar describes it; --damage short:J=F draws a leg
    shortened on top of that (the other kinds are in the logged joint angles).
    """
    from hexagait.figures import render_log

    if not log.is_file():
        raise ValueError(f"{log}: no such file")
    out = out or log.with_suffix(".gif")
    path = render_log(
        log, out, start_mc, end_mc, speed, fps, tuple(size), max_frames, base.damage_from(damage)
    )
    click.echo(f"gif       {path}")

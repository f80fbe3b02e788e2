"""``hexagait miguel``: the sensory-feedback competitor (Miguel-Blanco & Manoonpong 2020)."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from .. import logs
from .base import (
    EXIT_RUN_FAILED,
    emit,
    fmt_phases,
    gui_option,
    json_option,
    leg_option,
    leg_tag,
    main,
    out_option,
    setup_from,
    user_errors,
    walkable_legs,
    weights_option,
)


@main.command()
@leg_option
@click.option(
    "--seed",
    type=click.IntRange(min=0),
    default=0,
    show_default=True,
    help="Seeds the random CPG start states.",
)
@click.option(
    "--cycles",
    type=int,
    default=25,
    show_default=True,
    help="MCs of 222 iterations to walk (r_GP uses the final five).",
)
@click.option(
    "--fixed-alpha",
    type=float,
    default=None,
    metavar="A",
    help="Ablation: hold the feedback weight alpha at A instead of learning it.",
)
@click.option(
    "--learner",
    type=click.Choice(["rescaled", "original"]),
    default="rescaled",
    show_default=True,
    help="The alpha learner: 'rescaled' (rectified error, alpha in [0, 1], constants "
    "rescaled to our CPG rate) or 'original' (the literal constants, signed error, "
    "unbounded alpha; an ablation).",
)
@out_option
@json_option
@weights_option
@gui_option
@user_errors
def miguel(legs, seed, cycles, fixed_alpha, learner, out, as_json, weights) -> None:
    """Walk with per-leg CPGs coupled only through load feedback, legs already amputated.

    Prints r_GP over the final five MCs and the rhythm the feet expressed there (swing starts
    relative to leg 3, or leg 2 when 3 is amputated), the per-leg swing durations and the
    learned feedback weights alpha.
    """
    from ..episode import SCORE_CYCLES, write_run
    from ..miguel import MiguelParams, config, run_miguel

    amputated = walkable_legs(legs)
    if cycles < SCORE_CYCLES:
        raise ValueError(f"--cycles must be at least {SCORE_CYCLES}: r_GP uses a 5-MC window")
    params = MiguelParams(fixed_alpha=fixed_alpha, learner=learner)
    setup = setup_from(weights)
    out = out or Path("runs") / "miguel" / f"{leg_tag(amputated)}-seed{seed}"
    logs.ensure_dir(out)
    result, data = run_miguel(amputated, seed, cycles, setup, params)
    cfg = config(params, amputated, seed, cycles)
    paths = write_run(out, "log", result, data, cfg, setup)
    data["log"] = str(paths["csv"])

    def human() -> None:
        r = data["r_gp"]
        click.echo(f"r_GP      {r:.2f}" if r is not None else f"r_GP      none ({data['status']})")
        ref = data["phase_reference_leg"]
        click.echo(f"phases    {fmt_phases(data['phases'])}  (leg {ref} at 0)")
        swing = data["swing"]
        click.echo(f"swing     {'-' if swing is None else f'{swing:.3f}'} (mean of the legs)")
        click.echo(f"per leg   {fmt_phases(data['swing_durations'])}")
        alphas = ("  -  " if a is None else f"{a:+.4f}" for a in data["alpha"])
        click.echo("alpha     " + ", ".join(alphas))
        period = data["period_iterations"]
        click.echo(f"period    {'-' if period is None else f'{period:.1f}'} iterations")
        dx, dy = data["distance_m"]
        click.echo(f"distance  {dx:.3f} m forward, {dy:+.3f} m left")
        click.echo(f"log       {paths['csv']}")

    emit(data, as_json, human)
    if result.status != "ok":
        click.echo(f"hexagait: run failed: {result.status}", err=True)
        sys.exit(EXIT_RUN_FAILED)

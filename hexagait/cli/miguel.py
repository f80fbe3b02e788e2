"""``hexagait miguel``: the sensory-feedback competitor (Miguel-Blanco & Manoonpong 2020)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from hexagait.cli import base
from hexagait.cli.options import config_options
from hexagait.infra import logs
from hexagait.methods.miguel import DEFAULT_CYCLES, MiguelParams
from hexagait.model import Scenario


@base.main.command()
@click.option(
    "--seed",
    type=click.IntRange(min=0),
    default=None,
    help="Seeds the random CPG start states [default: 0].",
)
@click.option(
    "--cycles",
    type=int,
    default=DEFAULT_CYCLES,
    show_default=True,
    help="MCs of 222 iterations to walk (r_GP uses the final five).",
)
@click.option(
    "--fixed-alpha",
    default=None,
    metavar="A[,A...]",
    help="Ablation: hold the feedback weight alpha at A instead of learning it. A comma "
    "list (or --seeds) runs a sensitivity sweep: every A, and the learned alpha with each "
    "--learner, over every seed.",
)
@click.option(
    "--seeds",
    default=None,
    metavar="LIST",
    help="Sweep over these seeds, e.g. 0-9 or 0,3,5-7 (instead of --seed).",
)
@click.option(
    "--learner",
    "learners",
    type=click.Choice(["rescaled", "original"]),
    multiple=True,
    help="The alpha learner [default: rescaled]: 'rescaled' (rectified error, alpha in "
    "[0, 1], constants rescaled to our CPG rate) or 'original' (the literal constants, "
    "signed error, unbounded alpha; an ablation). A sweep may repeat it.",
)
@config_options(MiguelParams, ["drive"])
@base.executor_options
@base.run_options
@base.gui_option
@base.user_errors
@base.condition_options()
def miguel(
    condition,
    seed,
    cycles,
    fixed_alpha,
    seeds,
    learners,
    drive,
    pool,
    target,
    gui,
) -> None:
    """Walk with per-leg CPGs coupled only through load feedback, legs already amputated.

    Prints r_GP over the final five MCs and the rhythm the feet expressed there (swing starts
    relative to the reference leg: 3, 2 when 3 is amputated, 5 when both hind legs are), the
    per-leg swing durations and the learned feedback weights alpha.

    With a comma list for --fixed-alpha or with --seeds it runs the sensitivity sweep
    instead, e.g. `hexagait miguel --leg 4 --fixed-alpha 0,0.01,0.03 --seeds 0-9`, and prints
    the median r_GP per alpha; every run's files go to --out/<condition>/seed<S>/ and the
    summary to --out/sweep.json and sweep.csv.
    """
    from hexagait.checks import parse_alphas, parse_seeds
    from hexagait.sim import check_cycles

    amputated = condition.told()
    check_cycles(cycles)
    alphas = parse_alphas(fixed_alpha) if fixed_alpha is not None else ()
    sweep = seeds is not None or len(alphas) > 1
    setup = target.setup(gui)
    if sweep:
        if seed is not None:
            raise ValueError("--seed is for one run; a sweep takes --seeds")
        if condition.injury is not None:
            raise ValueError("--damage is for one run, not for a sweep")
        _sweep(
            amputated,
            alphas,
            parse_seeds(seeds or "0"),
            learners or ("rescaled",),
            drive,
            cycles,
            setup,
            pool,
            target.out,
            target.as_json,
        )
        return
    if pool.chosen:
        raise ValueError("--workers, --executor and --scheduler are for a sweep (--seeds)")
    if len(learners) > 1:
        raise ValueError("--learner: one run takes one learner; a sweep (--seeds) may take both")
    seed = 0 if seed is None else seed
    params = MiguelParams(
        fixed_alpha=alphas[0] if alphas else None,
        learner=learners[0] if learners else "rescaled",
        drive=drive,
    )
    _single(condition, seed, cycles, params, setup, target.out, target.as_json)


def _single(condition, seed, cycles, params, setup, out, as_json) -> None:
    from hexagait.methods.miguel import config, run_miguel

    amputated = condition.told()
    out = out or base.run_dir("miguel", condition, seed)
    logs.ensure_dir(out)
    result, data = run_miguel(condition, seed, cycles, setup, params)
    cfg = config(params, amputated, seed, cycles)
    cfg["damage"] = data["damage"]

    def human(data: dict[str, Any], paths: dict[str, Path]) -> None:
        r = data["r_gp"]
        click.echo(f"r_GP      {r:.2f}" if r is not None else f"r_GP      none ({data['status']})")
        ref = data["phase_reference_leg"]
        click.echo(f"phases    {base.fmt_phases(data['phases'])}  (leg {ref} at 0)")
        swing = data["swing"]
        click.echo(f"swing     {'-' if swing is None else f'{swing:.3f}'} (mean of the legs)")
        click.echo(f"per leg   {base.fmt_phases(data['swing_durations'])}")
        alphas = ("  -  " if a is None else f"{a:+.4f}" for a in data["alpha"])
        click.echo("alpha     " + ", ".join(alphas))
        period = data["period_iterations"]
        click.echo(f"period    {'-' if period is None else f'{period:.1f}'} iterations")
        dx, dy = data["distance_m"]
        click.echo(f"distance  {dx:.3f} m forward, {dy:+.3f} m left")
        click.echo(f"log       {paths['csv']}")

    base.finish_run(out, result, data, cfg, setup, as_json, human)


def _sweep(amputated, alphas, seeds, learners, drive, cycles, setup, where, out, as_json) -> None:
    from hexagait.checks import run_alpha_sweep

    params = MiguelParams(drive=drive)
    out = out or Path("runs") / "miguel-sweep" / f"{Scenario(amputated).file_tag}-{drive}"
    logs.ensure_dir(out)
    ex = where.start(setup)
    try:
        data = run_alpha_sweep(amputated, alphas, seeds, cycles, setup, params, learners, ex, out)
    finally:
        ex.shutdown()
    data["out"] = str(out)

    def human() -> None:
        click.echo(
            f"amputated {', '.join(map(str, amputated)) or 'none'}, drive {drive}, "
            f"seeds {len(seeds)}, {cycles} MCs"
        )
        click.echo(f"{'condition':<20} {'median r_GP':>12} {'median speed':>13} {'failed':>7}")
        for c in data["conditions"]:
            r, v = c["median_r_gp"], c["median_speed"]
            click.echo(
                f"{c['condition']:<20} {'-' if r is None else f'{r:.1f}':>12} "
                f"{'-' if v is None else f'{v:.4f}':>13} {c['failed']:>7}"
            )
        click.echo(f"summary   {out / 'sweep.json'}, {out / 'sweep.csv'}")

    base.emit(data, as_json, human)

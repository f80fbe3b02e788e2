"""``hexagait evolve``: the evolution-algorithm upper bound (thesis 5.3)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import click

from hexagait.cli import base
from hexagait.cli.long import LongRun
from hexagait.cli.options import config_from, config_options, in_flags
from hexagait.methods.evolution import EvolutionConfig
from hexagait.model import THESIS_SCENARIOS, Scenario


@base.main.command()
@click.option(
    "--seed", type=int, default=0, help="Seed of the algorithm's random draws.", **base.SHOWN
)
@config_options(EvolutionConfig)
@base.search_run_options("Simulations", "generation")
@base.run_options
@base.search_option
@base.user_errors
@base.condition_options(base.policy_option)
def evolve(
    condition,
    seed,
    pool,
    batch_size,
    resume,
    target,
    search,
    **evolution,
) -> None:
    """Evolve the free swing starts against r_GP (thesis Algs. 1-2).

    With --leg J: one scenario. Without --leg: the thesis's three scenarios, legs 0, 4 and 2,
    in turn, each in its own subdirectory of --out. Checkpoints after every generation;
    --resume continues an interrupted run with the same result as an uninterrupted one.
    With --search-sim the generations run on the search's settings and the search's 30 best
    are walked again on --sim; the reported bests are those re-walks.
    """
    from hexagait.methods.evolution import EvolutionRun, fresh_note

    config = config_from(EvolutionConfig, evolution)
    setup = target.setup()
    search_setup = base.search_setup_from(setup, search)
    if condition.damage.injuries:
        conditions = [condition]
        root = target.out_or(base.run_dir("evolve", condition, seed))
        dirs = [root]
    else:
        conditions = [Scenario(s).condition for s in THESIS_SCENARIOS]
        root = target.out_or(Path("runs") / "evolve" / f"thesis-seed{seed}")
        dirs = [root / Scenario(s).file_tag for s in THESIS_SCENARIOS]
    # check every scenario's directory before the first simulation
    runs = [
        EvolutionRun(config, c, seed, setup, d, search_setup)
        for c, d in zip(conditions, dirs, strict=True)
    ]
    for run in runs:
        run.open(resume)
    fresh = [run.out for run in runs if run.started_fresh]
    if fresh:
        click.echo(f"hexagait: {in_flags(fresh_note(fresh))}", err=True)

    summaries: list[dict[str, Any]] = []
    with LongRun(target.as_json) as drive:
        ex = drive.start(pool, search_setup or setup)
        for run in runs:
            t0 = time.perf_counter()
            summaries.append(_run_one(drive, run, ex, batch_size))
            if not target.as_json:
                _report(summaries[-1], run, time.perf_counter() - t0)

    for s, d in zip(summaries, dirs, strict=True):
        s["out"] = str(d)
    data = summaries[0] if len(runs) == 1 else {"scenarios": summaries}
    failed = any(s["best"] is None for s in summaries)
    # the human report was printed run by run
    drive.finish(data, lambda: None, "no individual walked without failing" if failed else None)


def _run_one(drive: LongRun, run, pool, batch_size: int | None) -> dict[str, Any]:
    per_gen = run.config.evaluations()
    total = run.config.generations
    leg = ",".join(map(str, run.amputated))

    def desc(finished: int) -> str:  # the generation being simulated
        return f"leg {leg} gen {min(finished + 1, total)}/{total}"

    def on_generation(bar, p: dict[str, Any]) -> None:
        bar.set_description(desc(p["generation"]))
        best = p.get("best_so_far", p.get("search_best_so_far"))
        mean = p.get("mean", p.get("search_mean"))
        bar.set_postfix_str(
            f"best {best:.1f} mean {mean:.1f}" if best is not None and mean is not None else ""
        )

    return drive.run(
        run,
        pool,
        batch_size,
        total=sum(per_gen),
        initial=sum(per_gen[: run.state.generation]),
        desc=desc(run.state.generation),
        on_step=on_generation,
    )


def _report(s: dict[str, Any], run, seconds: float) -> None:
    amp = ", ".join(map(str, s["amputated"]))
    click.echo(f"amputated     {amp}   (leg {s['fixed_leg']} fixed at 0, swing {s['swing']:.4f})")
    if run.resumed_from:
        click.echo(f"resumed from  generation {run.resumed_from}")
    best = s["best"]
    if best is None:
        click.echo("best r_GP     none (every simulated individual failed)")
    else:
        click.echo(
            f"best r_GP     {best['r_gp']:.2f}  (generation {best['generation']}, "
            f"index {best['index']})"
            + (f", search_r_gp {best['search_r_gp']:.2f}" if "search_r_gp" in best else "")
        )
        click.echo(f"phases        {base.fmt_phases(best['phases'])}")
    click.echo(
        f"generations   {s['generations']}, {s['evaluations']} simulations "
        f"({s['failed_evaluations']} failed), {s['physics_steps']} physics steps, {seconds:.1f} s"
    )
    if "judge_evaluations" in s:
        click.echo(f"judged        the search's {s['judge_evaluations']} best, walked on --sim")
    click.echo(f"output        {run.out}")

"""``hexagait map`` and ``hexagait ite``: Intelligent Trial and Error (Cully et al. 2015)."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import click

from hexagait.cli import base
from hexagait.cli.options import config_from, config_options
from hexagait.methods.ite.map_run import MapConfig
from hexagait.methods.ite.mboa import IteParams
from hexagait.model.scenario import Scenario

_D: dict[str, Any] = {"show_default": True}
#: The options' order in --help.
_MAP_OPTIONS = (
    "genome",
    "archive",
    "cells",
    "evaluations",
    "batch",
    "initial",
    "emitters",
    "iso_sigma",
    "line_sigma",
)
_ITE_OPTIONS = ("max_trials", "kappa", "rho", "noise", "stop_fraction")


def need_extra() -> None:
    """The commands need pyribs and scikit-learn: one line naming the extra otherwise.

    Found, not imported: importing scikit-learn takes seconds, and a map refused by its
    output's lock should be refused at once."""
    from importlib.util import find_spec

    if find_spec("ribs") is None or find_spec("sklearn") is None:
        raise ValueError(
            "hexagait map and ite need the optional extra: pip install 'hexagait[ite]'"
        )


@base.main.command("map")
@click.option("--seed", type=int, default=0, help="Seed of every random draw of MAP-Elites.", **_D)
@config_options(MapConfig, _MAP_OPTIONS)
@base.executor_options
@base.batch_size_option("Episodes", "ask")
@click.option("--resume", is_flag=True, help="Continue the run in --out from its checkpoint.")
@click.option("--no-plot", is_flag=True, help="Do not draw map.png.")
@base.run_options
@base.user_errors
def map_command(
    seed,
    workers,
    executor,
    scheduler,
    batch_size,
    resume,
    no_plot,
    out,
    as_json,
    weights,
    sim,
    **settings,
) -> None:
    """Build the behaviour-performance map on the intact robot with MAP-Elites (pyribs).

    Descriptor: the six duty factors; performance: r_GP of the 5-MC episode. Writes map.csv,
    map.json, map.png and checkpoint.json (after every batch) into --out; --resume continues
    an interrupted run with the same result as an uninterrupted one.
    """
    need_extra()
    from hexagait.infra.parallel import make_executor
    from hexagait.methods.ite.map_run import MapRun
    from hexagait.sim.episode import simulation

    config = config_from(MapConfig, settings, _MAP_OPTIONS)
    genome = config.genome
    setup = base.setup_from(weights, sim)
    out = out or Path("runs") / "map" / f"{genome.replace('+', '-')}-seed{seed}"
    run = MapRun(config, seed, setup, out)
    run.open(resume)
    pool = make_executor(executor, workers, scheduler, simulation, (setup,))
    show = not as_json and sys.stderr.isatty()
    t0 = time.perf_counter()
    try:
        summary = _run_map(run, pool, batch_size, show)
    except KeyboardInterrupt:
        pool.shutdown(wait=False, cancel_futures=True)
        click.echo("hexagait: interrupted; continue with the same options and --resume", err=True)
        sys.exit(130)
    pool.shutdown()
    seconds = time.perf_counter() - t0
    if not no_plot and summary["elites"]:
        _plot_map(out)
    summary["out"] = str(out)
    base.emit(summary, as_json, lambda: _report_map(summary, run, seconds))
    if summary["best"] is None:
        click.echo("hexagait: run failed: no episode walked without failing", err=True)
        sys.exit(base.EXIT_RUN_FAILED)


def _run_map(run, pool, batch_size: int | None, show: bool) -> dict[str, Any]:
    from tqdm import tqdm

    bar = tqdm(
        total=run.config.evaluations,
        initial=run.evaluated,
        unit="eval",
        desc="map",
        disable=not show,
        file=sys.stderr,
        dynamic_ncols=True,
    )

    def on_step(p: dict[str, Any]) -> None:
        best = p["best"]
        bar.set_postfix_str(
            f"elites {p['elites']} best {best:.1f}" if best is not None else "no elite"
        )

    try:
        return run.run(pool, batch_size, bar.update, on_step)
    finally:
        bar.close()


def _plot_map(out: Path) -> None:
    from hexagait.figures.ite import save_map
    from hexagait.methods.ite.map_file import read_map

    save_map(read_map(out), out / "map.png")


def _report_map(s: dict[str, Any], run, seconds: float) -> None:
    if run.resumed_from is not None:  # 0 too: a checkpoint was there, its first batch not yet
        click.echo(f"resumed from  {run.resumed_from} evaluations")
    click.echo(
        f"map           {s['elites']} elites of {s['cells']} cells "
        f"(coverage {100 * s['coverage']:.2f} %), genome {s['genome']}"
    )
    best = s["best"]
    if best is not None:
        duty = ", ".join(f"{d:.2f}" for d in best["duty"])
        click.echo(
            f"best r_GP     {best['r_gp']:.2f}  (speed {best['speed']:.4f} m/MC, duty {duty})"
        )
        click.echo(f"mean r_GP     {s['mean_r_gp']:.2f}")
    click.echo(
        f"evaluations   {s['evaluations']} ({s['failed_evaluations']} failed), "
        f"{s['physics_steps']} physics steps, {seconds:.1f} s"
    )
    click.echo(f"output        {run.out}")


@base.main.command("ite")
@base.leg_option
@click.option(
    "--map",
    "map_path",
    type=click.Path(path_type=Path),
    required=True,
    help="map.csv from `hexagait map` (or its directory).",
)
@click.option("--seed", type=int, default=0, help="Seed of the UCB tie-break.", **_D)
@config_options(IteParams, _ITE_OPTIONS)
@base.run_options
@base.user_errors
def ite_command(legs, map_path, seed, out, as_json, weights, sim, **settings) -> None:
    """Adapt to a lost leg with M-BOA over a behaviour map (Cully et al. 2015).

    Each trial walks one of the map's gaits for 5 MCs on the damaged robot; a Gaussian
    process whose prior mean is the map picks the next by its upper confidence bound.
    Writes trials.csv and ite.json into --out.
    """
    need_extra()
    from hexagait.methods.ite.map_file import read_map
    from hexagait.methods.ite.mboa import run_ite, write_ite

    if not legs:
        raise ValueError("--leg J is required (the leg that is lost)")
    amputated = base.walkable_legs(legs)
    params = config_from(IteParams, settings, _ITE_OPTIONS)
    bmap = read_map(map_path)
    setup = base.setup_from(weights, sim)
    out = out or Path("runs") / "ite" / f"{Scenario(amputated).file_tag}-seed{seed}"
    summary, history = run_ite(bmap, amputated, seed, setup, params)
    config = {
        "amputated": list(amputated),
        "seed": seed,
        "ite": params.as_dict(),
        "map": str(map_path),
        "map_config": bmap.config,
    }
    write_ite(out, summary, history, config, setup)
    summary["out"] = str(out)
    base.emit(summary, as_json, lambda: _report_ite(summary, history))
    if summary["r_gp"] is None:
        click.echo("hexagait: run failed: no trial walked without failing", err=True)
        sys.exit(base.EXIT_RUN_FAILED)


def _report_ite(s: dict[str, Any], history: list[dict[str, Any]]) -> None:
    click.echo(f"amputated     {', '.join(map(str, s['amputated']))}")
    for h in history:
        r = "failed" if h["r_gp"] is None else f"{h['r_gp']:8.2f}"
        click.echo(
            f"trial {h['trial']:2d}      cell {h['cell']:5d}  predicted {h['predicted']:8.2f}  "
            f"r_GP {r}  best {h['best_r_gp'] or float('nan'):8.2f}"
        )
    click.echo(
        f"stopped       {s['stop']} after {s['trials']} trials "
        f"({s['damaged_seconds']:.1f} s on the damaged robot)"
    )
    if s["r_gp"] is not None:
        pct = s["speed_percent"]
        click.echo(
            f"best r_GP     {s['r_gp']:.2f}  (trial {s['best']['trial']}), speed "
            f"{s['speed']:.4f} m/MC"
            + ("" if pct is None else f" = {pct:.1f} % of the intact map best")
        )
    click.echo(f"output        {s['out']}")

"""``hexagait map`` and ``hexagait ite``: Intelligent Trial and Error (Cully et al. 2015)."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

import click

from hexagait.cli import base
from hexagait.cli.long import LongRun
from hexagait.cli.options import config_from, config_options
from hexagait.methods.ite import IteParams, MapConfig
from hexagait.model import Scenario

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
#: The format of ``rewalk``'s sidecar, rewalk.json.
REWALK_FORMAT = "hexagait-rewalk/1"
_ITE_OPTIONS = ("max_trials", "kappa", "rho", "length_scale", "noise", "stop_fraction")


_map_option = base.map_option("map.csv from `hexagait map` (or its directory).", required=True)
_ite_map_option = base.map_option("map.csv from `hexagait map` (or its directory).")


def _study_option(flag: str, name: str, help: str, multiple: bool = False):
    """An option naming a study directory (that exists)."""
    return click.option(
        flag,
        name,
        type=click.Path(path_type=Path, exists=True, file_okay=False),
        multiple=multiple,
        default=() if multiple else None,
        help=help,
    )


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
@click.option(
    "--seed", type=int, default=0, help="Seed of every random draw of MAP-Elites.", **base.SHOWN
)
@config_options(MapConfig, _MAP_OPTIONS)
@base.search_run_options("Episodes", "ask")
@click.option("--no-plot", is_flag=True, help="Do not draw map.png.")
@base.run_options
@base.search_option
@base.user_errors
@base.condition_options(base.policy_option)
def map_command(
    condition,
    seed,
    pool,
    batch_size,
    resume,
    no_plot,
    target,
    search,
    **settings,
) -> None:
    """Build the behaviour-performance map with MAP-Elites (pyribs), on the intact robot or,
    with --leg or --damage, on the damaged one (a prior for `ite --priors`).

    Descriptor: the six duty factors; performance: r_GP of the 5-MC episode. Writes map.csv,
    map.json, map.png and checkpoint.json (after every batch) into --out; --resume continues
    an interrupted run with the same result as an uninterrupted one. With --search-sim the
    episodes run on the search's settings (the map holds their r_GP) and the best elite is
    walked again on --sim.
    """
    need_extra()
    from hexagait.methods.ite import MapRun

    config = config_from(MapConfig, settings, _MAP_OPTIONS)
    genome = config.genome.replace("+", "-")
    setup = target.setup()
    if condition.damage.injuries:
        default = base.run_dir("map", condition, seed, f"-{genome}")
    else:  # the intact robot's map: its directory as before damage existed
        default = Path("runs") / "map" / f"{genome}-seed{seed}"
    out = target.out_or(default)
    search_setup = base.search_setup_from(setup, search)
    run = MapRun(config, seed, setup, out, search_setup, condition)
    run.open(resume)

    def on_step(bar, p: dict[str, Any]) -> None:
        best = p.get("best", p.get("search_best"))
        bar.set_postfix_str(
            f"elites {p['elites']} best {best:.1f}" if best is not None else "no elite"
        )

    with LongRun(target.as_json) as drive:
        ex = drive.start(pool, search_setup or setup)
        summary = drive.run(
            run,
            ex,
            batch_size,
            total=run.config.evaluations,
            initial=run.evaluated,
            desc="map",
            on_step=on_step,
        )
        seconds = drive.seconds
    if not no_plot and summary["elites"]:
        _plot_map(out)
    summary["out"] = str(out)
    failed = "no episode walked without failing" if summary["best"] is None else None
    drive.finish(summary, lambda: _report_map(summary, run, seconds), failed)


def _plot_map(out: Path) -> None:
    from hexagait.figures import save_map
    from hexagait.methods.ite import read_map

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
        judged = best["r_gp"]
        click.echo(
            (f"best r_GP     {judged:.2f}" if judged is not None else "best r_GP     failed")
            + (f", search_r_gp {best['search_r_gp']:.2f}" if "search_r_gp" in best else "")
            + f"  (speed {best['speed']:.4f} m/MC, duty {duty})"
        )
        if "mean_r_gp" in s:
            click.echo(f"mean r_GP     {s['mean_r_gp']:.2f}")
        else:
            click.echo(f"mean r_GP     {s['search_mean_r_gp']:.2f} (search)")
    click.echo(
        f"evaluations   {s['evaluations']} ({s['failed_evaluations']} failed), "
        f"{s['physics_steps']} physics steps, {seconds:.1f} s"
    )
    click.echo(f"output        {run.out}")


@base.main.command("ite")
@_ite_map_option
@click.option(
    "--priors",
    "priors_dir",
    type=click.Path(path_type=Path, exists=True, file_okay=False),
    default=None,
    help="A directory of maps (one subdirectory each, as `hexagait map` writes them) in "
    "place of --map: after each trial the most likely map proposes the next (docs/ite.md).",
)
@click.option(
    "--untold",
    is_flag=True,
    help="With --priors: no map starts for matching the damage; the likelihood alone decides.",
)
@click.option("--seed", type=int, default=0, help="Seed of the UCB tie-break.", **base.SHOWN)
@config_options(IteParams, _ITE_OPTIONS)
@base.run_options
@base.user_errors
@base.condition_options(base.policy_option)
def ite_command(condition, map_path, priors_dir, untold, seed, target, **settings) -> None:
    """Adapt to a lost leg, or to any --damage, with M-BOA over a behaviour map (Cully et
    al. 2015).

    Each trial walks one of the map's gaits for 5 MCs on the damaged robot; a Gaussian
    process whose prior mean is the map picks the next by its upper confidence bound.
    --damage acts from the start of every trial; with --policy drop the damaged leg is
    lifted and given up as a lost one. With --priors a set of maps replaces --map (each
    map built on a damaged robot, `map --damage`). Writes trials.csv and ite.json into --out.
    """
    need_extra()
    from hexagait.methods.ite import read_map, run_ite, write_ite

    if not condition.damage.injuries:
        raise ValueError("--leg J or --damage is required (the leg that is lost or damaged)")
    if (map_path is None) == (priors_dir is None):
        raise ValueError("give one of --map FILE and --priors DIR")
    if untold and priors_dir is None:
        raise ValueError("--untold needs --priors DIR")
    amputated, injury = condition.told(), condition.injury
    params = config_from(IteParams, settings, _ITE_OPTIONS)
    if priors_dir is not None:
        _ite_priors(condition, priors_dir, not untold, seed, target, params)
        return
    bmap = read_map(map_path)
    setup = target.setup()
    out = target.out_or(base.run_dir("ite", condition, seed))
    summary, history = run_ite(bmap, condition, seed, setup, params)
    config = {
        "amputated": list(amputated),
        **({} if injury is None else {"damage": condition.damage.spec, "policy": condition.policy}),
        "seed": seed,
        "ite": params.as_dict(),
        "map": str(map_path),
        "map_config": bmap.config,
    }
    write_ite(out, summary, history, config, setup)
    summary["out"] = str(out)
    base.emit(summary, target.as_json, lambda: _report_ite(summary, history))
    if summary["r_gp"] is None:
        click.echo("hexagait: run failed: no trial walked without failing", err=True)
        sys.exit(base.EXIT_RUN_FAILED)


def _ite_priors(condition, priors_dir: Path, told: bool, seed: int, target, params) -> None:
    """``ite --priors``: M-BOA over a set of maps (``methods.ite.priors``)."""
    from hexagait.methods.ite import TRIAL_COLUMNS, read_priors, run_priors, write_ite

    priors = read_priors(priors_dir)
    setup = target.setup()
    out = target.out_or(base.run_dir("ite", condition, seed, "-priors"))
    summary, history = run_priors(priors, condition, seed, setup, params, told=told)
    injury = condition.injury
    config = {
        "amputated": list(condition.told()),
        **({} if injury is None else {"damage": condition.damage.spec, "policy": condition.policy}),
        "seed": seed,
        "ite": params.as_dict(),
        "priors": str(priors_dir),
        "prior_maps": [p.name for p in priors],
        "told": told,
    }
    columns = TRIAL_COLUMNS + (("prior_map",) if len(priors) > 1 else ())
    write_ite(out, summary, history, config, setup, columns)
    summary["out"] = str(out)
    base.emit(summary, target.as_json, lambda: _report_ite(summary, history))
    if summary["r_gp"] is None:
        click.echo("hexagait: run failed: no trial walked without failing", err=True)
        sys.exit(base.EXIT_RUN_FAILED)


def _report_ite(s: dict[str, Any], history: list[dict[str, Any]]) -> None:
    click.echo(f"amputated     {', '.join(map(str, s['amputated'])) or 'none'}")
    if "damage" in s:
        click.echo(f"damage        {s['damage']} (policy {s['policy']})")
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


@base.main.command("rewalk")
@_map_option
@click.option(
    "--legs",
    default="0,4,2,0+3,0+5,0+1",
    show_default=True,
    metavar="L,L,...",
    help="Scenarios: lost legs, comma-separated; '0+3' loses two legs at once.",
)
@click.option(
    "--sample",
    type=click.IntRange(min=1),
    default=None,
    help="Walk this many elites, drawn by --seed, instead of all (a lower bound of the best).",
)
@click.option("--seed", type=int, default=0, help="Seed of the --sample draw.", **base.SHOWN)
@_study_option(
    "--study",
    "study_dir",
    "A study directory: each scenario's best elite as a percentage of the median r_GP of the "
    "study's evolution (Table 1's row) for that scenario.",
)
@base.executor_options
@base.batch_size_option("Episodes", "scenario")
@base.run_options
@base.user_errors
def rewalk_command(
    map_path,
    legs,
    sample,
    seed,
    study_dir,
    pool,
    batch_size,
    target,
) -> None:
    """Walk a map's elites on the damaged robot: each scenario's best elite, the most that
    IT&E over this map can reach. Writes rewalk.json into --out (default: the map's
    directory, rewalk-<engine>)."""
    need_extra()
    from hexagait.infra import logs
    from hexagait.methods.ite import elite_sample, read_map, rewalk_elites
    from hexagait.sim import environment

    scenarios = tuple(Scenario.from_tag(part.strip()).lost for part in legs.split(","))
    bmap = read_map(map_path)
    setup = target.setup()
    medians = {}
    if study_dir is not None:
        from hexagait.study import evolution_median, load_study

        study = load_study(study_dir)
        medians = {legs: evolution_median(legs, [study]) for legs in scenarios}
    base_dir = map_path if map_path.is_dir() else map_path.parent
    out = target.out_or(base_dir / f"rewalk-{setup.sim.engine}")
    walks = len(scenarios) * len(elite_sample(bmap, sample, seed))
    with LongRun(target.as_json, hint="") as drive:  # nothing is kept: a rerun starts over
        ex = drive.start(pool, setup)
        bar = drive.bar(walks, "walk", "rewalk")
        results = rewalk_elites(
            bmap,
            scenarios,
            setup,
            ex,
            sample=sample,
            seed=seed,
            batch_size=batch_size,
            on_batch=bar.update,
        )
    rows = []
    for r in results:
        m = medians.get(r.legs, math.nan)
        med = m if math.isfinite(m) else None
        rows.append(
            {
                "legs": list(r.legs),
                "tag": Scenario(r.legs).tag,
                "walked": r.walked,
                "failed": r.failed,
                "best_r_gp": r.best_r_gp,
                "best_row": r.best_row,
                "best_cell": None if r.best_row is None else int(bmap.cell[r.best_row]),
                "best_intact_r_gp": r.best_intact_r_gp,
                "evolution_median": med,
                "percent_of_evolution": None
                if med is None or r.best_r_gp is None
                else 100.0 * r.best_r_gp / med,
            }
        )
    sections = {
        "scenarios": rows,
        "config": {
            "map": str(map_path),
            "map_config": bmap.config,
            "elites": len(bmap),
            "sample": sample,
            "seed": seed,
            "study": None if study_dir is None else str(study_dir),
        },
        "setup": setup.as_dict(),
        "environment": environment(setup.sim.engine),
    }
    logs.write_sidecar(logs.ensure_dir(out) / "rewalk.json", REWALK_FORMAT, **sections)
    drive.finish({"scenarios": rows, "out": str(out)}, lambda: _report_rewalk(rows, out))


def _report_rewalk(rows: list[dict[str, Any]], out: Path) -> None:
    head = ("scenario", "walked", "failed", "best r_GP", "intact", "evolution", "%")
    widths = (10, 8, 8, 11, 9, 11, 7)
    click.echo(
        f"{head[0]:<10}" + "".join(f"{h:>{w}}" for h, w in zip(head[1:], widths[1:], strict=True))
    )
    for r in rows:
        best = "-" if r["best_r_gp"] is None else f"{r['best_r_gp']:.1f}"
        intact = "-" if r["best_intact_r_gp"] is None else f"{r['best_intact_r_gp']:.1f}"
        med = "-" if r["evolution_median"] is None else f"{r['evolution_median']:.1f}"
        pct = "-" if r["percent_of_evolution"] is None else f"{r['percent_of_evolution']:.1f}"
        click.echo(
            f"{r['tag']:<10}{r['walked']:>8}{r['failed']:>8}{best:>11}{intact:>9}{med:>11}{pct:>7}"
        )
    click.echo(f"output        {out}")


@base.main.command("ite-report")
@click.argument("study_dir", type=click.Path(path_type=Path, exists=True, file_okay=False))
@_study_option(
    "--evolution",
    "evolution_dirs",
    "Take each scenario's evolution median from the first of these studies that has one "
    "(repeatable) [default: STUDY_DIR's own].",
    multiple=True,
)
@_study_option(
    "--gap",
    "gap_dir",
    "A study whose IT&E runs adapted from maps built on the engine they adapt on: its table "
    "too, and STUDY_DIR's IT&E r_GP against it per scenario (A12, Holm p).",
)
@base.output_option("Write the Markdown tables to this file.", directory=False)
@base.json_option
@base.user_errors
def ite_report_command(study_dir, evolution_dirs, gap_dir, out, as_json) -> None:
    """IT&E's rows of a study against the evolution's median: median r_GP [95 % CI], trials,
    trials until the target (90 % of the evolution's median for one lost leg, 80 % for two),
    maps, and how far the trials moved the GP from the map (docs/ite.md). With rules + IT&E
    runs, also the hybrid against the rule method and IT&E alone within 1, 3 and 5 trials."""
    from hexagait.infra import logs
    from hexagait.study import (
        BUDGETS,
        as_data,
        budget_pairs,
        budget_table,
        cells_markdown,
        gap_markdown,
        gap_tests,
        hybrid,
        ite_cells,
        load_study,
    )

    study = load_study(study_dir)
    evolution = [load_study(d) for d in evolution_dirs] or [study]
    cells = ite_cells(study, evolution)
    if not cells:
        raise ValueError(f"{study_dir}: the study has no ite runs")
    text = cells_markdown(cells, f"IT&E in {study_dir}")
    data: dict[str, Any] = {"study": [as_data(c) for c in cells]}
    if gap_dir is not None:
        gap = load_study(gap_dir)
        gap_cells = ite_cells(gap, evolution)
        tests = gap_tests(study, gap)
        text += "\n" + cells_markdown(gap_cells, f"IT&E in {gap_dir}")
        text += "\n" + gap_markdown(tests, str(study_dir), str(gap_dir))
        data["gap_study"] = [as_data(c) for c in gap_cells]
        data["gap"] = [as_data(t) for t in tests]
    if any(study.select(legs, hybrid()) for legs in study.scenarios()):
        text += (
            f"\n### Rules + IT&E against each alone within {', '.join(map(str, BUDGETS))} "
            f"trials ({study_dir}; medians reached; Holm over these comparisons)\n\n"
        )
        pairs = budget_pairs(study)
        text += budget_table(study, pairs)
        data["hybrid"] = [
            {
                "legs": t.legs,
                "hybrid": t.x,
                "alone": t.y,
                "a12": [t.comparison.a12.point, t.comparison.a12.low, t.comparison.a12.high],
                "p_holm": t.p_holm,
                "verdict": t.verdict,
            }
            for t in pairs
        ]
    if out is not None:
        logs.write_text(out, text)
    base.emit(data, as_json, lambda: click.echo(text, nl=False))


@base.main.command("priors-manifest")
@click.argument("directory", type=click.Path(path_type=Path, exists=True, file_okay=False))
@base.user_errors
def priors_manifest_command(directory: Path) -> None:
    """Write DIRECTORY/manifest.csv: each map of a prior set (a subdirectory as `hexagait map`
    writes it) with its damage, episodes, elites, QD score and best r_GP."""
    from hexagait.methods.ite import write_manifest

    click.echo(write_manifest(directory))

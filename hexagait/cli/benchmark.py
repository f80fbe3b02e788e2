"""``hexagait benchmark``: agents and the reference rows on the held-out damages."""

from __future__ import annotations

from pathlib import Path

import click

from hexagait.benchmark import BenchmarkConfig
from hexagait.cli.base import (
    executor_options,
    json_option,
    main,
    map_option,
    setup_from,
    sim_option,
    user_errors,
)
from hexagait.cli.long import LongRun
from hexagait.cli.options import config_from, config_options


@main.command()
@click.argument("agents", nargs=-1, metavar="[MODULE:FUNCTION]...")
@click.option(
    "--reference",
    default="adapt,miguel,evolve,ite,cmaes",
    show_default=True,
    help="Reference rows, comma-separated, from adapt, miguel, evolve, ite, cmaes, tripod (no "
    "adaptation), random ('' for none).",
)
@map_option("The behaviour map (map.csv or its directory) of the ite row.")
@config_options(BenchmarkConfig, ["split"])
@click.option(
    "--damage",
    "damages",
    multiple=True,
    metavar="KIND:LEG[=F]",
    help="Evaluate on these damages instead of the split (repeatable; e.g. lost:1).",
)
@config_options(BenchmarkConfig, ["runs", "budget", "track", "seed"])
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    default=Path("runs") / "benchmark",
    show_default=True,
    help="Writes scores.csv, table.md and benchmark.json here.",
)
@click.option(
    "--resume",
    is_flag=True,
    help="Keep the runs of an earlier scores.csv in --out and run only the missing ones.",
)
@click.option(
    "--detect",
    is_flag=True,
    help="Tell no method the damage: adapt's row is the rule method told by its diagnosis "
    "(adapt --detect); an agent's first trial is the intact tripod walked untold, and reset's "
    "info['damage'] is that trial's diagnosis (rhythm track; writes diagnoses.csv).",
)
@executor_options
@json_option
@sim_option
@user_errors
def benchmark(
    agents,
    reference,
    map_path,
    damages,
    out,
    resume,
    detect,
    pool,
    as_json,
    sim,
    **settings,
) -> None:
    """Evaluate agents (callables agent(env, seed), given as MODULE:FUNCTION) and the
    reference rows on the held-out damages: median r_GP with its 95 % bootstrap interval.

    Each run is one task of the executor (local processes, or a Dask cluster whose workers
    can import the agents' modules); the files do not depend on which."""
    from hexagait.benchmark import (
        DIAGNOSES,
        REFERENCES,
        RUNNER_METHODS,
        SCORES,
        SPLITS,
        TABLE,
        damages_of,
        load_agent,
        needs_map,
        reference_agent,
        run_benchmark,
        summary_table,
    )

    names = [r.strip() for r in reference.split(",") if r.strip()]
    unknown = [r for r in names if r not in REFERENCES]
    if unknown:
        raise ValueError(
            f"--reference: unknown {', '.join(unknown)}; known: {', '.join(REFERENCES)}"
        )
    for name in [r for r in names if needs_map(r)]:
        if map_path is None:
            raise ValueError(f"--reference {name} needs --map FILE (a map.csv from `hexagait map`)")
    methods = [(r, None if r in RUNNER_METHODS else reference_agent(r, map_path)) for r in names]
    methods += [(spec, load_agent(spec)) for spec in agents]
    if not methods:
        raise ValueError("nothing to evaluate: give an agent or --reference")
    config = config_from(BenchmarkConfig, settings)
    runs, budget = config.runs, config.budget
    chosen = damages_of(damages or SPLITS[config.split])
    setup = setup_from("calibrated", sim)
    if not damages:  # a split's damages on its ground
        from hexagait.benchmark import split_setup

        setup = split_setup(setup, config.split)
    with LongRun(as_json) as drive:
        ex = drive.start(pool, setup)
        bar = drive.bar(len(methods) * len(chosen) * runs, "run", "benchmark")
        scores = run_benchmark(
            methods,
            out,
            chosen,
            runs,
            budget,
            config.seed,
            config.track,
            setup,
            resume,
            lambda: bar.update(),
            ex,
            detect,
        )
    rows = summary_table(scores)
    data = {
        "damages": list(chosen),
        "runs": runs,
        "budget": budget,
        "rows": rows,
        "scores": str(out / SCORES),
        "table": str(out / TABLE),
        **({"diagnoses": str(out / DIAGNOSES)} if detect else {}),
    }

    def human() -> None:
        click.echo((out / TABLE).read_text(), nl=False)
        click.echo(f"scores    {out / SCORES}")
        if detect:
            click.echo(f"diagnoses {out / DIAGNOSES}")

    drive.finish(data, human)

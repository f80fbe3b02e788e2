"""``hexagait experiment``: the thesis's study, every method on every scenario, in parallel."""

from __future__ import annotations

from pathlib import Path

import click

from hexagait.cli import base
from hexagait.cli.long import LongRun
from hexagait.cli.options import config_from, config_options, in_flags
from hexagait.methods.evolution import EvolutionConfig
from hexagait.model import FAILURE_CLASSES, THESIS_SCENARIOS, Scenario
from hexagait.study import DAMAGE_EVOLUTION, MAP_METHODS, METHODS, StudyConfig

_EVOLUTION = ("generations", "population", "min_population")


def _note(message: str) -> None:
    click.echo(f"hexagait: {in_flags(message)}", err=True)


def _scenarios(text: str) -> tuple[tuple[int, ...], ...]:
    """'0,4,2' -> ((0,), (4,), (2,)); '0+3' (or 'S2') is one scenario losing legs 0 and 3."""
    out = []
    for part in text.split(","):
        if not part.strip():
            raise ValueError(f"--legs {text!r}: empty scenario (use e.g. 0,4,2 or 0+3)")
        out.append(Scenario.from_tag(part).lost)
    return tuple(out)


@base.main.command()
@click.option(
    "--legs",
    default=None,
    metavar="L,L,...",
    help="Scenarios: amputated legs, comma-separated; '0+3' loses two legs at once, and "
    "Mailer et al.'s failure classes are named "
    + ", ".join(f"{k} ({Scenario(v).tag})" for k, v in FAILURE_CLASSES.items())
    + f" [default: {','.join(Scenario(s).tag for s in THESIS_SCENARIOS)}; none with --damage].",
)
@config_options(StudyConfig, ["runs"])
@click.option(
    "--methods",
    default=None,
    metavar="M,M,...",
    help="Any of "
    + ", ".join(f"{name} ({e.label})" for name, e in METHODS.items())
    + " [default: adapt,miguel,evolve, and ite too when --map is given].",
)
@base.map_option(
    "ite: a behaviour map (map.csv from `hexagait map`, or its directory); repeatable: "
    "with R maps, ite run r of a scenario adapts from the (r mod R)-th.",
    multiple=True,
)
@config_options(StudyConfig, ["seed", "replicates", "hybrid_entry"])
@config_options(EvolutionConfig, _EVOLUTION, help_prefix="Evolution: ")
@click.option(
    "--damage",
    multiple=True,
    metavar="KIND:LEG=F,F,...",
    help="The severity study: a damage spec or a severity ladder, e.g. weak:4=1.0,0.8,0.6 "
    "(repeatable; kinds as for adapt --damage). At every point each method runs under both "
    "policies, keep and drop, and adapt also under limp.",
)
@config_options(StudyConfig, ["damage_runs", "damage_adapt_runs", "damage_evolutions"])
@config_options(DAMAGE_EVOLUTION, _EVOLUTION, prefix="damage-", help_prefix="Damage: ")
@base.executor_options
@click.option("--resume", is_flag=True, help="Keep the finished runs in --out and do the rest.")
@base.output_option("Output directory (default: runs/study).")
@base.json_option
@base.weights_option
@base.posture_option
@base.sim_option
@base.search_option
@base.user_errors
def experiment(
    legs,
    methods,
    map_paths,
    damage,
    pool,
    resume,
    out,
    as_json,
    weights,
    posture,
    sim,
    search,
    **settings,
) -> None:
    """Run the study: adapt and miguel `--runs` times per scenario, --replicates evolutions each,
    and with --map `--runs` IT&E adaptations per scenario, spread over the maps given.

    With --damage, the severity study: at every point of every ladder adapt and miguel run
    --damage-runs times and --damage-evolutions evolutions run, under both policies (keep the
    damaged leg working, or drop it: give it up as a lost leg); adapt runs --damage-adapt-runs
    times under each of keep, drop and limp (told the damage, it walks on in a posture that
    makes up for it, or gives the leg up).

    Writes results.csv (one row per run), every run's scored path, the evolutions' files and
    the reference gaits into --out; `hexagait plot OUT` draws the figures and Table 1.
    With --search-sim the evolutions search on those settings and their best are walked
    again on --sim (every other run is --sim's); results.csv adds search_r_gp.
    """
    from hexagait.study import run_study

    if legs is None:
        scenarios = () if damage else THESIS_SCENARIOS
    else:
        scenarios = _scenarios(legs) if legs.strip() else ()
    if methods is None:
        methods = "adapt,miguel,evolve" + (",ite" if map_paths else "")
    chosen = tuple(m.strip() for m in methods.split(",") if m.strip())
    if map_paths and not set(chosen) & set(MAP_METHODS):
        _note("--map is not used: neither ite nor ite+rules is among --methods")
    config = config_from(
        StudyConfig,
        settings,
        [
            "runs",
            "seed",
            "replicates",
            "hybrid_entry",
            "damage_runs",
            "damage_adapt_runs",
            "damage_evolutions",
        ],
        scenarios=scenarios,
        methods=chosen,
        maps=tuple(map_paths),
        evolution=config_from(EvolutionConfig, settings, _EVOLUTION),
        damage=tuple(damage),
        damage_evolution=config_from(DAMAGE_EVOLUTION, settings, _EVOLUTION, prefix="damage-"),
    )
    setup = base.setup_from(weights, sim, posture=posture)
    search_setup = base.search_setup_from(setup, search)
    out = out or Path("runs") / "study"

    with LongRun(as_json) as drive:
        ex = drive.start(pool, setup)

        def progress(phase: str, done: int, total: int) -> None:
            drive.advance(phase, done, total, "run" if phase == "runs" else "gen")

        data = run_study(
            config,
            setup,
            out,
            ex,
            resume=resume,
            progress=progress,
            note=_note,
            search=search_setup,
        )
    data["wall_s"] = drive.seconds

    width = max([9] + [len(tag) + 1 for tag in data["summary"]])

    def human() -> None:
        click.echo(
            f"{'scenario':<{width}}{'method':<13}{'n':>4}{'failed':>7}{'min':>10}{'median':>10}"
            f"{'mean':>10}{'max':>10}{'std':>9}{'trials':>8}"
        )
        for tag, by_method in data["summary"].items():
            for method, s in by_method.items():
                if s["n"] == 0:
                    click.echo(f"{tag:<{width}}{method:<13}{0:>4}{s['failed']:>7}")
                    continue
                click.echo(
                    f"{tag:<{width}}{method:<13}{s['n']:>4}{s['failed']:>7}{s['min']:>10.1f}"
                    f"{s['median']:>10.1f}{s['mean']:>10.1f}{s['max']:>10.1f}"
                    f"{s['std']:>9.1f}" + ("" if s.get("trials") is None else f"{s['trials']:>8g}")
                )
        w = data["work"]
        line = f"runs      {w['runs_kept']} kept, {w['runs_to_run']} run"
        if "evolutions" in w:
            line += f"; evolutions: {w['evolutions_started']} of {w['evolutions']} started anew"
        click.echo(line)
        click.echo(f"results   {data['results']}")
        click.echo(f"wall time {data['wall_s']:.0f} s")

    drive.finish(data, human)

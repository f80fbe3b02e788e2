"""Commands of the foundation: ``rules``, ``score``, ``calibrate``, ``throughput`` (alias
``bench``)."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import click

from hexagait.checks import ThroughputConfig
from hexagait.cli import base
from hexagait.cli.options import config_from, config_options
from hexagait.infra import logs
from hexagait.model import Scenario


# -- rules -----------------------------------------------------------------------------------
@base.main.command()
@base.leg_option
@base.json_option
@base.user_errors
def rules(legs: tuple[int, ...], as_json: bool) -> None:
    """Leg relations after amputation (coordination rules + CCARs)."""
    from hexagait.model import LEG_NAMES, relations

    rel = relations(legs)
    data = rel.as_json()

    def human() -> None:
        click.echo(f"amputated: {', '.join(map(str, rel.amputated)) or 'none'}")
        click.echo("leg            contralateral   consecutive (next in chain)")
        for leg in map(int, data["contralateral"]):
            c, n = rel.contralateral[leg], rel.consecutive[leg]
            click.echo(
                f"{leg} {LEG_NAMES[leg]:<13} {('-' if c is None else f'{c} {LEG_NAMES[c]}'):<15} "
                f"{'-' if n is None else f'{n} {LEG_NAMES[n]}'}"
            )

    base.emit(data, as_json, human)


# -- score -----------------------------------------------------------------------------------
@base.main.command()
@click.option(
    "--gait",
    type=click.Choice(["tripod", "ripple", "wave"]),
    default=None,
    help="A reference rhythm.",
)
@click.option(
    "--phases",
    default=None,
    metavar="P0,...,P5",
    help="Six swing starts in radians ('-' for an amputated leg).",
)
@click.option("--swing", type=float, default=None, help="Swing duration in [pi/3, pi].")
@click.option(
    "--cycles",
    type=int,
    default=5,
    show_default=True,
    help="MCs to walk (r_GP uses the final five).",
)
@click.option(
    "--seed",
    type=int,
    default=0,
    show_default=True,
    help="Recorded for the record; a fixed rhythm draws no random numbers.",
)
@base.run_options
@base.gui_option
@base.user_errors
@base.condition_options()
def score(gait, phases, swing, condition, cycles, seed, target, gui) -> None:
    """Score one fixed gait rhythm with the reward function."""
    from hexagait.methods import rhythm_from_options, score_rhythm, summary

    amputated = condition.told()
    rhythm = rhythm_from_options(gait, phases, swing, amputated)
    setup = target.setup(gui)
    out = target.out_or(
        Path("runs") / "score" / f"{gait or 'custom'}-{Scenario(amputated).file_tag}"
    )
    logs.ensure_dir(out)
    result = score_rhythm(rhythm, condition, cycles, setup)
    data = {
        **summary(result, amputated, cycles, seed, setup.morphology),
        "gait": gait or "custom",
        "damage": condition.spec,
    }
    config = {
        "command": "score",
        "gait": gait,
        "phases": list(rhythm.phases),
        "swing": rhythm.swing,
        "amputated": list(amputated),
        "cycles": cycles,
        "seed": seed,
        "damage": data["damage"],
    }
    base.finish_run(out, result, data, config, setup, target.as_json, _report)


def _report(data: dict[str, Any], paths: dict[str, Path]) -> None:
    r = data["r_gp"]
    click.echo(f"r_GP      {r:.2f}" if r is not None else f"r_GP      none (run {data['status']})")
    click.echo(f"phases    {base.fmt_phases(data['phases'])}")
    click.echo(f"swing     {data['swing']:.3f}")
    click.echo(f"amputated {data['amputated'] or 'none'}")
    click.echo(
        f"distance  {data['distance_m'][0]:.3f} m forward, {data['distance_m'][1]:+.3f} m left"
    )
    click.echo(f"log       {paths['csv']}")


# -- calibrate -------------------------------------------------------------------------------
@base.main.command()
@base.output_option(
    "Write the weights JSON here (default: runs/calibration.json).", directory=False
)
@base.json_option
@base.sim_option
@base.user_errors
def calibrate(out: Path | None, as_json: bool, sim: tuple[str, ...]) -> None:
    """Derive the reward normalisers beta from the intact reference gaits."""
    from hexagait.checks import calibrate as run
    from hexagait.sim import CALIBRATED_BETA

    out = out or Path("runs") / "calibration.json"
    logs.ensure_dir(out.parent)
    setup = base.setup_from("calibrated", sim)
    data = run(setup)
    data["sim"] = setup.sim.as_dict()
    data["matches_shipped_default"] = tuple(data["beta"]) == CALIBRATED_BETA
    logs.write_sidecar(out, "hexagait-calibration/1", **data)
    data["file"] = str(out)

    def human() -> None:
        click.echo("beta      " + "  ".join(f"{b:g}" for b in data["beta"]))
        click.echo("r_GP      " + "  ".join(f"{k} {v:.1f}" for k, v in data["r_gp"].items()))
        same = "yes" if data["matches_shipped_default"] else "NO (pass --weights FILE to use)"
        click.echo(f"same as the shipped default: {same}")
        click.echo(f"written   {out}")

    base.emit(data, as_json, human)


# -- throughput ------------------------------------------------------------------------------
@base.main.command()
@config_options(ThroughputConfig)
@click.option(
    "--threads",
    type=click.IntRange(1, 256),
    default=None,
    help="Threads of the batched MuJoCo path on every core [default: this process's cores].",
)
@click.option(
    "--gym",
    "with_gym",
    is_flag=True,
    help="Also time the same walk through hexagait/Hexapod-v0, one Gymnasium step per control "
    "iteration, as a ratio over the engine's per-step scoring loop (on MuJoCo also over its "
    "batched one; needs the gym extra).",
)
@base.json_option
@base.sim_option
@base.user_errors
def throughput(
    threads: int | None, with_gym: bool, as_json: bool, sim: tuple[str, ...], **settings: Any
) -> None:
    """Episodes per second on every path (PyBullet; MuJoCo per step; MuJoCo batched on one
    thread and on every core) and their ratios to PyBullet, then bare physics vs. the scoring
    loop of --engine (overhead = loop time / bare time).

    The episodes are the intact tripod's 5 MCs with lean sensing, as the evolution scores
    them, with each engine's defaults and the --sim settings. With a --sim terrain other
    than flat, each path is also timed on flat ground in the same repeats, and its cost on
    the terrain printed as the ratio, with each engine's contacts per physics step on both."""
    from hexagait.checks import run_episode_throughput, run_throughput

    loops = {}
    if with_gym:
        from hexagait.checks import tripod_steps

        loops["gym"] = tripod_steps
    config = config_from(ThroughputConfig, settings)
    setup = base.setup_from("calibrated", sim)
    data = run_throughput(setup, repeats=config.repeats, loops=loops, clock=config.clock)
    try:
        data["episode_paths"] = run_episode_throughput(
            setup, config.episodes, config.repeats, threads
        )
    except ValueError as e:  # no MuJoCo extra: the loop overhead alone
        data["episode_paths"] = None
        data["episode_paths_skipped"] = str(e)

    def human() -> None:
        paths = data["episode_paths"]
        if paths is not None:
            click.echo(
                f"episodes per second ({paths['episodes']} tripod walks of 5 MCs, "
                f"median of {paths['repeats']}; every core = {paths['threads']} threads)"
            )
            for name, rate in paths["episodes_per_s"].items():
                ratio = paths["ratio_to_pybullet"][name]
                cost = paths.get("terrain_cost", {}).get(name)
                terrain = "" if cost is None else f"  {cost:6.3f} x flat ground"
                click.echo(f"  {name:<20}{rate:9.1f} /s  {ratio:6.2f} x PyBullet{terrain}")
            for engine, count in paths.get("terrain_contacts", {}).items():
                click.echo(
                    f"  contacts per step, {engine}: {count['flat']:.2f} on flat ground, "
                    f"{count['terrain']:.2f} on the terrain"
                )
        else:
            click.echo(f"episode paths skipped: {data['episode_paths_skipped']}")
        click.echo(f"engine         {data['engine']}  (loops timed by {data['clock']} clock)")
        click.echo(f"bare physics   {data['physics_steps_per_s']:8.0f} steps/s")
        click.echo(f"scoring loop   {data['loop_steps_per_s']:8.0f} steps/s")
        lo, hi = data["overhead_range"]
        click.echo(
            f"overhead       {data['overhead']:8.3f}  (range {lo:.3f}-{hi:.3f}, "
            f"{data['repeats']} repeats of {data['physics_steps']} steps)"
        )
        if "per_step_loop_steps_per_s" in data:
            click.echo(f"per-step loop  {data['per_step_loop_steps_per_s']:8.0f} steps/s")
        for key, yardstick in (("gym_overhead", "per-step"), ("gym_overhead_batched", "batched")):
            if key in data:
                lo, hi = data[f"{key}_range"]
                click.echo(
                    f"Hexapod-v0     {data[key]:8.3f}  (range {lo:.3f}-{hi:.3f}, fastest repeats "
                    f"{data[f'{key}_fastest']:.3f}) x the {yardstick} scoring loop"
                )

    base.emit(data, as_json, human)


#: ``hexagait bench``: the same command under its short name, left out of ``--help`` so that it
#: is not read as ``benchmark`` (the benchmark protocol).
_bench_alias = copy.copy(throughput)
_bench_alias.hidden = True
base.main.add_command(_bench_alias, "bench")

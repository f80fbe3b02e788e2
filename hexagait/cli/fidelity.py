"""``hexagait fidelity``: the convergence study of the simulation's numerical settings."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from hexagait.cli import base
from hexagait.cli.long import LongRun
from hexagait.infra import logs

#: The format of ``fidelity``'s sidecar, fidelity.json.
FIDELITY_FORMAT = "hexagait-fidelity/1"


def _ladder(text: str | None) -> tuple[tuple[Any, ...], ...] | None:
    """'0.005:10,0.0025:10:RK4' -> ((0.005, 10), (0.0025, 10, 'RK4'))."""
    from hexagait.sim import MUJOCO_INTEGRATORS

    if text is None:
        return None
    out: list[tuple[Any, ...]] = []
    for part in text.split(","):
        fields = part.strip().split(":")
        try:
            if len(fields) not in (2, 3) or (
                len(fields) == 3 and fields[2] not in MUJOCO_INTEGRATORS
            ):
                raise ValueError
            out.append((float(fields[0]), int(fields[1]), *fields[2:]))
        except ValueError:
            raise ValueError(
                f"--ladder {text!r}: expected PHYSICS_DT:ITERATIONS[:INTEGRATOR],..., e.g. "
                f"0.005:10,0.0025:10:RK4 (MuJoCo's integrators: {', '.join(MUJOCO_INTEGRATORS)})"
            ) from None
    if len(out) < 2:
        raise ValueError("--ladder needs at least two settings to compare")
    return tuple(out)


LADDER_HELP = (
    "Settings to compare as physics_dt:solver_iterations, optionally :MuJoCo integrator "
    "(RK4, implicitfast, implicit, Euler) "
    "[default: 5 ms with 5/10/50 iterations, 2.5 ms with 10/50, 1.25, 0.625 and 0.3125 ms]."
)
RHYTHMS_HELP = "--ranking: random rhythms per group."


@base.main.command()
@click.option("--ladder", default=None, metavar="DT:IT[:INTEGRATOR],...", help=LADDER_HELP)
@click.option(
    "--ranking",
    is_flag=True,
    help="Instead: the ranking panel. Random rhythms on the intact robot, with leg 0 lost and "
    "with weak:0=0.5, on each candidate search setting and on each judge (PyBullet's and "
    "MuJoCo's defaults): Spearman rho with its 95 % interval, the overlap of the top 10 %, "
    "CPU per episode. Writes ranking.json, ranking.csv and ranking.md.",
)
@click.option(
    "--rhythms", type=click.IntRange(min=10), default=200, help=RHYTHMS_HELP, **base.SHOWN
)
@click.option(
    "--seed", type=int, default=30, show_default=True, help="--ranking: the rhythms' seed."
)
@base.executor_options
@base.output_option("Output directory (default: runs/fidelity).")
@base.json_option
@base.weights_option
@base.sim_option
@base.user_errors
def fidelity(ladder, ranking, rhythms, seed, pool, out, as_json, weights, sim) -> None:
    """Walk a fixed panel along a ladder of physics steps and solver iterations.

    The panel: tripod, ripple and wave on the intact robot, six fixed rhythms with one leg
    lost and seeded random rhythms (four intact, four with one leg lost), each also
    mirrored. For each setting it reports how far r_GP and speed lie from the finest setting
    (median and worst over the panel) and how far mirror pairs differ, and it recommends the
    cheapest setting within 2 % median and 5 % worst (cost: physics steps times the
    integrator's stages). Writes fidelity.json and fidelity.png into --out.
    """
    if ranking:
        if ladder is not None:
            raise ValueError("--ladder: goes without --ranking (the ranking panel has its own)")
        _ranking(rhythms, seed, pool, out, as_json, base.setup_from(weights, sim))
        return
    from hexagait.checks import DEFAULT_LADDER, panel, run_fidelity
    from hexagait.figures import save_fidelity

    steps = _ladder(ladder) or DEFAULT_LADDER
    setup = base.setup_from(weights, sim)
    for rung in steps:  # every setting must be valid before the first walk
        extra = (f"mujoco_integrator={rung[2]}",) if len(rung) > 2 else ()
        base.setup_from(
            weights, (*sim, f"physics_dt={rung[0]}", f"solver_iterations={rung[1]}", *extra)
        )
    out = logs.ensure_dir(out or Path("runs") / "fidelity")
    walks = panel()
    with LongRun(as_json, hint="") as drive:  # nothing is kept: a rerun starts over
        ex = drive.start(pool, setup)
        bar = drive.bar(len(steps) * len(walks), "walk", "fidelity")
        data = run_fidelity(setup, ex, steps, walks, bar.update)
    logs.write_sidecar(out / "fidelity.json", FIDELITY_FORMAT, **data)

    figure = save_fidelity(data, out / "fidelity.png")
    data["files"] = {"json": str(out / "fidelity.json"), "figure": str(figure)}

    def human() -> None:
        click.echo(
            f"{'setting':<32}{'steps':>6}{'r_GP med':>10}{'worst':>8}{'speed med':>11}"
            f"{'worst':>8}{'mirror med':>12}{'worst':>8}{'tripod':>9}{'slip':>7}"
        )
        for s in data["settings"]:
            d, m = s["deviation"], s["mirror"]
            trip = s["walks"]["tripod-intact"]
            slip = trip["slip_ratio"]
            click.echo(
                f"{s['name']:<32}{s['steps_per_iteration']:>6}"
                f"{100 * d['r_gp']['median']:>9.2f}%{100 * d['r_gp']['worst']:>7.2f}%"
                f"{100 * d['speed']['median']:>10.2f}%{100 * d['speed']['worst']:>7.2f}%"
                f"{100 * m['median']:>11.2f}%{100 * m['worst']:>7.2f}%"
                f"{(trip['r_gp'] or float('nan')):>9.1f}"
                f"{(slip if slip is not None else float('nan')):>7.3f}"
                + ("  *" if s["within_tolerance"] else "")
            )
        click.echo(f"finest       {data['finest']}")
        click.echo(f"recommended  {data['recommended'] or 'none within 2 % / 5 %'}  (* = within)")
        click.echo(f"files        {figure}, {out / 'fidelity.json'}")

    drive.finish(data, human)


def _ranking(rhythms: int, seed: int, pool, out: Path | None, as_json: bool, setup) -> None:
    """``fidelity --ranking``: the ranking panel (``checks.ranking``) and its files."""
    from hexagait.checks import ranking

    out = out or Path("runs") / "fidelity-ranking"
    settings = set(ranking.CANDIDATES.values()) | set(ranking.JUDGES.values())
    with LongRun(as_json, hint="") as drive:
        ex = drive.start(pool, setup)
        bar = drive.bar(len(settings) * len(ranking.GROUPS) * rhythms, "walk", "ranking")
        data = ranking.run_ranking(setup, ex, rhythms, seed, on_batch=bar.update)
    data["files"] = {k: str(p) for k, p in ranking.write_ranking(out, data).items()}
    drive.finish(data, lambda: click.echo(ranking.ranking_markdown(data), nl=False))

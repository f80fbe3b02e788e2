"""``hexagait adapt``: the coordination-rule method under the thesis protocol."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from hexagait.cli import base
from hexagait.cli.options import config_from, config_options
from hexagait.infra import logs
from hexagait.methods import AdaptParams


@base.main.command()
@click.option(
    "--seed",
    type=int,
    default=0,
    show_default=True,
    help="Seeds the amputation instant within MC 3.",
)
@config_options(AdaptParams, ["max_cycles", "settle_tolerance"])
@base.run_options
@base.gui_option
@click.option(
    "--detect",
    is_flag=True,
    help="Tell the method nothing: the damage (--leg, --damage) strikes at the random "
    "instant and the diagnoser's alarm tells the rules what it diagnosed (docs/diagnosis.md).",
)
@click.option(
    "--plot/--no-plot",
    default=True,
    show_default=True,
    help="Also draw the adaptation figure (PNG) next to the log.",
)
@base.user_errors
@base.condition_options(base.rule_policy_option)
def adapt(condition, seed, target, plot, gui, detect, **settings) -> None:
    """Adapt the rhythm online after losing legs (coordination rules + CCARs).

    Protocol (thesis 5.5): two MCs of tripod, the legs are lost at a random instant of MC 3
    (drawn from --seed), the rhythm adapts until no swing start changes for five consecutive
    MCs or --max-cycles end, and r_GP is scored over the final five MCs. --damage strikes at
    the same instant (a shortened leg from the start); the method is told only of lost legs,
    with --policy drop of the damaged ones too, and with --policy limp of the damage itself.
    """
    from hexagait.methods import run_adapt, validate
    from hexagait.model import reference_leg

    params = config_from(AdaptParams, settings, ["max_cycles", "settle_tolerance"])
    if detect:
        return _detect(condition, seed, target, plot, gui, params)
    told = validate(condition, params)
    setup = target.setup(gui)
    out = target.out_or(base.run_dir("adapt", condition, seed))
    logs.ensure_dir(out)
    result, data = run_adapt(condition, seed, setup, params)
    config = {
        "command": "adapt",
        "amputated": list(told),
        "damage": condition.spec,
        "policy": condition.policy,
        "seed": seed,
        "params": params.as_dict(),
    }

    def human(data: dict[str, Any], paths: dict[str, Path]) -> None:
        r = data["r_gp"]
        click.echo(
            f"r_GP        {r:.2f}" if r is not None else f"r_GP        none ({data['status']})"
        )
        click.echo(
            f"settled     {'yes' if data['settled'] else 'no'} after {data['cycles']} MCs "
            f"(adaptation {data['adaptation_cycles']} MCs)"
        )
        click.echo(f"amputation  at MC phase {data['amputation_phase']:.3f} of MC 3")
        click.echo(f"swing       {data['swing']:.3f}  ({data['swing'] / 3.141592653589793:.3f} pi)")
        click.echo(f"phases      {base.fmt_phases(data['phases'])}")
        click.echo(f"  (leg {reference_leg(told)} at 0) {base.fmt_phases(data['phases_aligned'])}")
        click.echo(f"violations  {data['violation_fraction'] * 100:.1f} % of the final 5 MCs")
        click.echo(f"log         {paths['csv']}")
        for f in data.get("figures", []):
            click.echo(f"figure      {f}")

    base.finish_run(out, result, data, config, setup, target.as_json, human, plot)


def _detect(condition, seed, target, plot, gui, params: AdaptParams) -> None:
    """``adapt --detect``: the damage untold, the diagnosis drives the rules."""
    from hexagait.methods import run_detect

    if condition.policy != "keep":
        raise ValueError("--policy: not with --detect (the diagnosis picks lost or limp)")
    truth = condition.damage if condition.damage.injuries else None
    setup = target.setup(gui)
    out = target.out_or(base.run_dir("adapt", condition, seed, "-detect"))
    logs.ensure_dir(out)
    result, data = run_detect(truth, seed, setup, params)
    config = {
        "command": "adapt",
        "detect": True,
        "damage": truth.spec if truth is not None else "intact",
        "seed": seed,
        "params": params.as_dict(),
    }

    def human(data: dict[str, Any], paths: dict[str, Path]) -> None:
        det = data["detect"]
        r = data["r_gp"]
        click.echo(
            f"r_GP        {r:.2f}" if r is not None else f"r_GP        none ({data['status']})"
        )
        click.echo(f"damage      {det['true_damage']} at iteration {det['strike_iteration']}")
        if det["alarm_iteration"] is None:
            click.echo("diagnosis   no alarm: walked on, told nothing")
        else:
            click.echo(
                f"diagnosis   {det['diagnosed']} at iteration {det['alarm_iteration']} "
                f"(latency {det['latency_mc']:.3f} MC, {det['latency_s']:.3f} s)"
            )
        click.echo(f"phases      {base.fmt_phases(data['phases'])}")
        click.echo(f"log         {paths['csv']}")
        for f in data.get("figures", []):
            click.echo(f"figure      {f}")

    base.finish_run(out, result, data, config, setup, target.as_json, human, plot)

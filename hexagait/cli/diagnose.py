"""``hexagait diagnose``: a run log diagnosed from what the robot sensed (docs/diagnosis.md)."""

from __future__ import annotations

from pathlib import Path

import click

from hexagait.cli import base


@base.main.command()
@click.argument("log", type=click.Path(dir_okay=False, path_type=Path))
@base.json_option
@base.user_errors
def diagnose(log, as_json) -> None:
    """Diagnose leg damage in a run's CSV log (from score, adapt, miguel, ...).

    The diagnoser reads only the sensing columns (swing indicators, foot contacts, CF
    torques, joint angles, roll and pitch), never the damage vector, and prints the verdict
    (leg, kind, severity, confidence, when the alarm was raised) and one line per MC.
    """
    from hexagait.methods.diagnosis.offline import diagnose_log

    data = diagnose_log(log)

    def human() -> None:
        if data["alarm"]:
            sev = data["severity"]
            click.echo(f"diagnosis   {data['diagnosis']}")
            click.echo(
                f"alarm       iteration {data['alarm_iteration']} (MC {data['alarm_mc']:.2f}, "
                f"{data['alarm_time_s']:.2f} s)"
            )
            click.echo(
                f"leg {data['legs'][0]}       kind {data['kind']}"
                + (f", joint {data['joint']}" if data["joint"] else "")
                + (f", severity {sev:.2f}" if sev is not None else "")
                + f", confidence {data['confidence']:.2f}"
            )
        else:
            click.echo(f"diagnosis   intact (no alarm in {data['iterations']} iterations)")
        click.echo("mc  lead leg  evidence  diagnosis")
        for row in data["timeline"]:
            click.echo(
                f"{row['mc']:>2}  {row['lead_leg']:>8}  {row['lead_evidence']:>8.1f}  {row['spec']}"
            )

    base.emit(data, as_json, human)

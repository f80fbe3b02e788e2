"""``hexagait diagnose``: a run log diagnosed from what the robot sensed (docs/diagnosis.md)."""

from __future__ import annotations

from pathlib import Path

import click

from hexagait.cli import base
from hexagait.cli.long import LongRun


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
    from hexagait.methods.diagnosis import diagnose_log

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


@base.main.command("diagnosis-study")
@base.output_option("Directory of the case records and the table (default runs/diagnosis-study).")
@click.option(
    "--lost-seeds",
    type=click.IntRange(1),
    default=5,
    show_default=True,
    help="Strike instants of each lost leg (legs 1, 5, 3).",
)
@click.option(
    "--graded-seeds",
    type=click.IntRange(0),
    default=2,
    show_default=True,
    help="Strike instants of each graded damage (a shortened leg walks once).",
)
@click.option(
    "--damage-cycles",
    type=click.IntRange(4),
    default=8,
    show_default=True,
    help="MCs of each damage walk (the strike falls in MC 3).",
)
@click.option(
    "--intact-cycles",
    type=click.IntRange(5),
    default=20,
    show_default=True,
    help="MCs of each intact reference-gait walk.",
)
@click.option(
    "--adapt-walk/--no-adapt-walk",
    default=True,
    show_default=True,
    help="Also watch adapt --detect without a damage on flat ground and both frictions (one "
    "walk each: without a damage the seed draws only a strike's instant, so every seed walks "
    "the same).",
)
@click.option(
    "--delay-seeds",
    type=click.IntRange(0),
    default=0,
    show_default=True,
    help="The delay sweep: runs of the told method told 0, 0.5, 1, 2 and 5 MCs late, per "
    "thesis scenario (legs 0, 4, 2 lost).",
)
@click.option(
    "--e2e-seeds",
    type=click.IntRange(0),
    default=0,
    show_default=True,
    help="End to end on graded damage: runs of the rule method told (limp) and told nothing "
    "(adapt --detect), per damage, with the same seeds.",
)
@base.executor_options
@base.user_errors
def diagnosis_study(
    out,
    lost_seeds,
    graded_seeds,
    damage_cycles,
    intact_cycles,
    adapt_walk,
    delay_seeds,
    e2e_seeds,
    pool,
) -> None:
    """The diagnoser on held-out legs 1, 5, 3 and on intact walking (docs/diagnosis.md).

    Lost legs and graded damages struck at seeded instants of a tripod walk, intact walking
    of the reference gaits on every ground and of adapt --detect; with --delay-seeds the
    told method told late, with --e2e-seeds the rule method told and told nothing on graded
    damage. Finished cases are kept (one JSON record each in OUT/cases/, the same on any
    executor); writes OUT/diagnosis.md and OUT/tables.json.
    """
    from hexagait.infra import logs
    from hexagait.sim import Setup
    from hexagait.study import (
        TABLES_FORMAT,
        DiagnosisStudyConfig,
        markdown,
        run_diagnosis_study,
        tables,
    )

    out = out or Path("runs") / "diagnosis-study"
    config = DiagnosisStudyConfig(
        lost_seeds=lost_seeds,
        graded_seeds=graded_seeds,
        intact_cycles=intact_cycles,
        damage_cycles=damage_cycles,
        adapt_walk=adapt_walk,
        delay_seeds=delay_seeds,
        e2e_seeds=e2e_seeds,
    )

    # finished cases are kept: the same command continues an interrupted study
    with LongRun(hint=base.RERUN_HINT) as drive:
        drive.hold(out)
        bar = drive.bar(len(config.cases()), "case", "diagnosis")

        def progress(name: str, record: dict) -> None:
            said = record.get("diagnosed") or f"r_GP {record.get('r_gp')}"  # delay: no diagnosis
            bar.set_postfix_str(f"{name}: {said}")
            bar.update()

        executor = drive.start(pool, Setup())
        records = run_diagnosis_study(out, config, progress=progress, executor=executor)
        t = tables(records)
        logs.write_sidecar(Path(out) / "tables.json", TABLES_FORMAT, **t)
        text = markdown(t)
        logs.write_text(Path(out) / "diagnosis.md", text)
    drive.finish({}, lambda: click.echo(text))

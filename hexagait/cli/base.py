"""Shared pieces of the ``hexagait`` command line: the group, options, error handling.

Every command validates its input, calls one library function, prints a short report (or
exactly one JSON object with ``--json``) and writes its files atomically. Bad input ends
with one line on stderr and exit status 2; a failed run (robot tipped over, simulation blew
up) is reported in the summary and exits with status 3. SIGINT (Ctrl-C) and SIGTERM end a
command with one line and status 130 or 143 (128 + the signal), after the cleanup of an
exception has run: local workers killed, output files as of the last atomic write.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

if TYPE_CHECKING:
    from hexagait.sim import Setup

from hexagait.cli.options import in_flags
from hexagait.infra import logs
from hexagait.model import POLICIES, POSTURES, RULE_POLICIES
from hexagait.sim import DEFAULT_ENGINE, ENGINES

#: ``**SHOWN`` in a click option: its default shown in --help.
SHOWN: dict[str, Any] = {"show_default": True}
EXIT_BAD_INPUT = 2
EXIT_RUN_FAILED = 3
#: What an interrupt's line adds for a run continued with --resume (``user_errors``) ...
RESUME_HINT = "; continue with the same options and --resume"
#: ... and for one that keeps its finished work when run again with the same options.
RERUN_HINT = "; run it again with the same options to continue"

LEG_HELP = "Amputated leg label 0..5 (repeat for several): 0 FL, 1 FR, 2 HL, 3 HR, 4 ML, 5 MR."


class UserError(Exception):
    """Bad input: reported as one line, no traceback."""


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM, raised where the main thread is, as Ctrl-C is: every ``finally``
    and ``with`` on the way out runs, whichever signal it was."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _on_signal(signum: int, frame: Any) -> None:
    # once is enough: a second Ctrl-C during the cleanup would print a traceback
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    raise Interrupted(signum)


@contextlib.contextmanager
def _signals_interrupt() -> Iterator[None]:
    """SIGINT and SIGTERM raise ``Interrupted`` for the duration (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    saved = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    for sig in saved:
        signal.signal(sig, _on_signal)
    try:
        yield
    finally:
        for sig, handler in saved.items():
            signal.signal(sig, handler)


def _fail(message: str) -> None:
    click.echo(f"hexagait: error: {message}", err=True)
    sys.exit(EXIT_BAD_INPUT)


def user_errors(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Turn the library's input errors into one clean line on stderr."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except (UserError, ValueError, logs.OutputError) as e:
            _fail(in_flags(str(e)))  # the library names its parameters, the command its flags
        except KeyboardInterrupt as e:
            signum = getattr(e, "signum", signal.SIGINT)
            # the long-command driver (cli.long) says how its run continues; before it
            # started, a command with --resume continues with it
            hint = getattr(e, "hint", None)
            if hint is None:
                hint = RESUME_HINT if "resume" in kwargs else ""
            name = signal.Signals(signum).name
            click.echo(f"hexagait: interrupted by {name}{hint}", err=True)
            sys.exit(128 + signum)

    return wrapper


def emit(data: dict[str, Any], as_json: bool, human: Callable[[], None]) -> None:
    if as_json:
        click.echo(logs.to_json(data, indent=None))
    else:
        human()


def finish_run(
    out: Path,
    result: Any,
    summary: dict[str, Any],
    config: dict[str, Any],
    setup: Setup,
    as_json: bool,
    human: Callable[[dict[str, Any], dict[str, Path]], None],
    plot: bool = False,
) -> None:
    """The end of every single-run command: write ``log.csv`` and ``log.json`` into ``out``,
    draw the run's figure with ``plot``, print the summary (``--json`` or ``human(data,
    paths)``) and exit with EXIT_RUN_FAILED when the run tipped over or blew up."""
    from hexagait.sim import write_run

    paths = write_run(out, "log", result, summary, config, setup)
    data = {**summary, "log": str(paths["csv"])}
    if plot:
        from hexagait.figures import plot_run

        data["figures"] = [str(p) for p in plot_run(paths["csv"], out)]
    emit(data, as_json, lambda: human(data, paths))
    exit_for_status(result.status)


def walkable_legs(values: tuple[int, ...]) -> tuple[int, ...]:
    from hexagait.model import check_walkable

    return check_walkable(values)


def fmt_phases(phases: list[float | None]) -> str:
    return ", ".join("  -  " if p is None else f"{p:5.3f}" for p in phases)


class _Group(click.Group):
    """Click's usage errors, reduced to one line as every other input error."""

    def main(self, *args: Any, **kwargs: Any) -> Any:
        kwargs["standalone_mode"] = False
        try:
            with _signals_interrupt():
                return super().main(*args, **kwargs)
        except click.exceptions.Exit as e:
            sys.exit(e.exit_code)
        except click.exceptions.Abort as e:
            signum = getattr(e.__cause__, "signum", signal.SIGINT)  # before a command ran
            click.echo(f"hexagait: interrupted by {signal.Signals(signum).name}", err=True)
            sys.exit(128 + signum)
        except click.ClickException as e:
            _fail(e.format_message().replace("\n", " "))


leg_option = click.option("--leg", "legs", type=int, multiple=True, help=LEG_HELP, metavar="J")
json_option = click.option(
    "--json", "as_json", is_flag=True, help="Print exactly one JSON object on stdout."
)


def output_option(help: str, directory: bool = True) -> Callable[[Callable[..., Any]], Any]:
    """--out: where a command writes, a directory (or a file, ``directory=False``)."""
    kind = {"file_okay": False} if directory else {"dir_okay": False}
    return click.option("--out", type=click.Path(path_type=Path, **kind), default=None, help=help)


out_option = output_option("Output directory (default: under runs/).")


def map_option(
    help: str, required: bool = False, multiple: bool = False
) -> Callable[[Callable[..., Any]], Any]:
    """--map: a behaviour map (map.csv from `hexagait map`, or its directory), given to the
    command as ``map_path``; ``multiple``: repeatable, a tuple given as ``map_paths``."""
    return click.option(
        "--map",
        "map_paths" if multiple else "map_path",
        type=click.Path(path_type=Path),
        default=() if multiple else None,
        required=required,
        multiple=multiple,
        help=help,
    )


gui_option = click.option(
    "--gui",
    is_flag=True,
    help="Watch the run in PyBullet's window, in real time (needs a display).",
)


@dataclasses.dataclass(frozen=True)
class Workers:
    """Where the simulations of a command run (--executor, --workers, --scheduler and a
    tls:// scheduler's --tls-ca-file, --tls-cert, --tls-key)."""

    kind: str = "local"
    workers: int | None = None
    scheduler: str | None = None
    tls_ca_file: str | None = None
    tls_cert: str | None = None
    tls_key: str | None = None

    def tls(self) -> Any:
        """The certificate files as one ``infra.parallel.Tls`` (None without any)."""
        from hexagait.infra import Tls

        if self.tls_ca_file is None and self.tls_cert is None and self.tls_key is None:
            return None
        if self.tls_ca_file is None or self.tls_cert is None:
            raise ValueError(
                "`tls_ca_file` and `tls_cert` go together (and `tls_key` unless the "
                "certificate file holds the key)"
            )
        return Tls(self.tls_ca_file, self.tls_cert, self.tls_key)

    @property
    def chosen(self) -> bool:
        """Whether any of the three flags was given (not all at their defaults)."""
        return self != Workers()

    def start(self, setup: Setup) -> Any:
        """The executor (``infra.parallel.make_executor``), every worker process with its
        simulation of ``setup`` (``sim.episode.simulation``; a search's setup, when there is
        one: a worker builds the judge's engine when it first walks on it)."""
        from hexagait.infra import make_executor
        from hexagait.sim import simulation

        return make_executor(
            self.kind, self.workers, self.scheduler, simulation, (setup,), tls=self.tls()
        )


def executor_options(fn: Callable[..., Any]) -> Callable[..., Any]:
    """--workers, --executor, --scheduler and a tls:// scheduler's certificate files: where
    the simulations of a command run, given to the command as one ``pool``, a ``Workers``."""

    @functools.wraps(fn)
    def command(
        *args: Any,
        workers: int | None,
        executor: str,
        scheduler: str | None,
        tls_ca_file: str | None,
        tls_cert: str | None,
        tls_key: str | None,
        **kwargs: Any,
    ) -> Any:
        pool = Workers(executor, workers, scheduler, tls_ca_file, tls_cert, tls_key)
        return fn(*args, pool=pool, **kwargs)

    pem = click.Path(exists=True, dir_okay=False)

    options = (
        click.option(
            "--workers",
            type=int,
            default=None,
            help="Local worker processes [default: the machine's cores].",
        ),
        click.option(
            "--executor",
            type=click.Choice(["local", "dask", "inline"]),
            default="local",
            show_default=True,
            help="Where the simulations run: local processes, a Dask cluster (--scheduler, "
            "docs/evolution.md) or inline in this process.",
        ),
        click.option(
            "--scheduler",
            default=None,
            metavar="ADDRESS",
            help="Dask scheduler address, e.g. tcp://HOST:8786, or tls://HOST:8786 with the "
            "certificate files below (with --executor dask; docs/scale.md).",
        ),
        click.option(
            "--tls-ca-file",
            type=pem,
            default=None,
            help="tls:// scheduler: the certificate authority's certificate (PEM).",
        ),
        click.option(
            "--tls-cert",
            type=pem,
            default=None,
            help="tls:// scheduler: this client's certificate (PEM; may hold the key too).",
        ),
        click.option(
            "--tls-key",
            type=pem,
            default=None,
            help="tls:// scheduler: this client's private key (PEM).",
        ),
    )
    for option in reversed(options):
        command = option(command)
    return command


weights_option = click.option(
    "--weights",
    default="calibrated",
    show_default=True,
    metavar="NAME|FILE",
    help="Reward normalisers: 'calibrated', 'thesis', or a JSON file from `calibrate`.",
)


posture_option = click.option(
    "--posture",
    type=click.Choice(POSTURES),
    default="none",
    show_default=True,
    help="The remaining legs' posture after a loss: 'none', the thesis's joint mapping, or "
    "'recentre', every remaining stance foot moved so that their centroid sits under the "
    "centre of mass (docs/damage.md; recorded in the sidecar as joint_mapping.posture).",
)


_sim = click.option(
    "--sim",
    "sim",
    multiple=True,
    metavar="NAME=VALUE",
    help="Set a simulation setting, e.g. physics_dt=0.0025, solver_iterations=20, "
    "ground_friction=1.5, servo.armature=0.005, model.body_mass=1.1 (repeatable; every "
    "SimConfig field, servo.* constant and model.* dimension or mass; recorded in the "
    "sidecar).",
)

_engine_option = click.option(
    "--engine",
    type=click.Choice(list(ENGINES)),
    default=None,
    help=f"Physics engine [default: {DEFAULT_ENGINE}]; "
    + "; ".join(f"{e.name} needs {e.install_hint}" for e in ENGINES.values() if e.install_hint)
    + " (recorded in the sidecar as sim.engine).",
)


def sim_option(fn: Callable[..., Any]) -> Callable[..., Any]:
    """--sim NAME=VALUE (repeatable) and --engine NAME, given to the command as one
    ``sim`` tuple: --engine NAME is --sim engine=NAME put first, so an explicit --sim wins."""

    @functools.wraps(fn)
    def command(*args: Any, engine: str | None, sim: tuple[str, ...], **kwargs: Any) -> Any:
        return fn(*args, sim=((f"engine={engine}",) if engine else ()) + tuple(sim), **kwargs)

    return _sim(_engine_option(command))


damage_option = click.option(
    "--damage",
    "damage",
    multiple=True,
    metavar="KIND:LEG[=F]",
    help="Leg damage (repeatable, or joined with '+'): lost:J, weak:J=F, slow:J=F, "
    "short:J=F (0 < F <= 1), locked:J.JOINT=ANGLE, free:J.JOINT (JOINT bc|cf|ft). A "
    "shortened leg is another robot and acts from the start.",
)


def batch_size_option(unit: str, split: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """--batch-size: how many ``unit`` one task simulates (at least 1; checked before any)."""
    return click.option(
        "--batch-size",
        type=click.IntRange(min=1),
        default=None,
        help=f"{unit} per task [default: each {split} split evenly, 4 tasks per worker].",
    )


def search_run_options(unit: str, split: str) -> Callable[[Callable[..., Any]], Any]:
    """The options of a resumable search (``evolve``, ``map``): the executor's, --batch-size
    of ``unit`` per task and --resume from the checkpoint in --out."""
    resume = click.option(
        "--resume", is_flag=True, help="Continue the run in --out from its checkpoint."
    )

    def decorate(fn: Callable[..., Any]) -> Any:
        return executor_options(batch_size_option(unit, split)(resume(fn)))

    return decorate


def _policy_option(choices: tuple[str, ...], text: str) -> Callable[..., Any]:
    return click.option(
        "--policy", type=click.Choice(choices), default="keep", show_default=True, help=text
    )


_KEEP_DROP = (
    "With --damage: keep the damaged leg working (keep), or give it up: lift it to the "
    "amputation pose and treat it as lost (drop)"
)
policy_option = _policy_option(POLICIES, _KEEP_DROP + ".")
#: adapt's: the rule method can also limp.
rule_policy_option = _policy_option(
    RULE_POLICIES,
    _KEEP_DROP + "; or limp: told the damage, the leg walks on with a posture that makes up "
    "for it, or is given up when its tripod partners cannot carry what it no longer does "
    "(docs/damage.md).",
)


@dataclasses.dataclass(frozen=True)
class RunTarget:
    """What a command that simulates and writes a run was asked for: where it writes (--out,
    None for the command's own default under runs/), whether it prints JSON (--json), and the
    reward weights and simulation settings it runs with (--weights, --sim, --engine)."""

    out: Path | None = None
    as_json: bool = False
    weights: str = "calibrated"
    sim: tuple[str, ...] = ()
    posture: str = "none"

    def setup(self, gui: bool = False) -> Setup:
        """The Setup the run simulates with (``setup_from``)."""
        return setup_from(self.weights, self.sim, gui, self.posture)

    def out_or(self, default: Path) -> Path:
        """--out, or ``default`` when it was not given."""
        return self.out or default


def run_options(fn: Callable[..., Any]) -> Callable[..., Any]:
    """--out, --json, --weights, --posture, --sim and --engine: what every command that
    simulates and writes a run takes, in that order, given to the command as one ``target``, a
    ``RunTarget``."""

    @functools.wraps(fn)
    def command(
        *args: Any,
        out: Path | None,
        as_json: bool,
        weights: str,
        posture: str,
        sim: tuple[str, ...],
        **kw: Any,
    ) -> Any:
        return fn(*args, target=RunTarget(out, as_json, weights, sim, posture), **kw)

    return out_option(json_option(weights_option(posture_option(sim_option(command)))))


def search_option(fn: Callable[..., Any]) -> Callable[..., Any]:
    """--search-sim NAME=VALUE|fast (repeatable): the settings a search's episodes run on,
    given to the command as one ``search`` tuple (empty: the search runs on --sim)."""
    from hexagait.sim import SEARCH_PRESETS

    presets = "; ".join(f"{k} is {' '.join(v)}" for k, v in SEARCH_PRESETS.items())
    return click.option(
        "--search-sim",
        "search",
        multiple=True,
        metavar="NAME=VALUE|fast",
        help="Run the search's episodes on other simulation settings (repeatable, the names "
        f"of --sim, applied over --sim; or a preset: {presets}); every reported r_GP is "
        "walked again on --sim, the judge, and the search's own is reported as search_r_gp "
        "(docs/fidelity.md).",
    )(fn)


def search_setup_from(setup: Setup, search: tuple[str, ...]) -> Setup | None:
    """The search's Setup: ``setup`` (the judge's) with the ``--search-sim`` settings applied;
    None without any."""
    if not search:
        return None
    from hexagait.sim import apply_search_options

    config, morphology = apply_search_options(search, setup.sim, setup.morphology)
    return dataclasses.replace(setup, sim=config, morphology=morphology)


def damage_from(specs: tuple[str, ...]):
    """The parsed ``--damage`` specs, or None when none was given."""
    from hexagait.model import Damage

    return Damage.parse(specs) if specs else None


def condition_from(legs: tuple[int, ...], specs: tuple[str, ...], policy: str = "keep"):
    """The command line's --leg, --damage and --policy as one ``Condition`` (each --leg J
    folded into the damage as lost:J; checked walkable)."""
    from hexagait.model import Condition

    return Condition.of(legs, damage_from(specs), policy)


def condition_options(
    policy: Callable[..., Any] | None = None,
) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """--leg, --damage and (with ``policy``, one of the policy options) --policy as the one
    keyword argument ``condition`` (``condition_from``): the command never sees the pieces.
    Decorate below ``user_errors``, so that a bad condition is its one line."""

    def decorate(fn: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(fn)
        def wrapper(*args: Any, legs: tuple[int, ...], damage: tuple[str, ...], **kw: Any) -> Any:
            chosen = kw.pop("policy", "keep")
            return fn(*args, condition=condition_from(legs, damage, chosen), **kw)

        for option in (policy, damage_option, leg_option):
            if option is not None:
                wrapper = option(wrapper)
        return wrapper

    return decorate


def run_dir(command: str, condition: Any, seed: int, mode: str = "") -> Path:
    """**The** default directory of one run of ``command`` under ``condition``:
    ``runs/<command>/<scenario file tag><mode>-seed<S>`` (``Scenario.of_condition``: an
    amputation 'leg0', a damage with its policy 'weak4=0.5-keep', an amputation with a damage
    'lost0+weak4=0.5-keep'; ``mode`` such as '-detect' keeps another way of running apart)."""
    from hexagait.model import Scenario

    tag = Scenario.of_condition(condition).file_tag
    return Path("runs") / command / f"{tag}{mode}-seed{seed}"


def setup_from(
    weights: str, sim: tuple[str, ...] = (), gui: bool = False, posture: str = "none"
) -> Setup:
    """The Setup a command runs with: reward weights, ``--sim`` settings, ``--gui`` and
    ``--posture`` (the joint mapping's, ``model.posture``)."""
    from hexagait.model import JointMapping
    from hexagait.sim import Setup, apply_sim_options, load_weights

    config, morphology = apply_sim_options(sim)
    mapping = JointMapping(posture=posture)
    return Setup(
        sim=config, morphology=morphology, mapping=mapping, weights=load_weights(weights), gui=gui
    )


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="hexagait")
def main() -> None:
    """Gait-rhythm adaptation of a hexapod robot after leg amputation.

    Legs: 0 front-left, 1 front-right, 2 hind-left, 3 hind-right, 4 middle-left,
    5 middle-right. Phases are swing starts in radians within the motion cycle (MC, 2*pi).
    """


def exit_for_status(status: str) -> None:
    """A run that tipped over or blew up is reported and ends with EXIT_RUN_FAILED."""
    if status != "ok":
        click.echo(f"hexagait: run failed: {status}", err=True)
        sys.exit(EXIT_RUN_FAILED)

"""Parameters described once on their dataclass (hexagait.infra.params) and the command line's
options generated from them (hexagait.cli.options)."""

from __future__ import annotations

import dataclasses
import re

import click
import pytest
from click.testing import CliRunner

from hexagait.benchmark.protocol import BenchmarkConfig
from hexagait.checks.throughput import ThroughputConfig
from hexagait.cli import main
from hexagait.cli.options import config_from, config_options, flag_error
from hexagait.infra.params import check_ranges, described, param
from hexagait.methods.adapt import AdaptParams
from hexagait.methods.evolution.optimiser import EvolutionConfig
from hexagait.methods.ite.map_run import MapConfig
from hexagait.methods.ite.mboa import IteParams
from hexagait.study.config import DAMAGE_EVOLUTION, StudyConfig


@dataclasses.dataclass(frozen=True)
class Toy:
    count: int = param(3, "How many.", low=1)
    share: float = param(0.5, "A fraction.", low=0, high=1)
    rate: float = param(2.0, "A rate.", low=0, low_open=True)
    kind: str = param("a", "Which.", choices=("a", "b"))
    hidden: int = 7  # not a parameter of the command line

    def __post_init__(self) -> None:
        check_ranges(self)


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"count": 0}, "count: must be at least 1, got 0"),
        ({"count": 1.5}, "count: must be an integer, got 1.5"),
        ({"count": True}, "count: must be an integer, got True"),
        ({"share": 1.5}, "share: must be in [0, 1], got 1.5"),
        ({"share": float("nan")}, "share: must be a finite number, got nan"),
        ({"rate": 0.0}, "rate: must be positive, got 0.0"),
        ({"kind": "c"}, "kind: must be one of a, b, got 'c'"),
    ],
)
def test_a_value_outside_its_range_is_refused_naming_the_parameter(kwargs, message):
    with pytest.raises(ValueError) as e:
        Toy(**kwargs)
    assert str(e.value) == message


def _command():
    @click.command()
    @config_options(Toy)
    @config_options(Toy(count=9), ["count"], prefix="other-", help_prefix="Other: ")
    def toy(**arguments):
        click.echo(repr(config_from(Toy, arguments)))
        click.echo(repr(config_from(Toy(count=9), arguments, ["count"], prefix="other-")))

    return toy


def test_options_carry_the_dataclass_defaults_ranges_and_help():
    r = CliRunner().invoke(_command(), ["--help"], terminal_width=200)
    assert r.exit_code == 0
    text = " ".join(r.output.split())
    assert "--count INTEGER RANGE How many. [default: 3; x>=1]" in text
    assert "--share FLOAT RANGE A fraction. [default: 0.5; 0<=x<=1]" in text
    assert "--rate FLOAT RANGE A rate. [default: 2.0; x>0]" in text
    assert "--kind [a|b] Which. [default: a]" in text
    assert "--other-count INTEGER RANGE Other: how many. [default: 9; x>=1]" in text
    assert "--hidden" not in text


def test_arguments_build_the_configs_and_a_range_is_checked_by_click():
    r = CliRunner().invoke(_command(), ["--share", "0.25", "--other-count", "4"])
    assert r.exit_code == 0, r.output
    assert r.output.splitlines() == [
        repr(Toy(share=0.25)),
        repr(Toy(count=4)),
    ]
    r = CliRunner().invoke(_command(), ["--count", "0"])
    assert r.exit_code == 2 and "--count" in r.output


def test_library_errors_are_translated_into_flags():
    flags = {"population": "--damage-population", "min_population": "--damage-min-population"}
    e = flag_error(ValueError("min_population: must be in [1, `population` = 5], got 9"), flags)
    assert str(e) == "--damage-min-population must be in [1, --damage-population = 5], got 9"
    # an unknown parameter keeps its name, without the quotes; other errors pass unchanged
    e = flag_error(ValueError("methods: ite needs a `map`"), {"methods": "--methods"})
    assert str(e) == "--methods ite needs a map"
    same = ValueError("no such file")
    assert flag_error(same, flags) is same


@pytest.mark.parametrize(
    "command,source",
    [
        ("evolve", EvolutionConfig),
        ("map", MapConfig),
        ("ite", IteParams),
        ("adapt", AdaptParams),
        ("experiment", StudyConfig),
        ("throughput", ThroughputConfig),
        ("benchmark", BenchmarkConfig),
    ],
)
def test_every_generated_option_shows_its_dataclass_default(command, source):
    r = CliRunner().invoke(main, [command, "--help"], terminal_width=400)
    text = " ".join(r.output.split())
    flags = {p.opts[-1]: p for p in main.commands[command].params}
    shown = 0
    for f, p in described(source):
        flag = f"--{f.name}".replace("_", "-")
        if flag not in flags:
            continue  # a parameter the command does not offer (the kernel's variance)
        shown += 1
        default = f.default
        if p.default_text is not None:  # a quoted parameter is shown as its flag
            default = re.sub(r"`(\w+)`", lambda m: _flag(m.group(1)), p.default_text)
        assert f"{p.help}" in text or p.help[1:] in text, flag
        assert f"[default: {default}" in text, flag
    assert shown >= 2


def test_the_damage_evolution_defaults_live_in_the_study_config():
    assert StudyConfig().damage_evolution == DAMAGE_EVOLUTION
    r = CliRunner().invoke(main, ["experiment", "--help"], terminal_width=400)
    text = " ".join(r.output.split())
    for name in ("generations", "population", "min_population"):
        flag = f"--damage-{name}".replace("_", "-")
        assert f"{flag} INTEGER RANGE" in text
        value = getattr(DAMAGE_EVOLUTION, name)
        assert f"[default: {value};" in text.split(flag, 1)[1].split("--", 1)[0]


def test_the_cli_names_the_flag_where_the_library_names_the_parameter(tmp_path):
    with pytest.raises(ValueError, match="^min_population: "):
        EvolutionConfig(population=5, min_population=10)
    r = CliRunner().invoke(
        main,
        [
            "experiment",
            "--damage",
            "weak:4=0.5",
            "--damage-population",
            "5",
            "--out",
            str(tmp_path),
        ],
    )
    assert r.exit_code == 2
    assert r.stderr.strip() == (
        "hexagait: error: --damage-min-population must be in [1, --damage-population = 5], got 10"
    )
    r = CliRunner().invoke(main, ["adapt", "--out", str(tmp_path)])
    assert r.exit_code == 2 and "amputated leg (--leg J) or a --damage" in r.stderr


def _flag(name: str) -> str:
    return f"--{name}".replace("_", "-")


def test_the_benchmark_runs_with_its_configs_defaults():
    """``run_benchmark``'s defaults are ``BenchmarkConfig``'s, the command's options too."""
    import inspect

    pytest.importorskip("gymnasium")
    from hexagait.benchmark.run import run_benchmark

    defaults = inspect.signature(run_benchmark).parameters
    config = BenchmarkConfig()
    for name in ("runs", "budget", "seed", "track"):
        assert defaults[name].default == getattr(config, name), name


def test_the_executor_flags_reach_a_command_as_one_value():
    from hexagait.cli.base import Workers, executor_options

    seen = []

    @click.command()
    @executor_options
    def command(pool):
        seen.append(pool)

    CliRunner().invoke(command, [], catch_exceptions=False)
    CliRunner().invoke(command, ["--executor", "inline", "--workers", "2"], catch_exceptions=False)
    assert seen == [Workers(), Workers("inline", 2, None)]
    assert not seen[0].chosen and seen[1].chosen

"""Click options generated from a parameters dataclass, the configs built back from them, and
the one translator of library errors into the flags a user typed.

A field declared with ``hexagait.infra.params.param`` becomes ``--name`` (``--prefix-name``):
its type (an integer or a number range, a choice), its default as the dataclass (or the given
instance) holds it, its help. ``config_from`` builds the dataclass from the command's
arguments, and ``flag_error`` turns the library's ``name: must be ...`` into ``--flag must be
...``: a default, a range or a help text is written once, on the dataclass.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import click

from hexagait.infra import Param, described, is_integer


def _flag(name: str, prefix: str) -> str:
    return f"--{prefix}{name}".replace("_", "-")


def _argument(name: str, prefix: str) -> str:
    return f"{prefix}{name}".replace("-", "_")


def _shown(default_text: str, prefix: str) -> str:
    """A computed default as the help shows it: a quoted parameter (```damage_runs```, the
    default is that parameter's value) becomes its flag, under the option's prefix."""
    return _QUOTED.sub(lambda m: _flag(m.group(1), prefix), default_text)


def _click_type(f: dataclasses.Field[Any], p: Param) -> Any:
    if p.choices is not None:
        return click.Choice(p.choices)
    integer = is_integer(f)
    if p.low is None and p.high is None:
        return int if integer else float
    if integer:
        low, high = (None if v is None else int(v) for v in (p.low, p.high))
        return click.IntRange(low, high, min_open=p.low_open, max_open=p.high_open)
    return click.FloatRange(p.low, p.high, min_open=p.low_open, max_open=p.high_open)


def _selected(
    source: Any, names: Sequence[str] | None
) -> list[tuple[dataclasses.Field[Any], Param]]:
    fields = dict((f.name, (f, p)) for f, p in described(source))
    unknown = [n for n in names or () if n not in fields]
    if unknown:
        raise TypeError(f"{type(source).__name__} has no param fields {unknown}")
    return [fields[n] for n in names] if names is not None else list(fields.values())


def config_options(
    source: Any,
    names: Sequence[str] | None = None,
    *,
    prefix: str = "",
    help_prefix: str = "",
) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Decorate a command with one option per ``param`` field of ``source`` (a dataclass type,
    or an instance whose values are the defaults), in field order or ``names``' order."""

    def decorate(fn: Callable[..., Any]) -> Callable[..., Any]:
        for f, p in reversed(_selected(source, names)):
            default = getattr(source, f.name) if not isinstance(source, type) else f.default
            text = f"{help_prefix}{p.help[0].lower()}{p.help[1:]}" if help_prefix else p.help
            if p.default_text is not None:  # a computed default: shown, the dataclass's applies
                fn = click.option(
                    _flag(f.name, prefix),
                    _argument(f.name, prefix),
                    type=_click_type(f, p),
                    default=None,
                    help=f"{text} [default: {_shown(p.default_text, prefix)}]",
                )(fn)
            else:
                fn = click.option(
                    _flag(f.name, prefix),
                    _argument(f.name, prefix),
                    type=_click_type(f, p),
                    default=default,
                    show_default=True,
                    help=text,
                )(fn)
        return fn

    return decorate


def config_from(
    source: Any,
    arguments: dict[str, Any],
    names: Sequence[str] | None = None,
    *,
    prefix: str = "",
    flags: Mapping[str, str] | None = None,
    **fixed: Any,
) -> Any:
    """The dataclass ``source`` (or a copy of the instance) with the options ``config_options``
    made for it taken out of ``arguments`` (None: the dataclass's default) and ``fixed``
    values; its errors name the flags: the generated ones, the command's and ``flags``
    (parameter -> flag of another name)."""
    values = dict(fixed)
    for f, _ in _selected(source, names):
        value = arguments.pop(_argument(f.name, prefix))
        if value is not None:
            values[f.name] = value
    named = {**command_flags(), **(flags or {})}
    named.update({f.name: _flag(f.name, prefix) for f, _ in _selected(source, names)})
    try:
        if isinstance(source, type):
            return source(**values)
        return dataclasses.replace(source, **values)
    except ValueError as e:
        raise flag_error(e, named) from None


_QUOTED = re.compile(r"`([a-z_][a-z0-9_.]*)`")


def in_flags(message: str, flags: Mapping[str, str] | None = None) -> str:
    """A library message in the flags of the command (``command_flags`` by default): its
    leading parameter (``runs: must be ...``) becomes the flag (``--runs must be ...``), and a
    parameter it quotes (```population```) the flag too; a parameter without a flag keeps its
    name. The library names its parameters, the command line its flags."""
    flags = command_flags() if flags is None else flags
    name, sep, rest = message.partition(": ")
    if sep and name in flags:
        message = f"{flags[name]} {rest}"
    return _QUOTED.sub(lambda m: flags.get(m.group(1), m.group(1)), message)


def flag_error(error: ValueError, flags: Mapping[str, str] | None = None) -> ValueError:
    """``error`` with its message ``in_flags`` (the same error when nothing changed)."""
    text = in_flags(str(error), flags)
    return error if text == str(error) else ValueError(text)


#: The library's parameters that commands take under another argument name.
LIBRARY_NAMES = {
    "amputated": "legs",
    "scenarios": "legs",
    "map": "map_paths",
    "maps": "map_paths",
    "kind": "executor",
    "alphas": "fixed_alpha",
}


def command_flags() -> dict[str, str]:
    """The running command's arguments and the flags that set them (``min_population`` ->
    ``--min-population``, ``amputated`` -> ``--leg``); empty outside a command."""
    ctx = click.get_current_context(silent=True)
    if ctx is None:
        return {}
    flags = {
        p.name: max(p.opts, key=len)
        for p in ctx.command.params
        if isinstance(p, click.Option) and p.name
    }
    for library, argument in LIBRARY_NAMES.items():
        if argument in flags:
            flags.setdefault(library, flags[argument])
    if "sim" in flags:  # the settings --sim NAME=VALUE sets
        from hexagait.sim import MODEL_FIELDS, SERVO_FIELDS, SIM_FIELDS

        for name in SIM_FIELDS + SERVO_FIELDS + MODEL_FIELDS:
            flags.setdefault(name, f"--sim {name}")
    return flags

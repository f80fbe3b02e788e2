"""**The** driver of every long command (``evolve``, ``map``, ``experiment``, ``benchmark``,
``rewalk``, ``diagnosis-study``, ``fidelity``): what each did by hand, once.

A command opens its run first (``infra.resume``: the lock and the checkpoint, so that a bad
``--out`` or other settings are refused before the first simulation), then drives it::

    with LongRun(as_json) as drive:
        executor = drive.start(pool, setup)           # stopped on the way out, in any way
        summary = drive.run(run, executor, batch_size, total=..., desc=...)
    drive.finish(data, human, failed=None or "why")   # the report, then EXIT_RUN_FAILED

* **one progress bar** per phase (``bar``, ``advance``, ``run``): tqdm on stderr, off with
  ``--json`` or when stderr is not a terminal, closed on the way out;
* **one interrupt path**: SIGINT and SIGTERM arrive as ``base.Interrupted`` (a
  ``KeyboardInterrupt``); the driver stops the executor and closes the bars, marks the
  interrupt with how the command continues (``hint``) and lets it reach ``base.user_errors``,
  which prints the one line and exits 130 or 143;
* **one lock**: a resumable run holds its directory through ``infra.resume`` (``evolve``,
  ``map``) or ``study.run_study`` (``experiment``); a command that keeps finished work
  another way holds it with ``hold(out)`` (``diagnosis-study``);
* **one report**: ``finish`` prints the summary (``--json``: one object) and ends a failed
  run with EXIT_RUN_FAILED and one line saying why.
"""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from hexagait.cli import base

if TYPE_CHECKING:
    from hexagait.infra import ResumableRun
    from hexagait.sim import Setup


class LongRun:
    """One long command's drive: its executor, progress bars and lock for the ``with``
    block, its report after it (module docstring). ``hint`` is what an interrupt's line adds:
    ``base.RESUME_HINT`` (the default) for a run continued with ``--resume``,
    ``base.RERUN_HINT`` for one that keeps its finished work when run again, ``""`` for one
    that starts over."""

    def __init__(self, as_json: bool = False, hint: str = base.RESUME_HINT) -> None:
        self.as_json = as_json
        self.hint = hint
        #: whether the bars are drawn: not with --json, not when stderr is not a terminal
        self.show = not as_json and sys.stderr.isatty()
        self._stack = contextlib.ExitStack()
        self._bars: list[Any] = []
        self._phases: dict[str, Any] = {}
        self._t0 = time.perf_counter()

    def __enter__(self) -> LongRun:
        self._stack.__enter__()
        self._t0 = time.perf_counter()
        return self

    def __exit__(self, kind: Any, error: BaseException | None, tb: Any) -> bool:
        for bar in self._bars:
            bar.close()
        self._bars.clear()
        self._phases.clear()
        if isinstance(error, KeyboardInterrupt) and getattr(error, "hint", None) is None:
            error.hint = self.hint  # type: ignore[attr-defined]
        return bool(self._stack.__exit__(kind, error, tb))

    @property
    def seconds(self) -> float:
        """Wall seconds since the ``with`` block began."""
        return time.perf_counter() - self._t0

    # -- what the block holds ---------------------------------------------------------------
    def start(self, pool: base.Workers, setup: Setup) -> Any:
        """The executor of ``pool`` (``Workers.start``), its workers with ``setup``'s
        simulation; stopped when the block ends (an interrupt or error kills local workers)."""
        return self._stack.enter_context(pool.start(setup))

    def hold(self, out: Path) -> None:
        """Hold ``out``'s lock (``infra.lock``) for the block: a second run into it is refused
        naming this one's PID."""
        from hexagait.infra import locked

        self._stack.enter_context(locked(out))

    # -- progress ---------------------------------------------------------------------------
    def bar(self, total: int, unit: str, desc: str, initial: int = 0) -> Any:
        """A new progress bar (tqdm on stderr; drawn only when ``show``), closed when the
        block ends if not before."""
        from tqdm import tqdm

        bar = tqdm(
            total=total,
            initial=initial,
            unit=unit,
            desc=desc,
            disable=not self.show,
            file=sys.stderr,
            dynamic_ncols=True,
        )
        self._bars.append(bar)
        return bar

    def advance(self, phase: str, done: int, total: int, unit: str) -> None:
        """Phase ``phase``'s bar (made on first use) at ``done`` of ``total``: the form of
        a library's ``progress(phase, done, total)`` callback."""
        if not self.show:
            return
        bar = self._phases.get(phase)
        if bar is None:
            bar = self._phases[phase] = self.bar(total, unit, phase)
        bar.n = done
        bar.refresh()

    def run(
        self,
        run: ResumableRun,
        executor: Any,
        batch_size: int | None,
        *,
        total: int,
        desc: str,
        initial: int = 0,
        on_step: Callable[[Any, dict[str, Any]], None] | None = None,
    ) -> dict[str, Any]:
        """Run an opened resumable ``run`` to its end on ``executor`` (``ResumableRun.run``)
        behind one bar of ``total`` evaluations (``initial`` done by the run resumed);
        ``on_step(bar, entry)`` hears each step's progress entry. Returns the summary."""
        bar = self.bar(total, "eval", desc, initial)
        step = None if on_step is None else (lambda entry: on_step(bar, entry))
        try:
            return run.run(executor, batch_size, bar.update, step)
        finally:
            bar.close()

    # -- the end ----------------------------------------------------------------------------
    def finish(
        self, data: dict[str, Any], human: Callable[[], None], failed: str | None = None
    ) -> None:
        """The report: ``data`` as one JSON object with ``--json``, else ``human()``; then,
        when ``failed`` says why, one line on stderr and EXIT_RUN_FAILED."""
        base.emit(data, self.as_json, human)
        if failed is not None:
            click.echo(f"hexagait: run failed: {failed}", err=True)
            sys.exit(base.EXIT_RUN_FAILED)

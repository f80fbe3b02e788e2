"""One resume mechanism for every resumable run (the evolution, the behaviour map, the study).

A resumable run writes into one output directory and owns it while it runs:

* **the lock** (``infra.lock``): a second run into a live directory is refused naming the
  holder, resuming or not;
* **the identity**: a JSON-able dict of what determines the result (``run_identity``); a
  directory is only continued by a run of the same identity, and a run of another one is
  refused in one line naming the settings that differ (``differences``,
  ``refuse_other_settings``);
* **the checkpoint**: data, never a pickle (a checkpoint read from someone else's directory
  must not be able to run code): one JSON file with its format, its identity and the run's
  state, written atomically last in every step, so it is the commit point a resume starts
  from (``RunDirectory``);
* **the status codes** of failed episodes in the files' ``status`` columns (``STATUS_CODES``).

The workers' start-up (ignoring Ctrl-C, dying with the parent, the caller's initializer such
as ``sim.episode.simulation``) is ``infra.parallel``'s.
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from hexagait.infra import logs
from hexagait.infra.lock import OutputLock
from hexagait.infra.parallel import map_batches

#: ``status`` column codes of the files (individuals.csv, trials.csv): an episode's
#: ``Recording.status``, or ``incomplete`` when it scored nothing.
STATUS_CODES = {"ok": 0, "tipped_over": 1, "blew_up": 2, "incomplete": 3}


def run_identity(data: Mapping[str, Any]) -> dict[str, Any]:
    """``data`` as it reads back from JSON (tuples as lists, NumPy numbers as Python's), so
    that an identity computed now compares equal to the one a file holds."""
    return json.loads(logs.to_json(data))


def differences(saved: Any, current: Any, prefix: str = "") -> list[str]:
    """The dotted names of the settings that differ, e.g. ``evolution.sigma``."""
    if isinstance(saved, dict) and isinstance(current, dict):
        out: list[str] = []
        for k in sorted(set(saved) | set(current), key=str):
            # a key read from a damaged file may hold a line break: keep the error one line
            key = str(k) if str(k).isprintable() else repr(str(k))
            name = f"{prefix}.{key}" if prefix else key
            if k not in saved or k not in current:
                out.append(name)
            else:
                out += differences(saved[k], current[k], name)
        return out
    return [] if saved == current else [prefix or "everything"]


def refuse_other_settings(where: Path | str, saved: Any, current: Any) -> None:
    """Raise one ValueError naming what differs when ``saved`` is not ``current``."""
    if saved != current:
        diff = ", ".join(differences(saved, current))
        raise ValueError(
            f"{where} was written with other settings (differing: {diff}); "
            "resume with the same options or choose another `out`"
        )


def refuse_overwrite(out: Path, kind: str) -> None:
    """Raise the one ValueError that says ``out`` holds a ``kind`` run and a resume is needed."""
    article = "an" if kind[:1] in "aeiou" else "a"
    raise ValueError(
        f"{out} already holds {article} {kind} run; pass `resume` to continue it "
        "or choose another `out`"
    )


def first_line(e: BaseException) -> str:
    """An exception's message in one line (its type when it has none)."""
    text = str(e)
    return text.splitlines()[0] if text.strip() else type(e).__name__


def read_checkpoint(
    path: Path,
    fmt: str,
    identity: dict[str, Any],
    what: str,
    comparable: Callable[[dict[str, Any]], Any] | None = None,
) -> dict[str, Any]:
    """A checkpoint's data, its format and identity checked, for a run of ``identity``.

    ``comparable(identity)`` is the part that must match (by default all of it). A checkpoint
    of other settings raises a ValueError naming the settings that differ (checked first, so
    nothing of such a file is built); a missing, truncated or damaged file raises one
    ValueError naming it and ``what`` it should be: a checkpoint is only ever written whole,
    so damage means something else wrote or cut it."""
    path = Path(path)
    try:
        data = json.loads(path.read_bytes())
        if not isinstance(data, dict) or data.get("format") != fmt:
            raise ValueError(f"format is not {fmt}")
        saved = data["identity"]
        if not isinstance(saved, dict):
            raise ValueError("the identity is not an object")
    except FileNotFoundError:
        raise ValueError(f"{path}: no such file") from None
    except KeyError as e:
        raise ValueError(f"{path}: not a readable {what} (no {e})") from None
    except (OSError, ValueError, RecursionError) as e:
        raise ValueError(f"{path}: not a readable {what} ({first_line(e)})") from None
    same = comparable or (lambda d: d)
    refuse_other_settings(path, same(saved), same(identity))
    return data


class RunDirectory:
    """A resumable run's output directory: its lock and its checkpoint.

    ``open(resume)`` takes the lock and returns the checkpoint to continue from (None: start
    afresh); ``save(state)`` writes the checkpoint atomically; ``close()`` releases the lock.
    ``legacy`` names checkpoint files of an older, unsafe format that are refused unread."""

    def __init__(
        self,
        out: Path,
        checkpoint: str,
        fmt: str,
        kind: str,
        identity: dict[str, Any],
        *,
        comparable: Callable[[dict[str, Any]], Any] | None = None,
        legacy: Mapping[str, str] | None = None,
        indent: int | None = 2,
    ) -> None:
        """``kind``: the run in a word ("evolution", "map"); ``comparable``: the part of the
        identity a resume must match; ``legacy``: old checkpoint name -> why it is refused."""
        self.out = Path(out)
        self.checkpoint = self.out / checkpoint
        self.fmt, self.kind, self.identity = fmt, kind, identity
        self.comparable = comparable
        self.legacy = dict(legacy or {})
        self.indent = indent
        self.lock = OutputLock(self.out)
        self.started_fresh = False

    def open(self, resume: bool) -> dict[str, Any] | None:
        """Take the lock; refuse to overwrite an earlier run unless resuming, and return its
        checkpoint (identity checked) when resuming. ``started_fresh`` tells when ``resume``
        found no checkpoint."""
        self.lock.acquire()
        try:
            return self._open(resume)
        except BaseException:
            self.lock.release()
            raise

    def _open(self, resume: bool) -> dict[str, Any] | None:
        for name, why in self.legacy.items():
            if (self.out / name).exists():
                raise ValueError(f"{self.out / name}: {why}")
        exists = self.checkpoint.exists()
        self.started_fresh = resume and not exists
        if not exists:
            return None
        if not resume:
            refuse_overwrite(self.out, self.kind)
        return read_checkpoint(
            self.checkpoint, self.fmt, self.identity, f"{self.kind} checkpoint", self.comparable
        )

    def save(self, state: Mapping[str, Any]) -> None:
        """Write the checkpoint: its format, the identity, then ``state``'s entries."""
        data = {"format": self.fmt, "identity": self.identity, **state}
        logs.write_text(self.checkpoint, logs.to_json(data, self.indent) + "\n")

    def close(self) -> None:
        """Release the directory's lock (also released when the process ends in any way)."""
        self.lock.release()


class ResumableRun:
    """What every resumable run shares: its ``RunDirectory`` (``directory``, set by the
    subclass), ``open``, ``close``, ``holding`` the lock while it runs, and ``run``, the loop of
    steps with a checkpoint after each.

    A subclass loads a checkpoint's data, or starts afresh on None, in ``_load``; says what a
    worker runs on a batch of items (``_worker``), whether it is ``done``, what one step
    evaluates and how it takes the results in (``_step``), how it writes its files and
    checkpoint (``_save``) and its ``summary``; each step appends one entry to ``progress``."""

    directory: RunDirectory
    progress: list[dict[str, Any]]

    @property
    def checkpoint_path(self) -> Path:
        return self.directory.checkpoint

    @property
    def started_fresh(self) -> bool:
        """Whether ``open(resume=True)`` found no checkpoint and started afresh."""
        return self.directory.started_fresh

    def open(self, resume: bool) -> None:
        """Take the directory's lock; refuse to overwrite an earlier run unless resuming, and
        load its checkpoint when resuming (``RunDirectory.open``)."""
        saved = self.directory.open(resume)
        try:
            self._load(saved)
        except BaseException:
            self.directory.close()
            raise

    def _load(self, saved: dict[str, Any] | None) -> None:
        raise NotImplementedError

    def close(self) -> None:
        """Release the directory's lock (the run's end does it too)."""
        self.directory.close()

    @property
    def done(self) -> bool:
        raise NotImplementedError

    def _worker(self) -> Callable[[list[Any]], Sequence[Any]]:
        """The top-level function a worker applies to a batch of items (pickled to it)."""
        raise NotImplementedError

    def _step(self, evaluate: Callable[[list[Any]], list[Any]]) -> None:
        """One step: ask for items, ``evaluate`` them (in the executor's workers), take the
        results in and append the step's entry to ``progress``."""
        raise NotImplementedError

    def _save(self) -> None:
        raise NotImplementedError

    def summary(self) -> dict[str, Any]:
        raise NotImplementedError

    def run(
        self,
        executor: Any,
        batch_size: int | None = None,
        on_batch: Callable[[int], None] | None = None,
        on_step: Callable[[dict[str, Any]], None] | None = None,
    ) -> dict[str, Any]:
        """Step until ``done``, checkpointing after each step; returns the summary. The items
        of a step are evaluated ``batch_size`` to a task (``infra.parallel.map_batches``;
        ``on_batch(k)`` as each batch completes); ``on_step(entry)`` hears each step's
        progress entry. The directory stays locked until it returns (``open`` takes the lock
        first)."""
        worker = self._worker()

        def evaluate(items: list[Any]) -> list[Any]:
            return map_batches(executor, worker, items, batch_size, on_batch)

        with self.holding():
            self._save()  # a resumed run's files come from its checkpoint, whatever was there
            while not self.done:
                self._step(evaluate)
                self._save()
                if on_step is not None:
                    on_step(self.progress[-1])
            return self.summary()

    @contextlib.contextmanager
    def holding(self) -> Iterator[None]:
        """Hold the directory's lock for the ``with`` block (``open`` takes it first), then
        release it."""
        self.directory.lock.acquire()
        try:
            yield
        finally:
            self.directory.close()


def run_resumable(
    run: ResumableRun,
    executor: Any,
    *,
    resume: bool = False,
    batch_size: int | None = None,
    on_batch: Callable[[int], None] | None = None,
    on_step: Callable[[dict[str, Any]], None] | None = None,
    note: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Open ``run`` (with ``resume``: continue its checkpoint) and run it to the end on
    ``executor``; returns its summary. ``note(message)`` hears that ``resume`` found no
    checkpoint and starts afresh; the rest is ``ResumableRun.run``'s."""
    run.open(resume)
    if run.started_fresh and note is not None:
        note(fresh_note([run.directory.out], run.directory.kind))
    return run.run(executor, batch_size, on_batch, on_step)


def fresh_note(dirs: list[Path], what: str) -> str:
    """The one line that says a resume found nothing to resume in ``dirs``."""
    where = ", ".join(str(d) for d in dirs)
    return f"`resume`: no checkpoint in {where}; starting a new {what}"

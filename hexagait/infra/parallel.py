"""Running many independent simulations: on local processes or on a Dask cluster.

Everything goes through a ``concurrent.futures.Executor``:

* ``make_executor("local", workers=N, initializer=f, initargs=a)``: a process pool with the
  *spawn* start method (a PyBullet client cannot be forked or pickled, and every worker must
  hold its own); ``initializer`` runs once per worker, e.g. ``sim.episode.simulation`` with
  ``initargs=(setup,)`` to create its client before the first task (``init_worker``).
* ``make_executor("dask", scheduler="tcp://host:8786")``: a Dask distributed cluster through
  its own ``concurrent.futures`` facade (``Client.get_executor``). The initializer is not
  run there; a task creates what it needs on first use (``episode.simulation`` caches one
  client per process). Start workers with one thread each (Dask's ``nthreads=1``): a
  process's PyBullet client is used by one task at a time (the executor runs each task
  under ``exclusive``), so extra threads add nothing. A ``tls://`` scheduler takes the
  client's certificate files (``tls=Tls(ca_file, cert, key)``, Dask's TLS security): a
  scheduler runs whatever its clients send, so bind it to localhost or a private network,
  or require TLS (docs/scale.md).
* ``make_executor("inline")``: runs every task in the calling process (tests, profiling).

Local workers die with their parent however it ends (``kill -9`` included): each watches its
parent and exits when it goes (``watch_parent``), and a pool left by an exception kills its
workers rather than waiting for their tasks. A Dask cluster's workers belong to whoever
started the cluster; closing the client cancels our tasks there and leaves the workers alone.

``map_batches(executor, fn, items, batch_size)`` splits ``items`` into consecutive batches,
runs ``fn(batch)`` (a picklable top-level callable, e.g. a ``functools.partial`` of one,
that returns one result per item) as one task per batch, and returns the results in the
order of ``items`` whatever the order of completion. Batching keeps the per-task messaging
small against the work; the order-preserving merge makes the results independent of the
number of workers.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import multiprocessing
import multiprocessing.connection
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, Literal, TypeVar

T = TypeVar("T")
R = TypeVar("R")

KINDS = ("local", "dask", "inline")

#: Held while a task uses this process's simulation: Dask may run tasks in threads. The
#: executor takes it (``DaskExecutor.submit``); tasks never do.
exclusive = threading.Lock()


def exclusively(fn: Callable[..., R], /, *args: Any, **kwargs: Any) -> R:
    """``fn(*args, **kwargs)`` holding ``exclusive`` (top level, so it pickles)."""
    with exclusive:
        return fn(*args, **kwargs)


def default_workers() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


class InlineExecutor(cf.Executor):
    """Runs each task at submission, in the calling process."""

    workers = 1

    def submit(self, fn: Callable[..., R], /, *args: Any, **kwargs: Any) -> cf.Future[R]:
        future: cf.Future[R] = cf.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as e:  # delivered through the future, as a pool would
            future.set_exception(e)
        return future


#: Exit status of a worker whose parent has gone.
ORPHAN_EXIT = 70


def _exit_when_parent_ends(parent_pid: int) -> None:
    """Block until the parent process ends, then end this process at once."""
    parent = multiprocessing.parent_process()
    if parent is not None and parent.sentinel is not None:
        # a pipe (POSIX) or process handle (Windows) that becomes ready when the parent ends
        with contextlib.suppress(OSError, ValueError):
            multiprocessing.connection.wait([parent.sentinel])
            os._exit(ORPHAN_EXIT)
    while os.getppid() == parent_pid:  # no sentinel: re-parenting shows the parent's death
        time.sleep(0.5)
    os._exit(ORPHAN_EXIT)


def watch_parent(parent_pid: int) -> None:
    """Make this worker end when its parent does, however the parent ends.

    A daemon thread waits on the parent's sentinel and calls ``os._exit``: a killed parent
    runs no cleanup, and an orphaned worker would otherwise finish its batch and idle for
    minutes. PR_SET_PDEATHSIG is not used: it fires when the parent *thread* that spawned
    the worker ends, and a pool spawns workers from whichever thread submits.
    """
    if os.getppid() != parent_pid:  # the parent ended before this worker started
        os._exit(ORPHAN_EXIT)
    threading.Thread(
        target=_exit_when_parent_ends, args=(parent_pid,), name="watch-parent", daemon=True
    ).start()


def init_worker(parent_pid: int, initializer: Callable[..., Any] | None, initargs: tuple) -> None:
    """The start-up of every local worker (top level: the spawn pool pickles it): watch the
    parent, leave Ctrl-C to it, then run the caller's ``initializer(*initargs)``.

    The parent cancels the pending tasks and reports an interrupt once; a worker that took
    SIGINT too would print its own traceback."""
    watch_parent(parent_pid)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if initializer is not None:
        initializer(*initargs)


class LocalExecutor(cf.ProcessPoolExecutor):
    """A spawn-context process pool that knows its size and whose workers die with it."""

    def __init__(
        self,
        workers: int,
        initializer: Callable[..., Any] | None = None,
        initargs: tuple = (),
    ) -> None:
        super().__init__(
            max_workers=workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=init_worker,
            initargs=(os.getpid(), initializer, initargs),
        )
        self.workers = workers

    def worker_pids(self) -> list[int]:
        """The worker processes alive now."""
        procs = getattr(self, "_processes", None) or {}
        return [p.pid for p in list(procs.values()) if p.is_alive()]

    def terminate(self) -> None:
        """Cancel pending tasks and kill the workers without waiting for running ones: on an
        error or an interrupt their batches are thrown away anyway."""
        procs = list((getattr(self, "_processes", None) or {}).values())
        self.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            with contextlib.suppress(OSError, ValueError, AttributeError):
                p.kill()
        for p in procs:
            with contextlib.suppress(OSError, ValueError, AttributeError, AssertionError):
                p.join(5)

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> Literal[False]:
        if exc_type is None:
            self.shutdown(wait=True)
        else:
            self.terminate()
        return False


@dataclass(frozen=True)
class Tls:
    """The certificate files of a ``tls://`` scheduler's client (Dask's TLS security): the
    certificate authority that signed the cluster's certificates, this client's certificate
    and its private key (None: the key is in the certificate file)."""

    ca_file: str
    cert: str
    key: str | None = None

    def security(self) -> Any:
        """The ``distributed.security.Security`` of a client that accepts only TLS."""
        from distributed.security import Security

        return Security(
            tls_ca_file=self.ca_file,
            tls_client_cert=self.cert,
            tls_client_key=self.key,
            require_encryption=True,
        )


def _check_tls(scheduler: str, tls: Tls | None) -> None:
    if scheduler.startswith("tls://") and tls is None:
        raise ValueError("scheduler: a tls:// address needs `tls_ca_file` and `tls_cert`")
    if tls is not None and not scheduler.startswith("tls://"):
        raise ValueError(
            f"`tls_ca_file`, `tls_cert` and `tls_key` go with a tls:// scheduler, got {scheduler}"
        )


class DaskExecutor(cf.Executor):
    """``distributed.Client(...).get_executor()`` that also closes its client."""

    def __init__(self, scheduler: str, timeout: float = 10.0, tls: Tls | None = None) -> None:
        try:
            from distributed import Client
        except ImportError:
            raise ValueError(
                "kind: dask needs the optional extra: pip install 'hexagait[dask]'"
            ) from None
        _check_tls(scheduler, tls)
        security = None if tls is None else tls.security()
        try:
            self.client = Client(scheduler, timeout=timeout, security=security)
        except (OSError, TimeoutError, ValueError) as e:
            msg = str(e).splitlines()[0] if str(e) else type(e).__name__
            raise ValueError(f"cannot reach the Dask scheduler at {scheduler}: {msg}") from None
        # pure=False: never merge two submissions into one task by hashing their arguments
        self._inner = self.client.get_executor(pure=False)

    @property
    def workers(self) -> int:
        """Worker threads on the cluster now (at least 1; workers may come and go)."""
        return max(1, sum(self.client.nthreads().values()))

    def submit(self, fn: Callable[..., R], /, *args: Any, **kwargs: Any) -> cf.Future[R]:
        return self._inner.submit(exclusively, fn, *args, **kwargs)

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._inner.shutdown(wait=wait and not cancel_futures)
        self.client.close()

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> Literal[False]:
        # on an error or interrupt cancel our tasks rather than wait for them; the cluster's
        # workers are not ours to stop
        self.shutdown(wait=exc_type is None, cancel_futures=exc_type is not None)
        return False


def make_executor(
    kind: str = "local",
    workers: int | None = None,
    scheduler: str | None = None,
    initializer: Callable[..., Any] | None = None,
    initargs: tuple = (),
    tls: Tls | None = None,
) -> cf.Executor:
    """An executor of the given kind; see the module docstring. ``tls``: the certificate
    files of a ``tls://`` scheduler. Raises ValueError on bad input (a message for the
    user)."""
    if kind not in KINDS:
        raise ValueError(f"kind: must be one of {', '.join(KINDS)}, got {kind!r}")
    if kind == "dask":
        if not scheduler:
            raise ValueError("kind: dask needs a `scheduler` ADDRESS (e.g. tcp://host:8786)")
        if workers is not None:
            raise ValueError("workers: go with `kind` local; a Dask cluster has its own")
        return DaskExecutor(scheduler, tls=tls)
    if scheduler:
        raise ValueError("scheduler: goes with `kind` dask")
    if tls is not None:
        raise ValueError(
            "`tls_ca_file`, `tls_cert` and `tls_key` go with `kind` dask and a tls:// scheduler"
        )
    if kind == "inline":
        if initializer is not None:
            initializer(*initargs)
        return InlineExecutor()
    workers = default_workers() if workers is None else workers
    if not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers: must be at least 1, got {workers}")
    return LocalExecutor(workers, initializer, initargs)


def capacity(executor: cf.Executor) -> int:
    """How many tasks the executor runs at once (1 when it does not say)."""
    return int(getattr(executor, "workers", 1))


def auto_batch_count(n_items: int, workers: int, per_worker: int = 4) -> int:
    """About ``per_worker`` batches per worker: few enough messages, and small enough that
    the last batches do not leave workers idle for long."""
    return max(1, min(n_items, max(1, workers) * per_worker))


def batches(items: Sequence[T], batch_size: int) -> Iterator[list[T]]:
    """Consecutive batches of ``batch_size`` items (the last one may be shorter)."""
    if batch_size < 1:
        raise ValueError(f"batch_size: must be at least 1, got {batch_size}")
    for start in range(0, len(items), batch_size):
        yield list(items[start : start + batch_size])


def even_batches(items: Sequence[T], count: int) -> Iterator[list[T]]:
    """``count`` consecutive batches whose sizes differ by at most one: with equal work per
    item, fixed-size batches would leave one worker a whole batch behind (13 items in
    batches of 2 on 2 workers: 8 against 5)."""
    count = max(1, min(count, len(items)))
    q, r = divmod(len(items), count)
    start = 0
    for i in range(count if items else 0):
        stop = start + q + (1 if i < r else 0)
        yield list(items[start:stop])
        start = stop


def run_each(
    executor: cf.Executor,
    fn: Callable[[T], R],
    items: Sequence[T],
    on_done: Callable[[T, R], None],
) -> None:
    """``fn(item)`` for every item, one task each; ``on_done(item, result)`` is called in the
    calling thread as each task completes, in the order they complete. The first task (or
    ``on_done``) that raises cancels the rest and its exception propagates."""
    futures = {executor.submit(fn, item): item for item in items}
    try:
        for future in cf.as_completed(futures):
            on_done(futures[future], future.result())
    except BaseException:
        for future in futures:
            future.cancel()
        raise


def map_batches(
    executor: cf.Executor,
    fn: Callable[[list[T]], Sequence[R]],
    items: Sequence[T],
    batch_size: int | None = None,
    on_batch: Callable[[int], None] | None = None,
) -> list[R]:
    """``[r for batch in batches(items) for r in fn(batch)]``, one task per batch.

    Without ``batch_size`` the items are split evenly into about four batches per worker of
    the executor (``auto_batch_count``). ``on_batch(k)`` is called in the calling thread as
    each batch of k items completes. The first task that raises cancels the rest and its
    exception propagates.
    """
    if batch_size is None:
        chunks = list(even_batches(items, auto_batch_count(len(items), capacity(executor))))
    else:
        chunks = list(batches(items, batch_size))
    index = {id(chunk): i for i, chunk in enumerate(chunks)}
    results: list[Sequence[R] | None] = [None] * len(chunks)

    def done(chunk: list[T], out: Sequence[R]) -> None:
        if len(out) != len(chunk):
            raise RuntimeError(f"task returned {len(out)} results for a batch of {len(chunk)}")
        results[index[id(chunk)]] = out
        if on_batch is not None:
            on_batch(len(out))

    run_each(executor, fn, chunks, done)
    return [r for chunk in results for r in chunk]  # type: ignore[union-attr]

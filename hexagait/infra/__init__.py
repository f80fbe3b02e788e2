"""Infrastructure every layer may use: atomic files, locks on output directories, executors."""

from __future__ import annotations

from typing import TYPE_CHECKING

from hexagait.infra.faces import lazy_names

if TYPE_CHECKING:
    from hexagait.infra.lock import LockedError, OutputLock, locked
    from hexagait.infra.logs import (
        OutputError,
        atomic_open,
        ensure_dir,
        read_columns,
        read_header,
        read_sidecar,
        write_columns,
        write_json,
        write_sidecar,
        write_text,
    )
    from hexagait.infra.parallel import (
        InlineExecutor,
        Tls,
        capacity,
        make_executor,
        map_batches,
        run_each,
    )
    from hexagait.infra.params import Param, check_ranges, described, is_integer, param
    from hexagait.infra.resume import (
        STATUS_CODES,
        ResumableRun,
        RunDirectory,
        first_line,
        fresh_note,
        read_checkpoint,
        refuse_other_settings,
        refuse_overwrite,
        run_identity,
        run_resumable,
    )
    from hexagait.infra.times import measure, read_times, update_readme, write_times

#: Each public name and the module that owns it; a name loads on first use (PEP 562).
_OWNERS = {
    "InlineExecutor": "hexagait.infra.parallel",
    "LockedError": "hexagait.infra.lock",
    "OutputError": "hexagait.infra.logs",
    "OutputLock": "hexagait.infra.lock",
    "Param": "hexagait.infra.params",
    "ResumableRun": "hexagait.infra.resume",
    "RunDirectory": "hexagait.infra.resume",
    "STATUS_CODES": "hexagait.infra.resume",
    "Tls": "hexagait.infra.parallel",
    "atomic_open": "hexagait.infra.logs",
    "capacity": "hexagait.infra.parallel",
    "check_ranges": "hexagait.infra.params",
    "described": "hexagait.infra.params",
    "ensure_dir": "hexagait.infra.logs",
    "first_line": "hexagait.infra.resume",
    "fresh_note": "hexagait.infra.resume",
    "is_integer": "hexagait.infra.params",
    "locked": "hexagait.infra.lock",
    "make_executor": "hexagait.infra.parallel",
    "map_batches": "hexagait.infra.parallel",
    "run_each": "hexagait.infra.parallel",
    "measure": "hexagait.infra.times",
    "param": "hexagait.infra.params",
    "read_checkpoint": "hexagait.infra.resume",
    "read_columns": "hexagait.infra.logs",
    "read_header": "hexagait.infra.logs",
    "read_sidecar": "hexagait.infra.logs",
    "read_times": "hexagait.infra.times",
    "refuse_other_settings": "hexagait.infra.resume",
    "refuse_overwrite": "hexagait.infra.resume",
    "run_identity": "hexagait.infra.resume",
    "run_resumable": "hexagait.infra.resume",
    "update_readme": "hexagait.infra.times",
    "write_columns": "hexagait.infra.logs",
    "write_json": "hexagait.infra.logs",
    "write_sidecar": "hexagait.infra.logs",
    "write_text": "hexagait.infra.logs",
    "write_times": "hexagait.infra.times",
}

__all__ = [
    "InlineExecutor",
    "LockedError",
    "OutputError",
    "OutputLock",
    "Param",
    "ResumableRun",
    "RunDirectory",
    "STATUS_CODES",
    "Tls",
    "atomic_open",
    "capacity",
    "check_ranges",
    "described",
    "ensure_dir",
    "first_line",
    "fresh_note",
    "is_integer",
    "lazy_names",
    "locked",
    "make_executor",
    "map_batches",
    "run_each",
    "measure",
    "param",
    "read_checkpoint",
    "read_columns",
    "read_header",
    "read_sidecar",
    "read_times",
    "refuse_other_settings",
    "refuse_overwrite",
    "run_identity",
    "run_resumable",
    "update_readme",
    "write_columns",
    "write_json",
    "write_sidecar",
    "write_text",
    "write_times",
]

__getattr__ = lazy_names(__name__, _OWNERS)

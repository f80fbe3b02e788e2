"""Infrastructure every layer may use: atomic files, locks on output directories, executors."""

from hexagait.infra.lock import LockedError, OutputLock, locked
from hexagait.infra.logs import (
    OutputError,
    read_columns,
    read_sidecar,
    write_columns,
    write_json,
    write_sidecar,
)
from hexagait.infra.parallel import make_executor, map_batches

__all__ = [
    "LockedError",
    "OutputError",
    "OutputLock",
    "locked",
    "make_executor",
    "map_batches",
    "read_columns",
    "read_sidecar",
    "write_columns",
    "write_json",
    "write_sidecar",
]

"""The study: its configuration, its tasks, its runner and the one owner of its files.

The names load on first use (PEP 562): importing ``hexagait.study.config`` for its
parameters (the command line does, to build its options) does not import the runner and
the statistics behind it.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from hexagait.study.config import StudyConfig, run_seed
    from hexagait.study.files import (
        RESULT_COLUMNS,
        LoadedStudy,
        NoData,
        Run,
        load_study,
        read_record,
        read_results,
        write_results,
    )
    from hexagait.study.methods import METHODS, MethodEntry, MethodResult
    from hexagait.study.runner import StudyRun, run_study

#: Each public name and the module that owns it.
_OWNERS = {
    "METHODS": "methods",
    "MethodEntry": "methods",
    "MethodResult": "methods",
    "StudyConfig": "config",
    "run_seed": "config",
    "RESULT_COLUMNS": "files",
    "LoadedStudy": "files",
    "NoData": "files",
    "Run": "files",
    "load_study": "files",
    "read_record": "files",
    "read_results": "files",
    "write_results": "files",
    "StudyRun": "runner",
    "run_study": "runner",
}

__all__ = [
    "METHODS",
    "RESULT_COLUMNS",
    "LoadedStudy",
    "MethodEntry",
    "MethodResult",
    "NoData",
    "Run",
    "StudyConfig",
    "StudyRun",
    "load_study",
    "read_record",
    "read_results",
    "run_seed",
    "run_study",
    "write_results",
]


def __getattr__(name: str) -> Any:
    if name in _OWNERS:
        return getattr(import_module(f"hexagait.study.{_OWNERS[name]}"), name)
    raise AttributeError(f"module 'hexagait.study' has no attribute {name!r}")

"""The study: its configuration, its tasks, its runner and the one owner of its files."""

from hexagait.study.config import METHODS, StudyConfig, run_seed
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
from hexagait.study.runner import StudyRun, run_study

__all__ = [
    "METHODS",
    "RESULT_COLUMNS",
    "LoadedStudy",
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

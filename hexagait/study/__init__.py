"""The study: its configuration, its tasks, its runner and the one owner of its files.

The names load on first use (PEP 562): importing ``hexagait.study.config`` for its
parameters (the command line does, to build its options) does not import the runner and
the statistics behind it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from hexagait.infra import lazy_names

if TYPE_CHECKING:
    from hexagait.study.budgets import BUDGETS, budget_pairs, budget_table, hybrid
    from hexagait.study.config import DAMAGE_EVOLUTION, MAP_METHODS, StudyConfig, run_seed
    from hexagait.study.diagnosis import (
        TABLES_FORMAT,
        DiagnosisStudyConfig,
        markdown,
        run_diagnosis_study,
        tables,
    )
    from hexagait.study.evidence import (
        PairTest,
        iqm_interval,
        median_interval,
        score_rows,
        study_pairs,
    )
    from hexagait.study.files import (
        REPLICATE_BESTS,
        RESULT_COLUMNS,
        LoadedStudy,
        NoData,
        Run,
        is_results_header,
        load_study,
        read_record,
        read_results,
        write_results,
    )
    from hexagait.study.findings import (
        findings_table,
        holding,
        medians_table,
        policy_table,
        settle_table,
        study_findings,
    )
    from hexagait.study.ite_report import (
        as_data,
        cells_markdown,
        evolution_median,
        gap_markdown,
        gap_tests,
        ite_cells,
    )
    from hexagait.study.methods import (
        ADAPTATION,
        BEST_PER_GENERATION,
        GAITS,
        METHODS,
        PAIR_MAPS,
        TRIALS,
        UPPER_BOUND,
        MethodEntry,
        MethodResult,
        by_role,
        drawn_in,
        names,
        table_order,
    )
    from hexagait.study.runner import StudyRun, run_study
    from hexagait.study.tasks import Task, run_task

#: Each public name and the module that owns it; a name loads on first use (PEP 562).
_OWNERS = {
    "ADAPTATION": "hexagait.study.methods",
    "BEST_PER_GENERATION": "hexagait.study.methods",
    "BUDGETS": "hexagait.study.budgets",
    "DAMAGE_EVOLUTION": "hexagait.study.config",
    "DiagnosisStudyConfig": "hexagait.study.diagnosis",
    "GAITS": "hexagait.study.methods",
    "LoadedStudy": "hexagait.study.files",
    "MAP_METHODS": "hexagait.study.config",
    "METHODS": "hexagait.study.methods",
    "MethodEntry": "hexagait.study.methods",
    "MethodResult": "hexagait.study.methods",
    "NoData": "hexagait.study.files",
    "PAIR_MAPS": "hexagait.study.methods",
    "PairTest": "hexagait.study.evidence",
    "REPLICATE_BESTS": "hexagait.study.files",
    "RESULT_COLUMNS": "hexagait.study.files",
    "Run": "hexagait.study.files",
    "StudyConfig": "hexagait.study.config",
    "StudyRun": "hexagait.study.runner",
    "TABLES_FORMAT": "hexagait.study.diagnosis",
    "TRIALS": "hexagait.study.methods",
    "Task": "hexagait.study.tasks",
    "UPPER_BOUND": "hexagait.study.methods",
    "as_data": "hexagait.study.ite_report",
    "budget_pairs": "hexagait.study.budgets",
    "budget_table": "hexagait.study.budgets",
    "by_role": "hexagait.study.methods",
    "cells_markdown": "hexagait.study.ite_report",
    "drawn_in": "hexagait.study.methods",
    "evolution_median": "hexagait.study.ite_report",
    "findings_table": "hexagait.study.findings",
    "gap_markdown": "hexagait.study.ite_report",
    "gap_tests": "hexagait.study.ite_report",
    "holding": "hexagait.study.findings",
    "hybrid": "hexagait.study.budgets",
    "iqm_interval": "hexagait.study.evidence",
    "is_results_header": "hexagait.study.files",
    "ite_cells": "hexagait.study.ite_report",
    "load_study": "hexagait.study.files",
    "markdown": "hexagait.study.diagnosis",
    "median_interval": "hexagait.study.evidence",
    "medians_table": "hexagait.study.findings",
    "names": "hexagait.study.methods",
    "policy_table": "hexagait.study.findings",
    "read_record": "hexagait.study.files",
    "read_results": "hexagait.study.files",
    "run_diagnosis_study": "hexagait.study.diagnosis",
    "run_seed": "hexagait.study.config",
    "run_study": "hexagait.study.runner",
    "run_task": "hexagait.study.tasks",
    "score_rows": "hexagait.study.evidence",
    "settle_table": "hexagait.study.findings",
    "study_findings": "hexagait.study.findings",
    "study_pairs": "hexagait.study.evidence",
    "table_order": "hexagait.study.methods",
    "tables": "hexagait.study.diagnosis",
    "write_results": "hexagait.study.files",
}

__all__ = [
    "ADAPTATION",
    "BEST_PER_GENERATION",
    "BUDGETS",
    "DAMAGE_EVOLUTION",
    "DiagnosisStudyConfig",
    "GAITS",
    "LoadedStudy",
    "MAP_METHODS",
    "METHODS",
    "MethodEntry",
    "MethodResult",
    "NoData",
    "PAIR_MAPS",
    "PairTest",
    "REPLICATE_BESTS",
    "RESULT_COLUMNS",
    "Run",
    "StudyConfig",
    "StudyRun",
    "TABLES_FORMAT",
    "TRIALS",
    "Task",
    "UPPER_BOUND",
    "as_data",
    "budget_pairs",
    "budget_table",
    "by_role",
    "cells_markdown",
    "drawn_in",
    "evolution_median",
    "findings_table",
    "gap_markdown",
    "gap_tests",
    "holding",
    "hybrid",
    "iqm_interval",
    "is_results_header",
    "ite_cells",
    "load_study",
    "markdown",
    "median_interval",
    "medians_table",
    "names",
    "policy_table",
    "read_record",
    "read_results",
    "run_diagnosis_study",
    "run_seed",
    "run_study",
    "run_task",
    "score_rows",
    "settle_table",
    "study_findings",
    "study_pairs",
    "table_order",
    "tables",
    "write_results",
]

__getattr__ = lazy_names(__name__, _OWNERS)

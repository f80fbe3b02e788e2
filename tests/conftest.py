"""Shared fixtures. Simulations are cached per test session: one PyBullet client per process."""

from __future__ import annotations

import functools

import pytest

from hexagait.episode import Setup
from hexagait.rhythm import REFERENCE_GAITS
from hexagait.scoring import score_rhythm


@pytest.fixture(scope="session")
def setup() -> Setup:
    return Setup()


@functools.cache
def _scored(gait: str, amputated: tuple[int, ...] = ()):
    return score_rhythm(REFERENCE_GAITS[gait], amputated, 5, Setup())


@pytest.fixture(scope="session")
def scored():
    """scored(gait, amputated=()) -> RunResult, computed once per session."""
    return _scored

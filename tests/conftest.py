"""Shared fixtures. Simulations are cached per test session: one PyBullet client per process."""

from __future__ import annotations

import functools

import pytest

from hexagait.methods.scoring import score_rhythm
from hexagait.model.rhythm import REFERENCE_GAITS
from hexagait.sim.episode import Setup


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

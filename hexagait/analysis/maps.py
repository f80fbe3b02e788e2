"""Reward over pairs of swing starts (Figs. 11-16), from plain arrays: which rhythms count,
and their kernel-smoothed mean on the torus of two phases."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from hexagait.model import N_LEGS, P, aligned

#: Measured pair maps: a grid of MAP_CELLS x MAP_CELLS over [0, P)^2 and a Gaussian kernel of
#: MAP_BANDWIDTH radians; cells with no sample within MAP_SUPPORT bandwidths stay blank.
MAP_CELLS = 72
MAP_BANDWIDTH = P / 24
MAP_SUPPORT = 3.0


def measured_samples(
    legs: tuple[int, ...],
    individuals: Mapping[str, np.ndarray] | None,
    run_phases: np.ndarray,
    run_rewards: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Every scored rhythm of a scenario: (phases (n, 6) aligned, r_GP (n,)).

    ``individuals`` are an evolution's simulated individuals (columns generation, phi0..5,
    r_gp, elite, failed): elite copies count once, failed ones have no reward; their phases
    are aligned to the scenario's reference leg here. ``run_phases`` (m, 6, already aligned)
    and ``run_rewards`` (m,) are the scored runs (the caller leaves out the evolution's runs
    when its individuals are given: they are its individuals walked again).
    """
    phases, rewards = [], []
    if individuals is not None:
        ind = individuals
        keep = (ind["elite"] == 0) & np.isfinite(ind["r_gp"]) & (ind["failed"] == 0)
        raw = np.stack([ind[f"phi{leg}"][keep] for leg in range(N_LEGS)], axis=1)
        phases.append(aligned(raw, legs))
        rewards.append(ind["r_gp"][keep])
    run_phases = np.asarray(run_phases, float).reshape(-1, N_LEGS)
    if len(run_phases):
        phases.append(run_phases)
        rewards.append(np.asarray(run_rewards, float))
    if not phases:
        return np.zeros((0, N_LEGS)), np.zeros(0)
    return np.concatenate(phases), np.concatenate(rewards)


def pair_points(phases: np.ndarray, a: int, b: int) -> tuple[np.ndarray, np.ndarray]:
    """The swing starts of legs a and b (in [0, P)) of the rows (n, 6) where both are finite."""
    phases = np.asarray(phases, float).reshape(-1, N_LEGS)
    x, y = np.mod(phases[:, a], P), np.mod(phases[:, b], P)
    keep = np.isfinite(x) & np.isfinite(y)
    return x[keep], y[keep]


def smoothed_map(
    phi_i: np.ndarray,
    phi_k: np.ndarray,
    values: np.ndarray,
    cells: int = MAP_CELLS,
    bandwidth: float = MAP_BANDWIDTH,
    support: float = MAP_SUPPORT,
) -> tuple[np.ndarray, np.ndarray]:
    """Kernel-weighted mean of scattered values on the torus [0, P)^2.

    A Nadaraya-Watson estimate with a periodic Gaussian kernel: the samples are binned into
    ``cells`` x ``cells`` cells (sums and counts), both are convolved with the kernel by FFT
    (so the map wraps around at 2π as phases do), and their ratio is the map. Cells with no
    sample within ``support`` bandwidths are nan. Returns (cell centres, map[k, i]).
    """
    cell = P / cells
    centres = (np.arange(cells) + 0.5) * cell
    ok = np.isfinite(phi_i) & np.isfinite(phi_k) & np.isfinite(values)
    ii = np.floor(np.mod(phi_i[ok], P) / cell).astype(int) % cells
    kk = np.floor(np.mod(phi_k[ok], P) / cell).astype(int) % cells
    sums = np.zeros((cells, cells))
    counts = np.zeros((cells, cells))
    np.add.at(sums, (kk, ii), values[ok])
    np.add.at(counts, (kk, ii), 1.0)
    offsets = (np.arange(cells) - cells * (np.arange(cells) > cells // 2)) * cell
    g = np.exp(-0.5 * (offsets / bandwidth) ** 2)
    kernel = np.fft.rfft2(np.outer(g, g))
    shape = (cells, cells)
    weight = np.fft.irfft2(np.fft.rfft2(counts) * kernel, s=shape)
    total = np.fft.irfft2(np.fft.rfft2(sums) * kernel, s=shape)
    # one sample exactly `support` bandwidths away weighs exp(-support^2 / 2)
    covered = weight > math.exp(-0.5 * support**2)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(covered, total / np.where(covered, weight, 1.0), np.nan)
    return centres, out

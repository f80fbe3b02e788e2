"""A diagnoser's accuracy on arrays: confusion matrices and balanced accuracy with seeded
95 % percentile-bootstrap intervals (cases resampled with replacement)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hexagait.analysis.evidence import Interval

BOOTSTRAP = 2000


def confusion(
    truth: Sequence[str], predicted: Sequence[str], labels: Sequence[str] | None = None
) -> tuple[list[str], list[str], np.ndarray]:
    """(row labels, column labels, counts): rows the true labels, columns the predicted."""
    rows = list(labels) if labels is not None else sorted(set(truth))
    cols = rows + sorted(set(predicted) - set(rows))
    m = np.zeros((len(rows), len(cols)), int)
    for t, p in zip(truth, predicted, strict=True):
        if t in rows:
            m[rows.index(t), cols.index(p)] += 1
    return rows, cols, m


def balanced_accuracy(truth: Sequence[str], predicted: Sequence[str]) -> float:
    """The mean over the true classes of each class's recall (nan without cases)."""
    t = np.asarray(truth)
    p = np.asarray(predicted)
    classes = sorted(set(truth))
    if not classes:
        return float("nan")
    return float(np.mean([(p[t == c] == c).mean() for c in classes]))


def balanced_accuracy_ci(
    truth: Sequence[str], predicted: Sequence[str], rng: np.random.Generator
) -> Interval:
    """Balanced accuracy with its 95 % percentile-bootstrap interval over the cases."""
    t = np.asarray(truth)
    p = np.asarray(predicted)
    value = balanced_accuracy(list(t), list(p))
    if len(t) < 2:
        return Interval(value, value, value)
    draws = rng.integers(len(t), size=(BOOTSTRAP, len(t)))
    stats = [balanced_accuracy(list(t[i]), list(p[i])) for i in draws]
    low, high = np.percentile(stats, [2.5, 97.5])
    return Interval(value, float(low), float(high))


def rate_ci(hits: Sequence[bool], rng: np.random.Generator) -> Interval:
    """A rate (the mean of 0/1 outcomes) with its 95 % percentile-bootstrap interval."""
    x = np.asarray(hits, dtype=float)
    if len(x) == 0:
        return Interval(float("nan"), float("nan"), float("nan"))
    draws = x[rng.integers(len(x), size=(BOOTSTRAP, len(x)))].mean(axis=1)
    low, high = np.percentile(draws, [2.5, 97.5])
    return Interval(float(x.mean()), float(low), float(high))

"""NumPy over arrays, no files and no drawing: statistics, pair maps, paths, expected rewards."""

from hexagait.analysis.stats import correlation, generation_stats, normal_pdf, statistics

__all__ = ["correlation", "generation_stats", "normal_pdf", "statistics"]

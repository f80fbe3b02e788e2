"""hexagait: gait-rhythm adaptation of a hexapod robot after leg amputation."""

__version__ = "0.1.0"

"""The ``hexagait`` command line: a thin layer over the library.

Every command validates its input, calls library functions, prints a short report (or
exactly one JSON object with ``--json``) and writes its files atomically. Bad input ends with
one line on stderr and exit status 2; a failed run (robot tipped over, simulation blew up) is
reported in the summary and exits with status 3.

``base`` holds the group and the shared options, ``long`` the one driver of the long
commands (executor, progress bar, interrupt, lock, report); each other module adds its
commands to the group.
"""

from hexagait.cli import (
    adapt,  # noqa: F401
    benchmark,  # noqa: F401
    diagnose,  # noqa: F401
    evolve,  # noqa: F401
    experiment,  # noqa: F401
    fidelity,  # noqa: F401
    findings,  # noqa: F401
    foundation,  # noqa: F401
    ite,  # noqa: F401
    miguel,  # noqa: F401
    plot,  # noqa: F401
    render,  # noqa: F401
    times,  # noqa: F401
)
from hexagait.cli.base import main

__all__ = ["main"]

"""Run logs: the per-iteration CSV, the JSON sidecars (one writer, ``write_sidecar``), and
atomic file writing.

Every file is written to a temporary name in its final directory and renamed into place, so
a crash or a bad input never leaves a half-written file behind. Floats are written with 17
significant digits, so a CSV read back gives the very same numbers.
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import re
import tempfile
from collections.abc import Iterator, Mapping
from importlib import metadata
from pathlib import Path
from typing import IO, Any

import numpy as np


def _current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _current_umask()


class OutputError(OSError):
    """An output location that cannot be written."""


def package_version() -> str:
    try:
        return metadata.version("hexagait")
    except metadata.PackageNotFoundError:  # running from a source tree
        from hexagait import __version__

        return __version__


def ensure_dir(path: Path) -> Path:
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"cannot create output directory {path}: {e.strerror or e}") from None
    if not os.access(path, os.W_OK):
        raise OutputError(f"output directory {path} is not writable")
    return path


@contextlib.contextmanager
def atomic_open(path: Path, mode: str = "w") -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path``; rename it over ``path`` only on success."""
    path = Path(path)
    ensure_dir(path.parent)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600 files; give the usual permissions
    except OSError as e:
        raise OutputError(f"cannot write {path}: {e.strerror or e}") from None
    try:
        with os.fdopen(fd, mode, newline="" if "b" not in mode else None) as f:
            yield f
        os.replace(tmp, path)
    except BaseException as e:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(e, OSError) and not isinstance(e, OutputError):
            # a full disk, a read-only remount, a directory in the way: one line naming it
            raise OutputError(f"cannot write {path}: {e.strerror or e}") from None
        raise


def write_text(path: Path, text: str) -> Path:
    with atomic_open(path) as f:
        f.write(text)
    return Path(path)


def _json_default(o: Any) -> Any:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def to_json(data: Mapping[str, Any], indent: int | None = 2) -> str:
    return json.dumps(data, indent=indent, default=_json_default, allow_nan=False)


def write_json(path: Path, data: Mapping[str, Any]) -> Path:
    return write_text(path, to_json(data) + "\n")


#: A sidecar's ``format``: ``hexagait-<kind>/<version>``, e.g. ``hexagait-log/1``.
SIDECAR_FORMAT = re.compile(r"hexagait-[a-z][a-z-]*/[1-9][0-9]*")


def write_sidecar(path: Path, fmt: str, **sections: Any) -> Path:
    """**The** writer of every JSON sidecar: ``{"format": fmt, **sections}``, ``format`` the
    first key and the sections in the order given (each caller passes them in a fixed order),
    indented as ``write_json`` writes, so that a sidecar of a format and one written before
    sidecars carried it differ by exactly the ``format`` line."""
    if not SIDECAR_FORMAT.fullmatch(fmt):
        raise ValueError(f"sidecar format {fmt!r} is not of the form hexagait-<kind>/<n>")
    if "format" in sections:
        raise ValueError("a sidecar's `format` is its own argument, not a section")
    return write_json(path, {"format": fmt, **sections})


def read_sidecar(path: Path, fmt: str, what: str = "sidecar") -> dict[str, Any]:
    """A sidecar written by ``write_sidecar`` with ``fmt``, or one written before sidecars
    carried their format (no ``format`` key: read as it is, so that older run directories
    still resume and report); a sidecar of another format, or not a JSON object, raises one
    ValueError naming the file."""
    data = read_json(path, what)
    if not isinstance(data, dict):
        raise ValueError(f"{path}: not a readable {what} (not a JSON object)")
    found = data.get("format", fmt)
    if found != fmt:
        raise ValueError(f"{path}: not a readable {what} (format {found!r}, expected {fmt})")
    return data


def read_json(path: Path, what: str = "JSON file") -> Any:
    """A JSON file; a missing, truncated or damaged one raises one ValueError naming it."""
    path = Path(path)
    try:
        return json.loads(path.read_bytes())
    except FileNotFoundError:
        raise ValueError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise ValueError(f"{path}: is a directory, not a {what}") from None
    except (OSError, ValueError, RecursionError) as e:  # UnicodeDecodeError is a ValueError
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise ValueError(f"{path}: not a readable {what} ({msg})") from None


def write_columns(path: Path, columns: Mapping[str, np.ndarray], fmt: str = "%.17g") -> Path:
    """Write equal-length 1-D columns as CSV with a header.

    The default format gives an exact float round trip; plotting-only files may pass a shorter
    one."""
    names = list(columns)
    arrays = [np.asarray(columns[n]) for n in names]
    n = {len(a) for a in arrays}
    if len(n) > 1:
        raise ValueError(f"columns differ in length: {sorted(n)}")
    with atomic_open(path) as f:
        f.write(",".join(names) + "\n")
        if arrays and len(arrays[0]):
            table = np.column_stack([a.astype(float) for a in arrays])
            np.savetxt(f, table, delimiter=",", fmt=fmt)
    return Path(path)


@contextlib.contextmanager
def csv_rows(path: Path) -> Iterator[Any]:
    """A csv.reader over ``path`` whose failures (a missing, binary or malformed file) become
    one ValueError naming it."""
    path = Path(path)
    try:
        with open(path, newline="") as f:
            yield csv.reader(f)
    except FileNotFoundError:
        raise ValueError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise ValueError(f"{path}: is a directory, not a CSV file") from None
    except StopIteration:
        raise ValueError(f"{path}: empty file, expected a CSV header") from None
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise ValueError(f"{path}: not a readable CSV ({msg})") from None


def read_header(path: Path) -> list[str]:
    """The header row of a CSV file."""
    with csv_rows(path) as reader:
        return next(reader)


def read_columns(path: Path) -> dict[str, np.ndarray]:
    """Read a CSV written by ``write_columns`` (or any numeric CSV with a header)."""
    with csv_rows(path) as reader:
        header = next(reader)
        rows = list(reader)
    try:
        data = np.array(rows, dtype=float).reshape(len(rows), len(header))
    except ValueError:
        raise ValueError(f"{path}: malformed CSV (non-numeric values or ragged rows)") from None
    return {name: data[:, i] for i, name in enumerate(header)}

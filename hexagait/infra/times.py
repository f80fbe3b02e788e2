"""The times file: what each make target cost when it last ran, written by the run itself.

``docs/times.csv`` has one row per make target (the newest run replaces the older one):
its wall time, the CPU time of everything it ran, the machine's load as it started and
ended, the machine's bench figure (``bench_eps``: PyBullet episodes of the intact tripod
per CPU-second, measured just before; it puts a time measured on another machine in
proportion), the commit and the date. ``record`` runs a command and writes its row;
``markdown_table`` renders the rows as the README's table of make targets (between
``BEGIN``/``END`` markers, ``replace_block``), so every time the README quotes is the
file's. Nothing else in the docs quotes a target's time.
"""

from __future__ import annotations

import csv
import os
import re
import resource
import subprocess
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path

from hexagait.infra.logs import atomic_open

#: The README's generated block.
BEGIN = "<!-- times:begin (generated from docs/times.csv by the make targets) -->"
END = "<!-- times:end -->"


@dataclass(frozen=True)
class TargetTime:
    """One make target's last run."""

    target: str
    wall_s: float
    cpu_s: float
    load_start: float
    load_end: float
    bench_eps: float
    status: int
    commit: str
    date: str


COLUMNS = tuple(f.name for f in fields(TargetTime))


def read_times(path: Path) -> dict[str, TargetTime]:
    """The rows of a times file by target (empty when the file does not exist).

    Raises ValueError naming the file when it is not a times file.
    """
    path = Path(path)
    if not path.exists():
        return {}
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        if tuple(reader.fieldnames or ()) != COLUMNS:
            raise ValueError(f"{path}: not a times file (columns {', '.join(COLUMNS)})")
        out = {}
        for row in reader:
            try:
                out[row["target"]] = TargetTime(
                    target=row["target"],
                    wall_s=float(row["wall_s"]),
                    cpu_s=float(row["cpu_s"]),
                    load_start=float(row["load_start"]),
                    load_end=float(row["load_end"]),
                    bench_eps=float(row["bench_eps"]),
                    status=int(row["status"]),
                    commit=row["commit"],
                    date=row["date"],
                )
            except (TypeError, ValueError):
                raise ValueError(f"{path}: a damaged row {row!r}") from None
    return out


def write_times(path: Path, times: Mapping[str, TargetTime]) -> None:
    """All rows, sorted by target, written atomically."""
    with atomic_open(Path(path)) as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS, lineterminator="\n")
        writer.writeheader()
        for name in sorted(times):
            row = asdict(times[name])
            for key in ("wall_s", "cpu_s"):
                row[key] = f"{row[key]:.1f}"
            for key in ("load_start", "load_end", "bench_eps"):
                row[key] = f"{row[key]:.2f}"
            writer.writerow(row)


def _commit(cwd: Path) -> str:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=cwd,
            capture_output=True,
            text=True,
            check=False,
        )
    except OSError:
        return ""
    return out.stdout.strip()[:7] if out.returncode == 0 else ""  # the short hash


def measure(
    target: str, command: Sequence[str], bench: Callable[[], float], cwd: Path
) -> TargetTime:
    """Run ``command`` (its output goes straight through) and measure it: wall time, the
    CPU time of its process tree (user + system of the children waited for), the 1-minute
    load before and after, and ``bench()`` taken just before it."""
    figure = bench()
    load_start = os.getloadavg()[0]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    status = subprocess.call(list(command), cwd=cwd)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return TargetTime(
        target=target,
        wall_s=wall,
        cpu_s=cpu,
        load_start=load_start,
        load_end=os.getloadavg()[0],
        bench_eps=figure,
        status=status,
        commit=_commit(cwd),
        date=time.strftime("%Y-%m-%d", time.gmtime()),
    )


def duration(seconds: float) -> str:
    """'0.5 s', '42 s', '3.5 min', '1.2 h'."""
    if seconds < 10:
        return f"{seconds:.1f} s"
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.1f} h"


def markdown_table(times: Mapping[str, TargetTime], targets: Sequence[tuple[str, str]]) -> str:
    """The make targets (name, what it does) with their last run's wall and CPU time, load and
    bench figure; '–' for a target that has not been timed (or failed: its status shown)."""
    lines = [
        "| target | what it does | wall | CPU | load | bench_eps |",
        "|---|---|---|---|---|---|",
    ]
    for name, what in targets:
        t = times.get(name)
        if t is None:
            cells = ["not timed yet", "–", "–", "–"]
        elif t.status != 0:
            cells = [f"failed ({t.status})", "–", "–", "–"]
        else:
            load = f"{t.load_start:.1f}→{t.load_end:.1f}"
            cells = [duration(t.wall_s), duration(t.cpu_s), load, f"{t.bench_eps:.2f}"]
        lines.append(f"| `make {name}` | {what} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


_TARGET_ROW = re.compile(r"^\| `make ([\w-]+)` \| (.*?) \|")


def block_targets(text: str) -> list[tuple[str, str]]:
    """The (target, what it does) pairs of a README's generated block, in its order."""
    inside = block(text)
    return [
        (m.group(1), m.group(2)) for line in inside.splitlines() if (m := _TARGET_ROW.match(line))
    ]


def block(text: str) -> str:
    """The text between the markers. Raises ValueError when they are missing."""
    start, end = text.find(BEGIN), text.find(END)
    if start < 0 or end < start:
        raise ValueError(f"no generated times block ({BEGIN} ... {END})")
    return text[start + len(BEGIN) : end].strip("\n")


def replace_block(text: str, table: str) -> str:
    """``text`` with its generated block replaced by ``table``."""
    block(text)  # the markers must be there
    start, end = text.find(BEGIN) + len(BEGIN), text.find(END)
    return text[:start] + "\n" + table + "\n" + text[end:]


def update_readme(readme: Path, times: Mapping[str, TargetTime]) -> bool:
    """Rewrite the README's block from ``times``; True when it changed."""
    text = Path(readme).read_text()
    new = replace_block(text, markdown_table(times, block_targets(text)))
    if new == text:
        return False
    with atomic_open(Path(readme)) as f:
        f.write(new)
    return True

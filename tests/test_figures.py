"""The study's figures and Table 1 (``hexagait plot``), drawn from a synthetic study directory.

The fixture study has the layout ``hexagait experiment`` writes: results.csv, one path file per
run, an individuals.csv per scenario and the reference gaits' logs (real runs, written by
``episode.write_run``). Its rewards are chosen so that Table 1 can be worked out by hand.
"""

from __future__ import annotations

import csv
import math
import subprocess
import sys

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import STUDY_FIGURES, STUDY_TABLES

from hexagait import figures
from hexagait.cli import main
from hexagait.figures import tables
from hexagait.infra import logs
from hexagait.methods.scoring import summary
from hexagait.model.rhythm import DT, ITERATIONS_PER_MC, P, swing_from_phase
from hexagait.sim.episode import Setup, write_run
from hexagait.sim.reward import TERM_COLUMNS
from hexagait.study import files

N_WINDOW = 5 * ITERATIONS_PER_MC

#: r_GP of every run: (method, legs) -> values; None is a run that tipped over.
REWARDS = {
    ("adapt", "0"): [1.0, 2.0, 3.0, 10.0],
    ("miguel", "0"): [-5.0, 5.0, None, 0.0],
    ("evolve", "0"): [20.0, 19.0, 18.5, 18.0],
    ("adapt", "4"): [4.0, 6.0, 5.0],
    ("miguel", "4"): [-1.0, 3.0, 8.0],
    ("evolve", "4"): [12.0, 11.0, 10.5],
    ("adapt", "2"): [7.0, 7.5, 8.0],
    ("miguel", "2"): [None, -2.0, 9.0],
    ("evolve", "2"): [15.0, 14.0, 13.0],
}

MAGIC = {"png": b"\x89PNG", "pdf": b"%PDF", "svg": b"<svg"}


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def one_error_line(result) -> str:
    assert result.exit_code == 2
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hexagait: error: "), result.stderr
    return lines[0]


# -- the fixture study -----------------------------------------------------------------------
def _phases(rng, legs: tuple[int, ...]) -> np.ndarray:
    phases = rng.uniform(0, P, 6)
    phases[3] = 0.0  # aligned: the reference leg starts at 0
    phases[list(legs)] = np.nan
    return phases


def _path_columns(phases, legs, heading, speed, rows=N_WINDOW) -> dict[str, np.ndarray]:
    k = np.arange(rows)
    phi_mc = (k % ITERATIONS_PER_MC) * DT
    sw = np.array([swing_from_phase(p, np.nan_to_num(phases), P / 3) for p in phi_mc])
    sw[:, list(legs)] = True  # amputated legs count as swinging
    s = speed * k / ITERATIONS_PER_MC
    r = np.full(rows, 0.01)
    cols = {
        "iteration": k + 1000,
        "mc": 20 + k // ITERATIONS_PER_MC,
        "phi_mc": phi_mc,
        "x": 0.5 + s * math.cos(heading) - 0.01 * np.sin(k / 30) * math.sin(heading),
        "y": -0.2 + s * math.sin(heading) + 0.01 * np.sin(k / 30) * math.cos(heading),
        "yaw": np.full(rows, heading),
        "r": r,
        "r_cum": np.cumsum(r),
    }
    cols.update({f"sw{leg}": sw[:, leg].astype(float) for leg in range(6)})
    return cols


def _individuals(rng, legs: tuple[int, ...]) -> list[list[object]]:
    """Three generations of 8; two elites carried over; one failed individual."""
    rows, previous = [], []
    for g in (1, 2, 3):
        members = []
        fresh = 8 if g == 1 else 6
        for i in range(fresh):
            ph = _phases(rng, legs)
            failed = g == 1 and i == 3
            r = math.nan if failed else float(10 * np.cos(np.nansum(ph)) + g)
            members.append([ph, r, 0, int(failed), 1 if failed else 0, -1])
        if previous:
            scored = [i for i, m in enumerate(previous) if not math.isnan(m[1])]
            best = sorted(scored, key=lambda i: -previous[i][1])[:2]
            members += [[previous[i][0], previous[i][1], 1, 0, 0, i] for i in best]
        for i, (ph, r, elite, failed, status, source) in enumerate(members):
            rows.append([g, i, *ph, P / 3, r, elite, failed, status, -1, -1, source, 0])
        previous = members
    return rows


def _cell(value: float) -> str:
    return "" if np.isnan(value) else repr(float(value))


def build_study(root, *, rewards=None, evolve=True, references=True, scored=None):
    """Write a study directory under ``root``; returns the path of results.csv."""
    rng = np.random.default_rng(7)
    header = list(files.RESULT_COLUMNS)
    lines = []
    for (method, tag), values in (rewards or REWARDS).items():
        if method == "evolve" and not evolve:
            continue
        legs = (int(tag),)
        for run, r in enumerate(values):
            phases = _phases(rng, legs)
            name = f"paths/{method}-leg{tag}-run{run:02d}.csv"
            rows = N_WINDOW if r is not None else 300  # a failed run stops early
            logs.write_columns(root / name, _path_columns(phases, legs, 0.4 * run - 0.5, 0.1, rows))
            adapt = method == "adapt"
            row = {
                "method": method,
                "legs": tag,
                "run": run,
                "seed": 100 + run,
                "r_gp": "" if r is None else repr(r),
                "status": "ok" if r is not None else "tipped_over",
                **{f"phi{i}": _cell(phases[i]) for i in range(6)},
                "swing": repr(P / 3),
                "amputation_phase": repr(0.7 * run + 0.2) if adapt else "",
                "adaptation_cycles": str(10 + 3 * run) if adapt else "",
                "settled": str(int(run != 1)) if adapt else "",
                "cycles": "50" if adapt else "25" if method == "miguel" else "5",
                "speed": "" if r is None else "0.1",
                "path": name,
                "trials": {"adapt": "0", "miguel": "0"}.get(method, "30"),
                # the five terms add up to r_GP: forward carries it, the others cost
                **{
                    c: "" if r is None else repr(share * r + offset)
                    for c, share, offset in zip(
                        TERM_COLUMNS,
                        (1.0, 0.0, 0.0, 0.0, 0.0),
                        (40.0, -10.0, -10.0, -10.0, -10.0),
                        strict=True,
                    )
                },
                "damage": "",  # the thesis's amputation scenarios: no damage point
                "policy": "",
            }
            lines.append([row.get(c, "") for c in header])  # replicate: empty
        if method == "evolve":
            ind = root / "evolve" / f"leg{tag}" / "individuals.csv"
            ind.parent.mkdir(parents=True, exist_ok=True)
            with open(ind, "w", newline="") as f:
                w = csv.writer(f)
                w.writerow(
                    ["generation", "index"]
                    + [f"phi{i}" for i in range(6)]
                    + ["swing", "r_gp", "elite", "failed", "status"]
                    + ["parent1", "parent2", "source", "steps"]
                )
                w.writerows(_individuals(rng, legs))
    with open(root / "results.csv", "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        w.writerows(lines)
    if references:
        setup = Setup()
        for gait in ("tripod", "ripple", "wave"):
            result = scored(gait)
            write_run(root / "reference", gait, result, summary(result, (), 5, 0), {}, setup)
    (root / "experiment.json").write_text('{"config": {"runs": 4}}\n')
    return root / "results.csv"


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory, scored):
    root = tmp_path_factory.mktemp("study")
    build_study(root, scored=scored)
    return root


# -- every figure, in every format -----------------------------------------------------------
@pytest.mark.parametrize("fmt", ["png", "svg"])
def test_every_figure_and_the_table(study_dir, tmp_path, fmt):
    notices = []
    written = figures.plot_study(study_dir, tmp_path, fmt, notice=notices.append)
    assert notices == []
    names = [f"{n}.{fmt}" for n in STUDY_FIGURES] + list(STUDY_TABLES)
    assert sorted(p.name for p in written) == sorted(names)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(names)  # no stray temp files
    for name in names:
        data = (tmp_path / name).read_bytes()
        if name.endswith(fmt):
            assert MAGIC[fmt] in data[:400], name


def test_cli_draws_every_figure_as_pdf_into_the_default_directory(study_dir):
    r = invoke("plot", study_dir, "--format", "pdf")
    assert r.exit_code == 0, r.stderr
    out = study_dir / "figures"
    printed = r.stdout.strip().splitlines()
    assert sorted(printed) == sorted(str(p) for p in out.iterdir())
    for name in STUDY_FIGURES:
        assert (out / f"{name}.pdf").read_bytes().startswith(b"%PDF")
    assert (out / "table1.md").is_file()


def test_cli_draws_a_run_log(study_dir, tmp_path):
    r = invoke("plot", study_dir / "reference" / "tripod.csv", "--out", tmp_path)
    assert r.exit_code == 0, r.stderr
    assert r.stdout.strip() == str(tmp_path / "tripod-adaptation.png")
    assert (tmp_path / "tripod-adaptation.png").read_bytes().startswith(MAGIC["png"])


# -- Table 1 ---------------------------------------------------------------------------------
def test_table1_matches_a_hand_computation(study_dir, tmp_path):
    tables.write_table1(files.load_study(study_dir), tmp_path)
    with open(tmp_path / "table1.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    # the thesis's order: scenarios 0, 4, 2; Miguel, proposed, evolution
    assert [(r["legs"], r["method"]) for r in rows] == [
        (tag, m) for tag in ("0", "4", "2") for m in ("miguel", "adapt", "evolve")
    ]
    by = {(r["legs"], r["method"]): r for r in rows}

    def check(key, n, failed, lo, hi, median, mean, std):
        row = by[key]
        assert (int(row["n"]), int(row["failed"])) == (n, failed)
        got = [float(row[c]) for c in ("min", "max", "median", "mean", "std_ddof0")]
        assert got == pytest.approx([lo, hi, median, mean, std], abs=1e-12)

    # 1, 2, 3, 10: mean 4; deviations -3 -2 -1 6; variance 50 / 4
    check(("0", "adapt"), 4, 0, 1.0, 10.0, 2.5, 4.0, math.sqrt(12.5))
    # -5, 5, 0 (the fourth tipped over): mean 0, variance 50 / 3
    check(("0", "miguel"), 3, 1, -5.0, 5.0, 0.0, 0.0, math.sqrt(50 / 3))
    # 18, 18.5, 19, 20: mean 18.875; squared deviations .765625 .140625 .015625 1.265625
    check(("0", "evolve"), 4, 0, 18.0, 20.0, 18.75, 18.875, math.sqrt(2.1875 / 4))
    # -2, 9 (one failed): mean 3.5, deviations +-5.5
    check(("2", "miguel"), 2, 1, -2.0, 9.0, 3.5, 3.5, 5.5)
    assert [float(by[("0", m)]["trials_median"]) for m in ("adapt", "miguel", "evolve")] == [
        0.0,
        0.0,
        30.0,
    ]
    md = (tmp_path / "table1.md").read_text()
    assert "ddof = 0" in md and "std (ddof=0)" in md and "trials on the damaged robot" in md
    (line,) = [x for x in md.splitlines() if x.startswith("| front-left (0) | Miguel |")]
    # min, max, median, the median's interval, the IQM with its interval, mean, std, trials
    assert line.startswith("| front-left (0) | Miguel | 3 | 1 | -5.0 | 5.0 | 0.0 | [")
    assert line.endswith("| 0.0 | 4.1 | 0 |")
    (line,) = [x for x in md.splitlines() if x.startswith("|  | proposed (rules) | 4 |")]
    assert line.startswith("|  | proposed (rules) | 4 | 0 | 1.0 | 10.0 | 2.5 | [")
    # the IQM of 1, 2, 3, 10 is the mean of the middle two, 2.5
    assert "] | 2.5 [" in line and line.endswith("| 4.0 | 3.5 | 0 |")


def test_table1_terms_gives_the_median_of_each_terms_contribution(study_dir, tmp_path):
    tables.write_table1_terms(files.load_study(study_dir), tmp_path)
    md = (tmp_path / "table1_terms.md").read_text()
    assert "forward (r1) | acceleration (r2) | effort (r3) | heading (r4) | unwanted (r5)" in md
    # leg 0, adapt: r_GP 1, 2, 3, 10 -> forward r + 40 (median 42.5), the others -10 each
    assert "|  | proposed (rules) | 4 | 2.5 | 42.5 | -10.0 | -10.0 | -10.0 | -10.0 |" in md
    # a failed run has no terms and is left out
    assert "| front-left (0) | Miguel | 3 | 0.0 | 40.0 |" in md


def test_a_study_without_term_columns_still_loads_and_skips_the_term_table(study_dir, tmp_path):
    path = study_dir / "results.csv"
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    keep = [i for i, c in enumerate(rows[0]) if c not in TERM_COLUMNS]
    old = tmp_path / "results.csv"
    with open(old, "w", newline="") as f:
        csv.writer(f).writerows([[r[i] for i in keep] for r in rows])
    runs = files.read_results(old)
    assert runs and all(np.isnan(r.terms).all() for r in runs)
    with pytest.raises(files.NoData):
        tables.write_table1_terms(files.LoadedStudy(root=tmp_path, runs=runs), tmp_path)


# -- absent and malformed data ---------------------------------------------------------------
def test_absent_parts_are_skipped_with_a_notice(tmp_path):
    # no evolution, no reference logs, and besides leg 0 a scenario the thesis has not
    rewards = {k: v for k, v in REWARDS.items() if k[1] == "0" and k[0] != "evolve"}
    rewards[("adapt", "1")] = [2.0, 3.0, 2.5]
    build_study(tmp_path, rewards=rewards, evolve=False, references=False)
    notices = []
    written = figures.plot_study(tmp_path, tmp_path / "fig", "png", notice=notices.append)
    assert sorted(p.name for p in written) == sorted(
        list(STUDY_TABLES)
        + [
            f"{name}.png"
            for name in (
                "fig02_reference_gaits",  # drawn from the gaits' definitions
                "fig07_rewards",
                "fig08_histograms",
                "fig_improvement",
                "fig09_paths",
                "fig10_adaptation",
                "fig11_measured_leg0",  # from the online runs alone
                "fig12_expected_leg0",
                "fig17_gaits_leg0",
                "measured_leg1",  # not a thesis scenario: no figure number
                "gaits_leg1",
                "fig_trials",  # the online runs at 0 trials
            )
        ]
    )
    assert len(notices) == 4, notices
    assert any("Fig. 6" in n and "reference" in n for n in notices)
    assert any("Fig. 20" in n and "individuals" in n for n in notices)
    assert any("Fig. 21" in n for n in notices)
    assert any("expected_leg1" in n and "Appendix B" in n for n in notices)
    table = (tmp_path / "fig" / "table1.md").read_text()
    row = "front-right (1) | proposed (rules) | 3 | 0 | 2.0 | 3.0 | 2.5 | [2.0, 3.0] | "
    assert row + "2.5 [2.0, 3.0] | 2.5 | 0.4 |" in table


def _corrupt(root, column, value, row=0):
    path = root / "results.csv"
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    rows[row + 1][rows[0].index(column)] = value
    with open(path, "w", newline="") as f:
        csv.writer(f, lineterminator="\n").writerows(rows)


@pytest.mark.parametrize(
    "column,value,needle",
    [
        ("r_gp", "fast", "line 2: column r_gp holds 'fast', not a number"),
        ("legs", "7", "leg 7 does not exist"),
        ("run", "1.5", "not an integer"),
        ("path", "paths/nowhere.csv", "does not exist"),
    ],
)
def test_malformed_results_are_one_error_line_and_write_nothing(tmp_path, column, value, needle):
    build_study(tmp_path, evolve=False, references=False)
    _corrupt(tmp_path, column, value)
    line = one_error_line(invoke("plot", tmp_path))
    assert needle in line
    assert not (tmp_path / "figures").exists()


def test_malformed_path_file_is_an_error(tmp_path):
    build_study(tmp_path, evolve=False, references=False)
    path = tmp_path / "paths" / "adapt-leg0-run00.csv"
    path.write_text(path.read_text().replace("\n1003,", "\n1003x,", 1))
    assert "malformed CSV" in one_error_line(invoke("plot", tmp_path / "results.csv"))
    assert not (tmp_path / "figures").exists()


def test_bad_arguments_are_one_error_line(tmp_path):
    assert "no such file" in one_error_line(invoke("plot", tmp_path / "absent.csv"))
    assert "without a results.csv" in one_error_line(invoke("plot", tmp_path))
    other = tmp_path / "other.csv"
    other.write_text("a,b\n1,2\n")
    assert "neither a study's results.csv nor a run's" in one_error_line(invoke("plot", other))
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    assert "empty file" in one_error_line(invoke("plot", empty))
    assert "--format" in one_error_line(invoke("plot", other, "--format", "gif"))
    assert "neither" in one_error_line(invoke("plot", other, "--out", tmp_path / "o"))
    assert not (tmp_path / "o").exists()


def test_unknown_format_in_the_library():
    with pytest.raises(ValueError, match="format"):
        figures.plot_study("nowhere", None, "jpg")


def test_importing_and_drawing_leave_matplotlibs_global_state_alone(tmp_path):
    # no pyplot, no backend chosen: figures are matplotlib.figure.Figure objects
    code = f"""
import sys
import matplotlib
before = dict.__getitem__(matplotlib.rcParams, "backend")
import hexagait.cli, hexagait.figures, hexagait.methods.ite, hexagait.checks.fidelity
from hexagait.figures.gaits import fig02_reference_gaits
path = fig02_reference_gaits(None, {str(tmp_path)!r}, "png")
assert path.read_bytes().startswith(b"\\x89PNG")
assert "matplotlib.pyplot" not in sys.modules, "pyplot was imported"
assert dict.__getitem__(matplotlib.rcParams, "backend") is before, "the backend was set"
"""
    subprocess.run([sys.executable, "-c", code], check=True)


def test_every_thesis_output_is_one_entry_of_the_registry():
    names = [o.name for o in figures.OUTPUTS]
    assert names[:2] == ["Table 1", "Table 1 by term"]
    assert [o.name for o in figures.OUTPUTS if o.per_scenario] == ["measured", "expected", "gaits"]
    assert set(figures.__all__) >= {"plot_study", "plot_run", "check_format", "FORMATS"}

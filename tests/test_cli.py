import json
import os

import pytest
from click.testing import CliRunner
from test_reward import assert_terms_add_up

from hexagait.cli import main


def run(*args):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def one_error_line(result):
    assert result.exit_code == 2
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hexagait: error: ")
    assert "Traceback" not in result.stderr
    return lines[0]


def test_rules_json_contract():
    r = run("rules", "--leg", "0", "--json")
    assert r.exit_code == 0
    data = json.loads(r.stdout)
    assert data["amputated"] == [0]
    assert set(data["contralateral"]) == set(data["consecutive"]) == {"1", "2", "3", "4", "5"}
    assert data["contralateral"]["4"] == 1 and data["contralateral"]["5"] is None


def test_rules_human_output_and_intact_robot():
    r = run("rules")
    assert r.exit_code == 0 and "front-left" in r.stdout


@pytest.mark.parametrize(
    "args,needle",
    [
        (("rules", "--leg", "0", "--leg", "4"), "left side"),
        (("rules", "--leg", "9"), "does not exist"),
        (("rules", "--leg", "x"), "--leg"),
        (("score", "--phases", "1,2,3", "--swing", "2"), "six"),
        (("score", "--phases", "0,1,2,3,4,x", "--swing", "2"), "not a number"),
        (("score", "--phases", "-,1,2,3,4,5", "--swing", "2"), "amputated"),
        (("score", "--phases", "0,1,2,3,4,5", "--swing", "0.2"), "P/6, P/2"),
        (("score", "--gait", "tripod", "--swing", "2"), "--swing"),
        (("score",), "--gait"),
        (("score", "--gait", "gallop"), "gallop"),
        (("score", "--gait", "wave", "--cycles", "3"), "at least 5"),
        (("score", "--gait", "wave", "--weights", "nonexistent.json"), "weights"),
        (("nonsense",), "nonsense"),
    ],
)
def test_bad_input_gets_one_clear_line(args, needle):
    line = one_error_line(run(*args))
    assert needle in line


def test_unwritable_output_is_refused_cleanly(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    line = one_error_line(run("score", "--gait", "wave", "--out", str(blocker / "sub")))
    assert "output directory" in line


def test_score_json_and_files(tmp_path):
    out = tmp_path / "run"
    r = run("score", "--gait", "wave", "--leg", "4", "--json", "--out", str(out))
    assert r.exit_code == 0, r.stderr
    data = json.loads(r.stdout)  # exactly one JSON object
    for key in ("r_gp", "phases", "swing", "amputated", "cycles", "seed"):
        assert key in data
    assert data["phases"][4] is None and len(data["phases"]) == 6
    assert data["amputated"] == [4] and data["r_gp"] > 0
    assert_terms_add_up(data["reward_terms"], data["r_gp"])
    assert sorted(p.name for p in out.iterdir()) == ["log.csv", "log.json"]
    header = (out / "log.csv").read_text().splitlines()[0].split(",")
    for col in (
        "time",
        "mc",
        "phi_mc",
        "phi0",
        "swing",
        "sw0",
        "x",
        "y",
        "yaw",
        "r_forward",
        "w_unwanted",
        "r",
    ):
        assert col in header
    mask = os.umask(0)
    os.umask(mask)
    assert (out / "log.csv").stat().st_mode & 0o777 == 0o666 & ~mask  # not mkstemp's 0600
    sidecar = json.loads((out / "log.json").read_text())
    assert sidecar["config"]["amputated"] == [4]
    assert sidecar["setup"]["sim"]["mc_seconds"] > 0
    assert "hexagait" in sidecar["environment"]


def test_two_runs_write_identical_logs(tmp_path):
    for name in ("a", "b"):
        assert (
            run("score", "--gait", "ripple", "--leg", "0", "--out", str(tmp_path / name)).exit_code
            == 0
        )
    for f in ("log.csv", "log.json"):
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes()


def test_explicit_phases_with_amputated_dash(tmp_path):
    r = run(
        "score",
        "--phases",
        "-,1.0,2.0,3.0,4.0,5.0",
        "--swing",
        "2.0944",
        "--leg",
        "0",
        "--json",
        "--out",
        str(tmp_path),
    )
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["phases"][0] is None


def test_throughput_reports_rates_and_overhead():
    r = run("throughput", "--json", "--repeats", "1", "--episodes", "2")
    assert r.exit_code == 0
    data = json.loads(r.stdout)
    assert data["physics_steps_per_s"] > 0 and data["loop_steps_per_s"] > 0
    assert data["overhead"] == pytest.approx(data["physics_steps_per_s"] / data["loop_steps_per_s"])
    paths = data["episode_paths"]  # every path in one run, each against PyBullet's
    assert set(paths["episodes_per_s"]) == {
        "pybullet",
        "mujoco_per_step",
        "mujoco_batched_1",
        "mujoco_batched_all",
    }
    assert paths["ratio_to_pybullet"]["pybullet"] == 1.0
    assert paths["sim"]["mujoco"]["engine"] == "mujoco"


def test_throughput_is_listed_and_bench_is_its_hidden_alias():
    """``throughput`` (episodes per second) is the listed name; ``bench`` runs the same command
    but stays out of ``--help``, where it would read as ``benchmark`` (the protocol)."""
    listed = [line.split()[0] for line in run("--help").stdout.splitlines() if line[:2] == "  "]
    assert "throughput" in listed and "benchmark" in listed and "bench" not in listed
    assert main.commands["bench"].callback is main.commands["throughput"].callback
    assert not main.commands["throughput"].hidden
    alias, named = run("bench", "--help"), run("throughput", "--help")
    assert alias.exit_code == named.exit_code == 0
    assert alias.stdout.replace(" bench [OPTIONS]", " throughput [OPTIONS]") == named.stdout


def test_the_command_line_needs_no_gym_extra():
    """Without gymnasium every command still loads and ``benchmark --help`` works: the
    benchmark's settings (``benchmark.protocol``) import no environment."""
    import subprocess
    import sys

    code = (
        "import sys; sys.modules['gymnasium'] = None\n"
        "from click.testing import CliRunner\n"
        "from hexagait.cli import main\n"
        "for command in ('benchmark', 'throughput', 'bench', 'fidelity'):\n"
        "    r = CliRunner().invoke(main, [command, '--help'])\n"
        "    assert r.exit_code == 0, (command, r.output)\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_calibrate_writes_the_weights_file(tmp_path):
    out = tmp_path / "cal.json"
    r = run("calibrate", "--out", str(out), "--json")
    assert r.exit_code == 0
    data = json.loads(r.stdout)
    assert data["matches_shipped_default"] is True
    assert json.loads(out.read_text())["beta"] == data["beta"]


# -- the long-command driver (cli.long) ----------------------------------------------------------
class _Pool:
    """A ``Workers`` stand-in whose executor records how its block ended."""

    def __init__(self) -> None:
        self.exited: list[type | None] = []

    def start(self, setup):
        pool = self

        class Executor:
            def __enter__(self):
                return self

            def __exit__(self, kind, error, tb):
                pool.exited.append(kind)
                return False

        return Executor()


def test_the_driver_stops_its_executor_marks_an_interrupt_and_ends_a_failed_run(capsys, tmp_path):
    """An interrupt leaves the block with the executor stopped, the bars closed, the lock
    taken by ``hold`` released and the command's hint on it; ``finish`` reports, then exits
    with EXIT_RUN_FAILED and one line saying why."""
    import signal

    from hexagait.cli import base
    from hexagait.cli.long import LongRun
    from hexagait.infra.lock import LockedError, OutputLock

    assert not LongRun(as_json=True).show  # --json: never a bar
    assert not LongRun().show  # stderr is not a terminal under pytest
    pool = _Pool()
    with pytest.raises(KeyboardInterrupt) as caught:
        with LongRun(hint=base.RERUN_HINT) as drive:
            drive.start(pool, None)
            drive.hold(tmp_path)
            drive.bar(10, "walk", "test")  # closed on the way out
            with pytest.raises(LockedError, match="in use"):
                OutputLock(tmp_path).acquire()
            raise base.Interrupted(signal.SIGTERM)
    assert caught.value.hint == base.RERUN_HINT and caught.value.signum == signal.SIGTERM
    assert len(pool.exited) == 1 and issubclass(pool.exited[0], KeyboardInterrupt)
    OutputLock(tmp_path).acquire().release()  # the block released the lock
    with pytest.raises(SystemExit) as ended:
        LongRun().finish({"r_gp": None}, lambda: print("report"), "nothing walked")
    assert ended.value.code == base.EXIT_RUN_FAILED
    out = capsys.readouterr()
    assert out.out == "report\n" and out.err == "hexagait: run failed: nothing walked\n"
    LongRun(as_json=True).finish({"r_gp": 1.0}, lambda: print("report"))
    assert json.loads(capsys.readouterr().out) == {"r_gp": 1.0}

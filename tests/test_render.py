import numpy as np
import pytest

from hexagait.figures.render import render_log
from hexagait.infra import logs
from hexagait.sim.episode import JOINT_COLUMNS, log_columns


@pytest.fixture(scope="module")
def wave_log(tmp_path_factory, scored):
    run = scored("wave", (4,))
    path = tmp_path_factory.mktemp("render") / "log.csv"
    return logs.write_columns(path, log_columns(run, 0.005)), run


def test_log_carries_the_measured_joint_angles(wave_log):
    path, run = wave_log
    cols = logs.read_columns(path)
    q = np.stack([cols[c] for c in JOINT_COLUMNS], axis=1)
    assert q.shape == (run.n, 18)
    # the amputated leg's femur is held up in the amputation pose
    assert cols["q4_cf"][-1] > 1.0 and np.all(np.abs(cols["q0_cf"]) < 0.6)


def test_render_writes_an_animated_gif(wave_log, tmp_path):
    from PIL import Image

    path, _ = wave_log
    out = render_log(
        path, tmp_path / "walk.gif", start_mc=1, end_mc=1.5, speed=1.0, fps=10, size=(160, 120)
    )
    with Image.open(out) as im:
        assert im.size == (160, 120) and im.n_frames >= 5


def test_render_refuses_logs_without_poses(tmp_path):
    bad = logs.write_columns(tmp_path / "bad.csv", {"iteration": np.arange(3)})
    with pytest.raises(ValueError, match="no body pose"):
        render_log(bad, tmp_path / "x.gif")
    assert not (tmp_path / "x.gif").exists()

"""Headless rendering of a logged walk to an animated GIF (PyBullet's software renderer).

The log holds the measured body pose and all 18 joint angles of every iteration, so a walk is
rendered by posing a fresh robot frame by frame; nothing is simulated again.
"""

from __future__ import annotations

import io
import os
from dataclasses import replace
from pathlib import Path

import numpy as np

from hexagait.infra import atomic_open, read_columns, read_sidecar
from hexagait.model import (
    ITERATIONS_PER_MC,
    LEG_NAMES,
    N_LEGS,
    Damage,
    Morphology,
    Servo,
    urdf_path,
)
from hexagait.sim import JOINT_COLUMNS, LOG_FORMAT, pybullet


def _morphology(log: Path) -> Morphology:
    """The model the run used, from its sidecar (default model without one)."""
    sidecar = log.with_suffix(".json")
    if not sidecar.is_file():
        return Morphology()
    try:
        m = dict(read_sidecar(sidecar, LOG_FORMAT, "run sidecar")["setup"]["morphology"])
        m["servo"] = Servo(**m["servo"])
        for key in ("corner_pivot", "body_size", "body_waist", "tibia_scale"):
            if key not in m:  # logs written before the key existed
                continue
            m[key] = tuple(m[key])
        return Morphology(**m)
    except (KeyError, TypeError, ValueError) as e:
        raise ValueError(f"{sidecar}: cannot read the robot model ({e})") from None


def _frames_of(
    cols: dict[str, np.ndarray],
    start_mc: float,
    end_mc: float | None,
    speed: float,
    fps: float,
    control_dt: float,
) -> np.ndarray:
    n = len(cols["iteration"])
    if start_mc < 0:  # counted from the end: -3 = the last three MCs
        start_mc = max(0.0, n / ITERATIONS_PER_MC + start_mc)
    first = int(start_mc * ITERATIONS_PER_MC)
    last = n if end_mc is None else min(n, int(end_mc * ITERATIONS_PER_MC))
    if first >= last:
        raise ValueError(f"nothing to render between MC {start_mc} and {end_mc} ({n} iterations)")
    stride = max(1, round(speed / (fps * control_dt)))
    return np.arange(first, last, stride)


def render_log(
    log: Path,
    out: Path,
    start_mc: float = 0.0,
    end_mc: float | None = None,
    speed: float = 2.0,
    fps: float = 15.0,
    size: tuple[int, int] = (480, 360),
    max_frames: int = 600,
    damage: Damage | None = None,
) -> Path:
    """Render iterations [start_mc, end_mc) of a run log into an animated GIF at ``out``.

    ``speed`` is simulated seconds per real second. The robot model is the run's (from its
    sidecar); ``damage`` shortens legs on top of it (its other kinds are in the logged
    joint angles already).
    """
    from PIL import Image, ImageDraw

    log = Path(log)
    cols = read_columns(log)
    missing = [c for c in ("x", "y", "z", "roll", "pitch", "yaw", *JOINT_COLUMNS) if c not in cols]
    if missing:
        raise ValueError(
            f"{log}: the log has no body pose / joint angles to render "
            f"(missing {', '.join(missing[:4])}…)"
        )
    time_col = cols.get("time")
    control_dt = (
        float(time_col[1] - time_col[0]) if time_col is not None and len(time_col) > 1 else 0.005
    )
    frames = _frames_of(cols, start_mc, end_mc, speed, fps, control_dt)
    if len(frames) > max_frames:
        raise ValueError(
            f"{len(frames)} frames exceed `max_frames` {max_frames}; raise `speed` "
            "or render fewer MCs (`start_mc`/`end_mc`)"
        )
    morphology = _morphology(log)
    if damage is not None and damage.changes_geometry:
        scale = tuple(
            a * b for a, b in zip(morphology.tibia_scale, damage.tibia_scale(), strict=True)
        )
        morphology = replace(morphology, tibia_scale=scale)
    width, height = size
    client = pybullet.connect(pybullet.DIRECT)
    try:
        import pybullet_data

        pybullet.loadURDF(
            os.path.join(pybullet_data.getDataPath(), "plane.urdf"), physicsClientId=client
        )
        robot = pybullet.loadURDF(str(urdf_path(morphology)), physicsClientId=client)
        proj = pybullet.computeProjectionMatrixFOV(45, width / height, 0.05, 20)
        images = []
        amputated_cols = [cols.get(f"amp{leg}") for leg in range(N_LEGS)]
        for k in frames:
            pos = [cols["x"][k], cols["y"][k], cols["z"][k]]
            orn = pybullet.getQuaternionFromEuler(
                [cols["roll"][k], cols["pitch"][k], cols["yaw"][k]]
            )
            pybullet.resetBasePositionAndOrientation(robot, pos, orn, physicsClientId=client)
            for j, name in enumerate(JOINT_COLUMNS):
                pybullet.resetJointState(robot, j, float(cols[name][k]), physicsClientId=client)
            # from behind the right shoulder: forward is to the right, a lifted left leg shows
            view = pybullet.computeViewMatrixFromYawPitchRoll(
                [pos[0], pos[1], 0.06], 0.85, 30, -25, 0, 2
            )
            _, _, rgba, _, _ = pybullet.getCameraImage(
                width,
                height,
                view,
                proj,
                renderer=pybullet.ER_TINY_RENDERER,
                physicsClientId=client,
            )
            img = Image.fromarray(
                np.reshape(np.asarray(rgba, np.uint8), (height, width, 4))[..., :3]
            )
            lost = [leg for leg, col in enumerate(amputated_cols) if col is not None and col[k] > 0]
            caption = f"MC {k / ITERATIONS_PER_MC + 1:5.1f}   " + (
                "lost: " + ", ".join(f"{leg} {LEG_NAMES[leg]}" for leg in lost)
                if lost
                else "all six legs"
            )
            ImageDraw.Draw(img).text((8, 6), caption, fill=(20, 20, 20))
            images.append(img.convert("P", palette=Image.Palette.ADAPTIVE, colors=128))
    finally:
        pybullet.disconnect(client)
    buf = io.BytesIO()
    images[0].save(
        buf,
        format="GIF",
        save_all=True,
        append_images=images[1:],
        duration=int(round(1000 / fps)),
        loop=0,
        optimize=True,
    )
    with atomic_open(Path(out), "wb") as f:
        f.write(buf.getvalue())
    return Path(out)

"""The simulation's settings (``SimConfig``) and the one parser of ``NAME=VALUE`` settings:
every SimConfig field, the servo's constants (``servo.*``) and the model's dimensions and
masses (``model.*``)."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from hexagait.model import ITERATIONS_PER_MC, Morphology, Servo
from hexagait.sim.engines import DEFAULT_ENGINE, engine_entry
from hexagait.sim.terrain import parse_terrain

#: A physics step must divide the control step once both are rounded to this many decimals.
_DT_DECIMALS = 8


MUJOCO_INTEGRATORS = ("RK4", "implicitfast", "implicit", "Euler")


@dataclass(frozen=True)
class SimConfig:
    """Engine and world settings; recorded in every run's sidecar, settable by name
    (``apply_sim_options``)."""

    mc_seconds: float = 1.11  # simulated seconds per motion cycle (222 control iterations)
    #: Seconds per physics step; must divide the control step (mc_seconds / 222). The servo
    #: torques are recomputed at every physics step.
    physics_dt: float = 0.005
    #: Bullet's internal substeps per physics step (its numSubSteps), the servo torque held.
    engine_substeps: int = 1
    solver_iterations: int = 5  # docs/fidelity.md: more change nothing with the torque servo
    gravity: float = 9.81
    ground_friction: float = 1.0  # lateral friction of plane and feet (Bullet multiplies them)
    #: Compliant feet (rubber tips). Soft contacts make the normal forces unique, which removes
    #: most of the left/right bias of Bullet's sequential solver (docs/deviations.md).
    foot_stiffness: float = 1e4  # N/m
    foot_damping: float = 100.0  # N s/m
    start_height: float = 0.16  # body centre at spawn, feet slightly above the plane
    settle_seconds: float = 0.4  # standing still before the first logged iteration
    tip_over_cos: float = 0.5  # body up-axis z below cos 60 deg counts as tipped over
    blow_up_speed: float = 20.0  # m/s; faster means the integration exploded
    #: The physics engine, a name in ``hexagait.sim.engines.ENGINES``:
    #: PyBullet, or MuJoCo from the optional extra.
    engine: str = DEFAULT_ENGINE
    #: MuJoCo's integrator, chosen by the convergence ladder with the native servo: RK4 at
    #: 5 ms is the cheapest setting within 2 % median / 5 % worst of the finest on the panel;
    #: implicitfast costs a third and misses it (docs/sim2sim.md). PyBullet ignores it.
    mujoco_integrator: str = "RK4"
    #: The ground (``hexagait.sim.terrain``, docs/terrain.md): flat, rough:H, slope:DEG or
    #: steps:H@D; ``terrain_seed`` seeds rough ground. Left out of ``as_dict`` on flat ground,
    #: so flat runs' sidecars are what they were before terrains existed.
    terrain: str = "flat"
    terrain_seed: int = 0

    def __post_init__(self) -> None:
        engine_entry(self.engine)  # a registered engine, or a one-line error listing them
        parse_terrain(self.terrain)  # or a one-line error naming the valid forms
        seed = self.terrain_seed
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ValueError(f"terrain_seed: must be a non-negative integer, got {seed!r}")
        if self.mujoco_integrator not in MUJOCO_INTEGRATORS:
            raise ValueError(
                f"mujoco_integrator: must be one of {', '.join(MUJOCO_INTEGRATORS)}, "
                f"got {self.mujoco_integrator!r}"
            )
        positive = ("mc_seconds", "physics_dt", "gravity", "foot_stiffness", "start_height")
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name}: must be a positive number, got {value!r}")
        for name in ("ground_friction", "foot_damping", "settle_seconds", "blow_up_speed"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name}: must be a non-negative number, got {value!r}")
        for name in ("engine_substeps", "solver_iterations"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name}: must be an integer of at least 1, got {value!r}")
        if not math.isfinite(self.tip_over_cos):
            raise ValueError(f"tip_over_cos: must be a finite number, got {self.tip_over_cos}")
        n = round(self.control_dt / self.physics_dt)
        if n < 1 or round(self.control_dt / n, _DT_DECIMALS) != round(
            self.physics_dt, _DT_DECIMALS
        ):
            raise ValueError(
                f"`physics_dt`={self.physics_dt:g} does not divide the control step "
                f"{self.control_dt:g} s; use control step / n, e.g. {self.control_dt / 2:.8g} "
                f"or {self.control_dt / 4:.8g}"
            )

    @property
    def control_dt(self) -> float:
        return self.mc_seconds / ITERATIONS_PER_MC

    @property
    def settle_iterations(self) -> int:
        """Control iterations of standing still before an episode's first logged one."""
        return max(1, round(self.settle_seconds / self.control_dt))

    @property
    def steps_per_iteration(self) -> int:
        """Physics steps per control iteration."""
        return round(self.control_dt / self.physics_dt)

    @property
    def step_dt(self) -> float:
        """The physics step actually used: the control step divided exactly."""
        return self.control_dt / self.steps_per_iteration

    def as_dict(self) -> dict:
        d = asdict(self)
        if parse_terrain(self.terrain).flat:
            del d["terrain"], d["terrain_seed"]
        d["control_dt"] = self.control_dt
        d["steps_per_iteration"] = self.steps_per_iteration
        d["step_dt"] = self.step_dt
        return d


#: What ``NAME=VALUE`` settings may set: every SimConfig field, the servo's constants as
#: servo.NAME and the robot's numeric dimensions and masses as model.NAME.
SIM_FIELDS = tuple(f.name for f in fields(SimConfig))


SERVO_FIELDS = tuple(f"servo.{f.name}" for f in fields(Servo))


MODEL_FIELDS = tuple(f"model.{f.name}" for f in fields(Morphology) if f.type in (float, "float"))


def _parse_value(name: str, text: str, kind: type) -> Any:
    if kind is str:
        return text
    try:
        if kind is int:
            value = float(text)
            if not value.is_integer():
                raise ValueError
            return int(value)
        value = float(text)
    except (TypeError, ValueError, OverflowError):
        what = "an integer" if kind is int else "a number"
        raise ValueError(f"sim: {name}={text}: the value must be {what}") from None
    if not math.isfinite(value):
        raise ValueError(f"sim: {name}={text}: the value must be finite")
    return value


def apply_sim_options(
    options: Iterable[str],
    config: SimConfig | None = None,
    morphology: Morphology | None = None,
) -> tuple[SimConfig, Morphology]:
    """``NAME=VALUE`` settings applied to a SimConfig and a Morphology (its servo
    under servo.NAME, its dimensions and masses under model.NAME).

    Raises ValueError with a one-line message that lists the valid names.
    """
    config = config or SimConfig()
    morphology = morphology or Morphology()
    changes: dict[str, dict[str, Any]] = {"sim": {}, "servo": {}, "model": {}}
    kinds: dict[str, dict[str, Any]] = {
        "sim": {f.name: f.type for f in fields(SimConfig)},
        "servo": {f.name: f.type for f in fields(Servo)},
        "model": {n[6:]: float for n in MODEL_FIELDS},
    }
    for option in options:
        name, sep, text = str(option).partition("=")
        name = name.strip()
        if not sep or not name:
            raise ValueError(f"sim: {option!r}: expected NAME=VALUE, e.g. physics_dt=0.0025")
        group, dot, key = name.partition(".")
        if not dot:
            group, key = "sim", name
        if group not in kinds or key not in kinds[group]:
            valid = ", ".join(SIM_FIELDS + SERVO_FIELDS + MODEL_FIELDS)
            raise ValueError(f"sim: {name!r} is not a setting; valid names: {valid}")
        changes[group][key] = _parse_value(name, text.strip(), _type_of(kinds[group][key]))
    servo = replace(morphology.servo, **changes["servo"])
    _check_servo(servo)
    for key, value in changes["model"].items():
        if not value > 0 and key != "corner_splay":
            raise ValueError(f"model.{key}: must be positive, got {value}")
    model = replace(morphology, servo=servo, **changes["model"])
    return replace(config, **changes["sim"]), model


#: ``--search-sim fast``: the settings a search (the evolution's generations, MAP-Elites'
#: episodes) runs on when only the ranking of its gaits matters. MuJoCo's implicitfast at
#: the judge's step ranks random rhythms as the judges do at a fraction of their CPU
#: (docs/fidelity.md, "Search cheap, judge accurate"; docs/deviations.md).
FAST_SEARCH: tuple[str, ...] = ("engine=mujoco", "mujoco_integrator=implicitfast")

#: The named presets ``--search-sim`` takes besides NAME=VALUE settings.
SEARCH_PRESETS: dict[str, tuple[str, ...]] = {"fast": FAST_SEARCH}


def search_options(options: Iterable[str]) -> tuple[str, ...]:
    """``options`` with every preset name (``SEARCH_PRESETS``) replaced by its settings, in
    place, so a later NAME=VALUE overrides a preset's."""
    out: list[str] = []
    for option in options:
        out += SEARCH_PRESETS.get(str(option).strip(), (str(option),))
    return tuple(out)


def apply_search_options(
    options: Iterable[str], config: SimConfig, morphology: Morphology
) -> tuple[SimConfig, Morphology]:
    """The search's settings: ``options`` (NAME=VALUE as ``apply_sim_options`` takes, or a
    preset name) applied to the judge's ``config`` and ``morphology``. The same one-line
    errors as ``apply_sim_options``, naming ``search`` where that names ``sim``."""
    try:
        return apply_sim_options(search_options(options), config, morphology)
    except ValueError as e:
        text = str(e)
        if text.startswith("sim: "):
            presets = ", ".join(SEARCH_PRESETS)
            text = "search: " + text[5:]
            if "is not a setting" in text or "expected NAME=VALUE" in text:
                text += f"; or a preset: {presets}"
        raise ValueError(text) from None


def _type_of(annotation: Any) -> type:
    if annotation in (str, "str"):
        return str
    return int if annotation in (int, "int") else float


def _check_servo(servo: Servo) -> None:
    for name in ("stall_torque", "compliance_margin", "armature"):
        if not getattr(servo, name) >= 0:
            raise ValueError(f"servo.{name}: must be non-negative")
    for name in ("no_load_speed", "compliance_slope"):
        if not getattr(servo, name) > 0:
            raise ValueError(f"servo.{name}: must be positive")

"""The robot model: one parametric description of a PhantomX-like hexapod and its URDF.

Every number of the model lives in :class:`Morphology`; ``urdf/hexapod.urdf`` is generated from
the defaults (``python -m hexagait.model.robot``) and a test keeps the committed file equal to the
generator's output. Variants (stance width, leg lengths, mass) are other ``Morphology`` values;
the simulation writes their URDF to a cache file on demand.

Frames: body x forward, y left, z up; each leg frame sits at its coxa pivot with x pointing
radially outward along the leg. All lengths are metres, masses kilograms.
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
import threading
from dataclasses import asdict, dataclass, field
from pathlib import Path

from hexagait.model.legs import LEG_NAMES, N_LEGS

REPO_URDF = Path(__file__).resolve().parents[2] / "urdf" / "hexapod.urdf"


@dataclass(frozen=True)
class Servo:
    """A Dynamixel AX-12A class servo: DC motor, gearbox and position loop (``actuator``).

    Values from the ROBOTIS AX-12A e-manual where it gives them; the armature is estimated
    from identified Dynamixel servos (urdf/README.md).
    """

    stall_torque: float = 1.5  # N m at 12 V
    no_load_speed: float = 6.18  # rad/s (59 rpm at 12 V)
    #: Position error beyond the margin at which the duty saturates: 32 steps of 0.29 deg,
    #: the factory default compliance slope.
    compliance_slope: float = 0.162  # rad
    #: Dead band of the position loop: 1 step of 0.29 deg, the factory default margin.
    compliance_margin: float = 0.00506  # rad
    #: Rotor inertia reflected through the 254:1 gearbox, at the joint.
    armature: float = 0.0035  # kg m^2

    @property
    def stiffness(self) -> float:
        """Torque per radian of error beyond the margin, below saturation (N m/rad)."""
        return self.stall_torque / self.compliance_slope

    @property
    def damping(self) -> float:
        """Back-EMF damping of the motor, tau_stall / omega_0 (N m s/rad)."""
        return self.stall_torque / self.no_load_speed


@dataclass(frozen=True)
class Morphology:
    """Geometry and mass distribution of the hexapod (see urdf/README.md for sources)."""

    coxa: float = 0.052
    femur: float = 0.066
    tibia: float = 0.133  # FT axis to foot tip
    foot_radius: float = 0.010
    #: Coxa pivots of the corner legs (x, |y|) and the middle legs' lateral offset.
    corner_pivot: tuple[float, float] = (0.120, 0.060)
    middle_pivot: float = 0.100
    corner_splay: float = math.radians(45.0)
    body_size: tuple[float, float, float] = (0.260, 0.140, 0.040)
    #: Middle widening of the plate so that the middle coxa pivots sit on it.
    body_waist: tuple[float, float] = (0.080, 0.200)
    body_mass: float = 0.92  # plates, controller, battery, the six BC servos
    coxa_mass: float = 0.07  # CF servo + bracket
    femur_mass: float = 0.08  # FT servo + brackets
    tibia_mass: float = 0.03
    servo: Servo = field(default_factory=Servo)
    #: Per-leg tibia length factor (a shortened leg, ``short:J=F``); its mass scales with it.
    tibia_scale: tuple[float, ...] = (1.0,) * N_LEGS

    def __post_init__(self) -> None:
        if len(self.tibia_scale) != N_LEGS:
            raise ValueError(f"tibia_scale needs {N_LEGS} factors, got {len(self.tibia_scale)}")
        for leg in range(N_LEGS):
            if not self.tibia_length(leg) > 2 * self.foot_radius:
                raise ValueError(
                    f"leg {leg}'s tibia ({self.tibia_length(leg) * 1000:.1f} mm) must be longer "
                    f"than the foot's diameter ({2000 * self.foot_radius:.0f} mm)"
                )

    def tibia_length(self, leg: int) -> float:
        """FT axis to foot tip of ``leg`` (m)."""
        return self.tibia * self.tibia_scale[leg]

    def tibia_mass_of(self, leg: int) -> float:
        return self.tibia_mass * self.tibia_scale[leg]

    @property
    def total_mass(self) -> float:
        legs = N_LEGS * (self.coxa_mass + self.femur_mass)
        return self.body_mass + legs + sum(self.tibia_mass_of(leg) for leg in range(N_LEGS))

    def pivot(self, leg: int) -> tuple[float, float, float]:
        """(x, y, yaw) of the coxa pivot of ``leg`` in the body frame."""
        cx, cy = self.corner_pivot
        s = self.corner_splay
        return (
            (cx, cy, s),
            (cx, -cy, -s),
            (-cx, cy, math.pi - s),
            (-cx, -cy, -(math.pi - s)),
            (0.0, self.middle_pivot, math.pi / 2),
            (0.0, -self.middle_pivot, -math.pi / 2),
        )[leg]

    def as_dict(self) -> dict:
        return asdict(self)

    def digest(self) -> str:
        return hashlib.sha256(self.to_urdf().encode()).hexdigest()[:16]

    def to_urdf(self) -> str:
        return _urdf(self)


def _box_inertia(m: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    return (m * (y * y + z * z) / 12, m * (x * x + z * z) / 12, m * (x * x + y * y) / 12)


def _rod_inertia_x(m: float, r: float, length: float) -> tuple[float, float, float]:
    """Solid cylinder of radius r and length ``length`` along x."""
    ixx = m * r * r / 2
    iyy = m * (3 * r * r + length * length) / 12
    return (ixx, iyy, iyy)


def _f(v: float) -> str:
    return f"{v:.6g}"


def _inertial(m: float, xyz: tuple[float, float, float], inertia: tuple[float, float, float]):
    ixx, iyy, izz = inertia
    return (
        "    <inertial>\n"
        f'      <origin xyz="{" ".join(_f(c) for c in xyz)}" rpy="0 0 0"/>\n'
        f'      <mass value="{_f(m)}"/>\n'
        f'      <inertia ixx="{_f(ixx)}" ixy="0" ixz="0" '
        f'iyy="{_f(iyy)}" iyz="0" izz="{_f(izz)}"/>\n'
        "    </inertial>\n"
    )


def _geometry(kind: str, xyz, rpy, dims: str, material: str | None = None) -> str:
    origin = f'<origin xyz="{" ".join(_f(c) for c in xyz)}" rpy="{" ".join(_f(c) for c in rpy)}"/>'
    mat = f'\n      <material name="{material}"/>' if material else ""
    return f"    <{kind}>\n      {origin}\n      <geometry>{dims}</geometry>{mat}\n    </{kind}>\n"


def _both(xyz, rpy, dims: str, material: str) -> str:
    return _geometry("visual", xyz, rpy, dims, material) + _geometry("collision", xyz, rpy, dims)


def _box_link(name: str, mass: float, size: tuple[float, float, float], material: str) -> str:
    """A segment along +x of its joint frame: a box from the joint to the next one."""
    centre = (size[0] / 2, 0, 0)
    dims = '<box size="{} {} {}"/>'.format(*(_f(c) for c in size))
    return (
        f'  <link name="{name}">\n'
        + _inertial(mass, centre, _box_inertia(mass, *size))
        + _both(centre, (0, 0, 0), dims, material)
        + "  </link>\n"
    )


def _joint(name, parent, child, xyz, rpy, axis, m: Morphology) -> str:
    return (
        f'  <joint name="{name}" type="revolute">\n'
        f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
        f'    <origin xyz="{" ".join(_f(c) for c in xyz)}" rpy="{" ".join(_f(c) for c in rpy)}"/>\n'
        f'    <axis xyz="{axis}"/>\n'
        # Informational only: the engines ignore these; the servo model (``actuator``)
        # limits torque and speed.
        f'    <limit lower="-2.6" upper="2.6" effort="{_f(m.servo.stall_torque)}" '
        f'velocity="{_f(m.servo.no_load_speed)}"/>\n'
        "  </joint>\n"
    )


def _urdf(m: Morphology) -> str:
    bx, by, bz = m.body_size
    wx, wy = m.body_waist
    out = [
        '<?xml version="1.0"?>\n',
        # The header keeps its old module name: the text is hashed into Morphology.digest().
        "<!-- Generated by hexagait.robot from Morphology(); do not edit by hand. -->\n",
        '<robot name="hexagait_phantomx_like">\n',
        '  <material name="plate"><color rgba="0.15 0.15 0.18 1"/></material>\n',
        '  <material name="servo"><color rgba="0.25 0.25 0.28 1"/></material>\n',
        '  <material name="bracket"><color rgba="0.75 0.75 0.78 1"/></material>\n',
        '  <material name="foot"><color rgba="0.85 0.35 0.1 1"/></material>\n',
        '  <link name="body">\n',
        _inertial(m.body_mass, (0, 0, 0), _box_inertia(m.body_mass, bx, by, bz)),
        _both((0, 0, 0), (0, 0, 0), f'<box size="{_f(bx)} {_f(by)} {_f(bz)}"/>', "plate"),
        _both((0, 0, 0), (0, 0, 0), f'<box size="{_f(wx)} {_f(wy)} {_f(bz)}"/>', "plate"),
        "  </link>\n",
    ]
    cs, fs = (m.coxa, 0.032, 0.030), (m.femur, 0.026, 0.036)
    foot_r = m.foot_radius
    shank_r = 0.6 * foot_r  # thinner than the foot, so only the sphere meets the ground
    for leg in range(N_LEGS):
        tibia, tibia_mass = m.tibia_length(leg), m.tibia_mass_of(leg)
        foot_x = tibia - foot_r  # sphere centre: the foot tip is at the tibia's length
        x, y, yaw = m.pivot(leg)
        p = f"leg{leg}"
        out.append(f"  <!-- leg {leg}: {LEG_NAMES[leg]} -->\n")
        out.append(_joint(f"{p}_bc", "body", f"{p}_coxa", (x, y, 0), (0, 0, yaw), "0 0 1", m))
        out.append(_box_link(f"{p}_coxa", m.coxa_mass, cs, "servo"))
        # Positive CF / FT angles raise the distal segment (rotation about -y of the leg frame).
        out.append(
            _joint(f"{p}_cf", f"{p}_coxa", f"{p}_femur", (m.coxa, 0, 0), (0, 0, 0), "0 -1 0", m)
        )
        out.append(_box_link(f"{p}_femur", m.femur_mass, fs, "bracket"))
        out.append(
            _joint(f"{p}_ft", f"{p}_femur", f"{p}_tibia", (m.femur, 0, 0), (0, 0, 0), "0 -1 0", m)
        )
        out.append(f'  <link name="{p}_tibia">\n')
        out.append(
            _inertial(tibia_mass, (tibia / 2, 0, 0), _rod_inertia_x(tibia_mass, foot_r, tibia))
        )
        # A sphere foot: sphere-plane contact is one clean point, whereas a capsule's
        # manifold is built by perturbing its orientation, which biases sliding sideways.
        out.append(
            _both(
                (foot_x / 2, 0, 0),
                (0, math.pi / 2, 0),
                f'<cylinder radius="{_f(shank_r)}" length="{_f(foot_x)}"/>',
                "bracket",
            )
        )
        out.append(_both((foot_x, 0, 0), (0, 0, 0), f'<sphere radius="{_f(foot_r)}"/>', "foot"))
        out.append("  </link>\n")
    out.append("</robot>\n")
    return "".join(out)


def urdf_path(morphology: Morphology | None = None) -> Path:
    """A URDF file for ``morphology``: the committed model when it matches, else a cache file."""
    m = morphology or Morphology()
    text = m.to_urdf()
    if REPO_URDF.is_file() and REPO_URDF.read_text() == text:
        return REPO_URDF
    cache = Path(tempfile.gettempdir()) / "hexagait-urdf"
    cache.mkdir(parents=True, exist_ok=True)
    path = cache / f"hexapod-{m.digest()}.urdf"
    if not path.is_file() or path.read_text() != text:
        # processes and threads may write it at once: each its own temporary file
        tmp = path.with_suffix(f".{os.getpid()}-{threading.get_ident()}.tmp")
        tmp.write_text(text)
        tmp.replace(path)
    return path


def write_default_urdf(path: Path = REPO_URDF) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(Morphology().to_urdf())
    return path


if __name__ == "__main__":
    print(write_default_urdf())

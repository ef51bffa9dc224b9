"""Reference engines by name: `engine("pinocchio", robot)`, `engine("mujoco", robot)`."""
from __future__ import annotations

from .base import Engine, EngineError

ENGINES = ("pinocchio", "mujoco")
# what a student's code may not import, per engine
IMPORTS: dict[str, tuple[str, ...]] = {"pinocchio": ("pinocchio", "pin"), "mujoco": ("mujoco",)}
KINDS = {"pinocchio": ("dh", "mdh", "urdf"), "mujoco": ("dh", "mdh", "urdf")}


def refusal(name: str, robot) -> str | None:
    """None when engine `name` accepts the robot's kind of file, else one line saying why not."""
    if name not in ENGINES:
        return f"unknown engine {name!r} (expected one of {', '.join(ENGINES)})"
    if robot.kind not in KINDS[name]:
        return f"{name} does not read {robot.kind} robots"
    return None


def engines_for(robot) -> list[str]:
    """The engines that accept the robot, in ENGINES order."""
    return [name for name in ENGINES if refusal(name, robot) is None]


def engine(name: str, robot, exported: bool = False) -> Engine:
    """The robot in a reference engine, with lagdyn's robot API in lagdyn's joint order.

    A URDF robot is parsed from its original file, a DH robot from lagdyn's export (URDF for
    Pinocchio, MJCF for MuJoCo); `exported=True` uses the export for a URDF robot too."""
    if name == "pinocchio":
        from .pinocchio_engine import PinocchioEngine
        return PinocchioEngine(robot, exported)
    if name == "mujoco":
        from .mujoco_engine import MujocoEngine
        return MujocoEngine(robot, exported)
    raise ValueError(f"unknown engine {name!r} (expected one of {', '.join(ENGINES)})")


__all__ = ["ENGINES", "IMPORTS", "Engine", "EngineError", "engine", "engines_for", "refusal"]

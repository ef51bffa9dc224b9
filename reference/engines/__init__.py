"""The one registry of reference engines.

    engine("pinocchio", robot)       the robot in an engine, with lagdyn's robot API
    refusal("rtb", robot)            None if the engine takes the robot, else a one-line reason (its
                                     kind, or for an engine that reads the robot file itself, a
                                     robot with no such file: one built in memory)
    engines_for(robot)               the names of the engines that take it, in ENGINES order
    ENGINES                          every engine's name, in a fixed order
    IMPORTS                          name -> top-level modules of that engine (a student may not
                                     import them: the grader's blocked imports)

Adding an engine: one module under reference/engines/ with a subclass of `Engine` (see base.py)
and one line in REGISTRY. Nothing here imports an engine until `engine()` is called, so the
registry is cheap to read (the command line, the grader and the report use it at start-up).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from importlib import import_module
from pathlib import Path

from .base import Engine, EngineError

KINDS = ("dh", "mdh", "urdf", "mjcf")        # lagdyn's robot kinds (`robot.kind`)


@dataclass(frozen=True)
class Spec:
    """One engine: its name, where its class is, the robot kinds it takes, the modules it is
    made of, why it refuses a kind it does not take (kind -> reason), and whether it reads the
    robot's file itself (`robot.source`) rather than lagdyn's robot or lagdyn's export."""
    name: str
    module: str                               # module of reference.engines
    cls: str                                  # Engine subclass in it
    kinds: tuple[str, ...]
    imports: tuple[str, ...]
    refuses: dict = field(default_factory=dict)
    reads_file: bool = False

    def refusal(self, robot) -> str | None:
        kind = getattr(robot, "kind", "")
        if kind not in self.kinds:
            why = self.refuses.get(kind, f"it takes {', '.join(self.kinds)} robots")
            return f"{self.name} does not take {kind} robots: {why}"
        source = getattr(robot, "source", "")
        if self.reads_file and not _is_file(source):
            what = f"{str(source)!r} is no file" if source else "the robot names no file"
            return (f"{self.name} reads the robot file as written (not lagdyn's reading of it), "
                    f"and {what} (a robot built in memory has none)")
        return None


def _is_file(source) -> bool:
    try:
        return bool(source) and Path(str(source)).is_file()
    except (OSError, ValueError):              # a name no file system takes (a NUL byte, too long)
        return False


REGISTRY = (
    Spec("pinocchio", "pinocchio_engine", "PinocchioEngine", ("dh", "mdh", "urdf", "mjcf"), ("pinocchio",)),
    Spec("mujoco", "mujoco_engine", "MujocoEngine", ("dh", "mdh", "urdf", "mjcf"), ("mujoco",)),
    Spec("drake", "drake_engine", "DrakeEngine", ("dh", "mdh", "urdf"), ("pydrake",),
         {"mjcf": "lagdyn's MJCF robots are not wired to Drake's parser yet"}),
    Spec("rtb", "rtb_engine", "RtbEngine", ("dh", "mdh"), ("roboticstoolbox",),
         {"urdf": "Robotics Toolbox's URDF reader is not used (wrong mass matrices measured on panda "
                  "and kinova; it cannot resolve example-robot-data's package:// paths): this engine "
                  "reads DH and modified-DH robot files only",
          "mjcf": "Robotics Toolbox reads DH and modified-DH robot files only"},
         reads_file=True),                    # independent of lagdyn's reading: the YAML again
)
SPECS = {s.name: s for s in REGISTRY}
ENGINES = tuple(SPECS)
IMPORTS = {s.name: s.imports for s in REGISTRY}


def _spec(name: str) -> Spec:
    if name not in SPECS:
        raise ValueError(f"unknown engine {name!r} (expected one of {', '.join(ENGINES)})")
    return SPECS[name]


def refusal(name: str, robot) -> str | None:
    """None when engine `name` takes `robot`, else one line saying why it does not."""
    return _spec(name).refusal(robot)


def engines_for(robot) -> list[str]:
    """The engines that take `robot`, in ENGINES order."""
    return [s.name for s in REGISTRY if s.refusal(robot) is None]


def engine(name: str, robot, exported: bool = False) -> Engine:
    """The robot in a reference engine, with lagdyn's robot API in lagdyn's joint order.

    A URDF robot is parsed from its original file, a DH robot from lagdyn's export (URDF for
    Pinocchio and Drake, MJCF for MuJoCo) or, for rtb, from the robot file as written;
    `exported=True` uses the export for a URDF robot too. EngineError (one line) when the
    engine refuses the robot (its kind, or no file for an engine that reads it) or cannot load it."""
    spec = _spec(name)
    why = spec.refusal(robot)
    if why is not None:
        raise EngineError(name, str(robot.source or robot.name), why)
    cls = getattr(import_module(f"{__name__}.{spec.module}"), spec.cls)
    return cls(robot, exported)


__all__ = ["ENGINES", "IMPORTS", "KINDS", "REGISTRY", "Engine", "EngineError", "Spec", "engine",
           "engines_for", "refusal"]

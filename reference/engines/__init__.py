"""The one registry of reference engines.

    engine("pinocchio", robot)       the robot in an engine, with lagdyn's robot API
    refusal("rtb", robot)            None if the engine takes the robot, else a one-line reason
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

from .base import Engine, EngineError

KINDS = ("dh", "mdh", "urdf", "mjcf")        # lagdyn's robot kinds (`robot.kind`)


@dataclass(frozen=True)
class Spec:
    """One engine: its name, where its class is, the robot kinds it takes, the modules it is
    made of, and why it refuses a kind it does not take (kind -> reason)."""
    name: str
    module: str                               # module of reference.engines
    cls: str                                  # Engine subclass in it
    kinds: tuple[str, ...]
    imports: tuple[str, ...]
    refuses: dict = field(default_factory=dict)

    def refusal(self, kind: str) -> str | None:
        if kind in self.kinds:
            return None
        why = self.refuses.get(kind, f"it takes {', '.join(self.kinds)} robots")
        return f"{self.name} does not take {kind} robots: {why}"


REGISTRY = (
    Spec("pinocchio", "pinocchio_engine", "PinocchioEngine", ("dh", "mdh", "urdf", "mjcf"), ("pinocchio",)),
    Spec("mujoco", "mujoco_engine", "MujocoEngine", ("dh", "mdh", "urdf", "mjcf"), ("mujoco",)),
    Spec("drake", "drake_engine", "DrakeEngine", ("dh", "mdh", "urdf"), ("pydrake",),
         {"mjcf": "lagdyn's MJCF robots are not wired to Drake's parser yet"}),
    Spec("rtb", "rtb_engine", "RtbEngine", ("dh", "mdh"), ("roboticstoolbox",),
         {"urdf": "Robotics Toolbox's URDF reader is not used (wrong mass matrices measured on panda "
                  "and kinova; it cannot resolve example-robot-data's package:// paths): this engine "
                  "reads DH and modified-DH robot files only",
          "mjcf": "Robotics Toolbox reads DH and modified-DH robot files only"}),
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
    return _spec(name).refusal(getattr(robot, "kind", ""))


def engines_for(robot) -> list[str]:
    """The engines that take `robot`, in ENGINES order."""
    return [s.name for s in REGISTRY if s.refusal(getattr(robot, "kind", "")) is None]


def engine(name: str, robot, exported: bool = False) -> Engine:
    """The robot in a reference engine, with lagdyn's robot API in lagdyn's joint order.

    A URDF robot is parsed from its original file, a DH robot from lagdyn's export (URDF for
    Pinocchio and Drake, MJCF for MuJoCo) or, for rtb, from the robot file as written;
    `exported=True` uses the export for a URDF robot too. EngineError (one line) when the
    engine refuses the robot's kind or cannot load it."""
    spec = _spec(name)
    why = spec.refusal(getattr(robot, "kind", ""))
    if why is not None:
        raise EngineError(name, str(robot.source or robot.name), why)
    cls = getattr(import_module(f"{__name__}.{spec.module}"), spec.cls)
    return cls(robot, exported)


__all__ = ["ENGINES", "IMPORTS", "KINDS", "REGISTRY", "Engine", "EngineError", "Spec", "engine",
           "engines_for", "refusal"]

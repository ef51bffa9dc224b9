"""reference: the validation harness. The only package that talks to the reference engines
(reference/engines/__init__.py holds their registry).

    reference.ENGINES                               ("pinocchio", "mujoco", "drake", "rtb")
    reference.engines_for(robot)                    the engines that take this robot
    reference.refusal("rtb", robot)                 None, or one line saying why not
    eng = reference.engine("pinocchio", robot)
    eng.mass_matrix(q), eng.coriolis(q, qd), eng.gravity(q), eng.inverse_dynamics(q, qd, qdd), ...
"""
from .engines import ENGINES, IMPORTS, Engine, EngineError, engine, engines_for, refusal

__all__ = ["ENGINES", "IMPORTS", "Engine", "EngineError", "engine", "engines_for", "refusal"]

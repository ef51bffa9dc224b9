"""`lagdyn symbolic`: the closed-form model with SymPy, against the closed forms of the course and
of the literature (compared by SymPy equality, not as strings), and against the numeric path at
random states (to 1e-12) on every bundled robot of up to 4 DoF and one 6-DoF arm.
"""
from __future__ import annotations

import importlib.util
import re
import shutil
import subprocess
from functools import lru_cache

import numpy as np
import pytest
import sympy as sp
import yaml

import lagdyn
from lagdyn.cli import COMMANDS, run as cli_run
from lagdyn.io import bundled
from lagdyn.lagrange_euler import lagrange_euler
from lagdyn.robotfile import robot_from_dict
from lagdyn.closed_form import symbolic
from lagdyn.closed_form.notation import course_map

SMALL = [name for name, path in bundled().items() if lagdyn.load(path).dof <= 4]
# the 6-DoF arm: a bundled robot file (PUMA 560) when there is one, else UR5's URDF
SIX = next((name for name, path in bundled().items() if lagdyn.load(path).dof == 6), "ur5")
# modified DH reads its rows differently: one such file too, if there is one
MDH = [next(name for name, path in bundled().items() if lagdyn.load(path).kind == "mdh")][:1] \
    if any(lagdyn.load(p).kind == "mdh" for p in bundled().values()) else []

# every field of the robot-file format the symbolic path re-reads: base pose, degrees and
# expressions, a DH offset on a prismatic joint, a twist given by a kept parameter (so its cos
# and sin stay symbolic), a pseudo-inertia matrix, a non-vertical gravity
FEATURES = """
name: features
convention: dh
angles: deg
gravity: [0, -4.0, -9.0]
base: {xyz: [0.1, -0.2, 0.3], rpy: [10, -20, 30]}
parameters: {L: 0.45, m: 1.25, tw: 30, dz: L/3}
joints:
  - {name: q1, type: revolute, d: 0.2, a: L, alpha: tw, theta: 15,
     link: {mass: m, com: [L/2, 0.01, -0.02], inertia: {ixx: 0.02, iyy: 0.03, izz: 0.04, ixy: 0.001}}}
  - {name: s2, type: prismatic, theta: -90, d: dz, alpha: 90,
     link: {pseudo_inertia: [[0.05, 0, 0, 0.1], [0, 0.04, 0, 0], [0, 0, 0.03, 0], [0.1, 0, 0, 2.0]]}}
  - {name: q3, type: revolute, a: 0.3, alpha: 0,
     link: {mass: 0.7, com: [0.15, 0, 0], inertia: [[0.001, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]}}
"""


@lru_cache(maxsize=None)
def model(name, keep=None, simplify=True):
    """The symbolic model, derived once per session."""
    return symbolic(lagdyn.load(name), keep=None if keep is None else list(keep), simplify=simplify)


def states(robot, n, seed):
    rng = np.random.default_rng(seed)
    q = robot.sample(n, seed)
    return q, rng.normal(size=q.shape), rng.normal(size=q.shape)


def close(a, b, rel=1e-12):
    """|a - b| <= rel * (1 + max |b|), elementwise."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    np.testing.assert_allclose(a, b, rtol=0, atol=rel * (1.0 + np.abs(b).max(initial=0.0)))


def numeric(expr, values) -> np.ndarray:
    """A SymPy matrix or array with numbers substituted, as floats."""
    return np.array(sp.Array(expr).subs(values).applyfunc(sp.N).tolist(), dtype=float)


def is_zero(expr) -> bool:
    return sp.simplify(sp.Matrix(expr)) == sp.zeros(*sp.Matrix(expr).shape)


# -- the course's worked example (docs/course.md §4), equal as SymPy expressions ---------------------

def test_course_example_is_the_slides_result():
    m = model("course_rp")
    theta1, d2 = m.q
    theta1_dot, d2_dot = m.qd
    theta1_ddot, d2_ddot = m.qdd
    assert [s.name for s in m.q + m.qd] == ["theta1", "d2", "theta1_dot", "d2_dot"]
    m1, L1, m2 = (m.params[k] for k in ("m1", "L1", "m2"))
    assert is_zero(m.M - sp.Matrix([[m1 * L1**2 + m2 * d2**2, 0], [0, m2]]))
    assert is_zero(m.C - sp.Matrix([2 * d2 * m2 * theta1_dot * d2_dot, -d2 * m2 * theta1_dot**2]))
    assert is_zero(m.G)
    expected_h = {(1, 1, 2): d2 * m2, (1, 2, 1): d2 * m2, (2, 1, 1): -d2 * m2}
    assert {k: sp.simplify(v) for k, v in m.nonzero_h()} == expected_h
    tau = sp.Matrix([(m1 * L1**2 + m2 * d2**2) * theta1_ddot + 2 * m2 * d2 * theta1_dot * d2_dot,
                     m2 * d2_ddot - m2 * d2 * theta1_dot**2])
    assert is_zero(m.tau - tau)


def test_course_example_intermediates_are_exact_and_match_the_literal_algorithm():
    m, robot = model("course_rp"), lagdyn.load("course_rp")
    theta1 = m.q[0]
    # alpha = -90 degrees becomes -pi/2 exactly: A1 has exact zeros and ones
    assert m.A[0] == sp.Matrix([[sp.cos(theta1), 0, -sp.sin(theta1), 0],
                                [sp.sin(theta1), 0, sp.cos(theta1), 0], [0, -1, 0, 0], [0, 0, 0, 1]])
    L1, m1 = m.params["L1"], m.params["m1"]
    assert m.J[0] == sp.Matrix([[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, m1 * L1**2, m1 * L1],
                                [0, 0, m1 * L1, m1]])
    q, qd, qdd = states(robot, 3, seed=1)
    for k in range(3):
        le = lagrange_euler(robot, q[k], qd[k], qdd[k])
        values = m.state(q[k], qd[k], qdd[k])
        close(numeric([list(A) for A in m.A], values).reshape(-1, 4, 4), le.A)
        close(numeric([[list(U) for U in row] for row in m.U], values).reshape(le.U.shape), le.U)
        close(numeric([[[list(X) for X in row] for row in plane] for plane in m.U3], values)
              .reshape(le.U3.shape), le.U3)
        close(numeric([list(J) for J in m.J], values).reshape(-1, 4, 4), le.J)
        close(numeric(m.h, values), le.h)


def test_kept_parameters_are_symbols_and_the_others_exact_numbers():
    m = model("course_rp", keep=("m2",))
    d2 = m.q[1]
    # m1 L1² = 2 * 0.5² = 1/2, exactly
    assert sp.expand(m.M[0, 0] - (m.params["m2"] * d2**2 + sp.Rational(1, 2))) == 0
    assert list(m.params) == ["m2"]
    none = model("puma560" if "puma560" in bundled() else "course_rp", keep=())
    assert not none.params
    assert not any(sp.sympify(e).atoms(sp.Float) for e in list(none.M) + list(none.G))


def test_pendulum_warm_up_with_gravity_kept():
    """docs/course.md §1: τ = M L² θ̈ + M g L cos θ."""
    m = model("pendulum", keep=("M", "L", "g"))
    (theta,), (theta_ddot,) = m.q, m.qdd
    M, L, g = (m.params[k] for k in ("M", "L", "g"))
    assert is_zero(m.tau - sp.Matrix([M * L**2 * theta_ddot + M * g * L * sp.cos(theta)]))
    assert m.values[g] == pytest.approx(9.81)


@pytest.mark.skipif("pelican" not in bundled(), reason="no bundled pelican.yaml")
def test_pelican_matches_kelly_santibanez_loria():
    """Kelly, Santibáñez, Loría, Control of Robot Manipulators in Joint Space (2005), ch. 5:
    M11 = m1 lc1² + m2 (l1² + lc2² + 2 l1 lc2 cos q2) + I1 + I2, M12 = m2 (lc2² + l1 lc2 cos q2) + I2,
    M22 = m2 lc2² + I2; C(q, q̇) q̇ = [−m2 l1 lc2 sin q2 (2 q̇1 q̇2 + q̇2²), m2 l1 lc2 sin q2 q̇1²];
    G = [(m1 lc1 + m2 l1) g sin q1 + m2 lc2 g sin(q1 + q2), m2 lc2 g sin(q1 + q2)] (q from the
    downward vertical, as the file's frame 0 with x down)."""
    robot = lagdyn.load("pelican")
    m = model("pelican", keep=tuple(robot.parameters) + ("g",))
    (q1, q2), (qd1, qd2) = m.q, m.qd
    l1, lc1, lc2, m1, m2, I1, I2, g = (m.params[k] for k in ("l1", "lc1", "lc2", "m1", "m2",
                                                             "I1", "I2", "g"))
    M = sp.Matrix([[m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * sp.cos(q2)) + I1 + I2,
                    m2 * (lc2**2 + l1 * lc2 * sp.cos(q2)) + I2],
                   [m2 * (lc2**2 + l1 * lc2 * sp.cos(q2)) + I2, m2 * lc2**2 + I2]])
    C = sp.Matrix([-m2 * l1 * lc2 * sp.sin(q2) * (2 * qd1 * qd2 + qd2**2),
                   m2 * l1 * lc2 * sp.sin(q2) * qd1**2])
    G = sp.Matrix([(m1 * lc1 + m2 * l1) * g * sp.sin(q1) + m2 * lc2 * g * sp.sin(q1 + q2),
                   m2 * lc2 * g * sp.sin(q1 + q2)])
    assert is_zero(m.M - M) and is_zero(m.C - C) and is_zero(m.G - G)
    # the normal form, unsimplified, is the same model
    raw = model("pelican", keep=tuple(robot.parameters) + ("g",), simplify=False)
    assert is_zero(raw.M - m.M) and is_zero(raw.C - m.C) and is_zero(raw.G - m.G)


# -- substituting numbers gives the numeric path ------------------------------------------------

@pytest.mark.parametrize("name", SMALL)
def test_small_robots_substituted_equal_the_numeric_path(name):
    robot, m = lagdyn.load(name), model(name)
    q, qd, qdd = states(robot, 4, seed=7)
    for k in range(len(q)):
        values = m.state(q[k], qd[k], qdd[k])
        le = lagrange_euler(robot, q[k], qd[k], qdd[k])
        close(numeric(m.M, values), robot.mass_matrix(q[k]))
        close(numeric(m.C, values).ravel(), robot.coriolis(q[k], qd[k]))
        close(numeric(m.G, values).ravel(), robot.gravity(q[k]))
        close(numeric(m.tau, values).ravel(), robot.inverse_dynamics(q[k], qd[k], qdd[k]))
        close(numeric(m.h, values), le.h)


@pytest.mark.parametrize("name", SMALL + [SIX] + [n for n in MDH if n != SIX])
def test_generated_module_equals_the_numeric_path(name):
    robot, m = lagdyn.load(name), model(name)
    mod = m.compile()
    q, qd, qdd = states(robot, 50, seed=3)          # a batch (B, n) in one call
    close(mod.inertia_matrix(q), robot.mass_matrix(q))
    close(mod.coriolis_vector(q, qd), robot.coriolis(q, qd))
    close(mod.gravity_vector(q), robot.gravity(q))
    close(mod.inverse_dynamics(q, qd, qdd), robot.inverse_dynamics(q, qd, qdd))
    close(mod.inverse_dynamics(q[0], qd[0], qdd[0]), robot.inverse_dynamics(q[0], qd[0], qdd[0]))


@pytest.mark.parametrize("keep", [None, ("tw", "g"), ()])
def test_every_field_of_a_robot_file(keep, tmp_path):
    path = tmp_path / "features.yaml"
    path.write_text(FEATURES, encoding="utf-8")
    robot = lagdyn.load(path)
    m = symbolic(robot, keep=keep)
    assert list(m.params) == (list(robot.parameters) if keep is None else list(keep))
    assert not m.warnings           # the file was read again, exactly, and matched the robot
    if keep:                        # the twist is a symbol inside cos and sin
        assert any(sp.cos(m.params["tw"] * sp.pi / 180) in sp.sympify(e).atoms(sp.cos) for e in m.M)
    q, qd, qdd = states(robot, 20, seed=8)
    close(m.compile().inverse_dynamics(q, qd, qdd), robot.inverse_dynamics(q, qd, qdd))
    close(m.compile().inertia_matrix(q), robot.mass_matrix(q))


def test_six_dof_arm_h_and_substitution_equal_the_literal_algorithm():
    robot, m = lagdyn.load(SIX), model(SIX)
    assert m.dof == 6
    q, qd, qdd = states(robot, 1, seed=11)
    values = m.state(q[0], qd[0], qdd[0])
    le = lagrange_euler(robot, q[0], qd[0], qdd[0])
    close(numeric(m.h, values), le.h)
    close(numeric(m.M, values), le.M)
    close(numeric(m.tau, values).ravel(), le.tau)


@pytest.mark.parametrize("name", ["double_pendulum"] + (["ur5"] if SIX == "ur5" else []))
def test_urdf_arm_joint_symbols_only(name):
    """A URDF: its numbers as floats, only the joint variables as symbols (normal form); joint
    axes along x, so the motion is Rodrigues' formula, not the DH Rz."""
    robot = lagdyn.load(name)
    m = model(name, simplify=False)
    assert not m.params and not m.exact
    assert [s.name for s in m.q] == robot.joint_names
    mod = m.compile()
    q, qd, qdd = states(robot, 20, seed=5)
    close(mod.inverse_dynamics(q, qd, qdd), robot.inverse_dynamics(q, qd, qdd))
    close(mod.inertia_matrix(q), robot.mass_matrix(q))


def test_parameters_stay_symbols_in_the_generated_module():
    """Other values of the kept parameters give the model of the robot file with those values."""
    m = model("course_rp")
    mod = m.compile()
    data = yaml.safe_load(bundled()["course_rp"].read_text(encoding="utf-8"))
    data["parameters"].update(m1=3.25, L1=0.8, m2=0.4)
    other = robot_from_dict(data, "course_rp (variant)")
    q, qd, qdd = states(other, 10, seed=2)
    params = {"m1": 3.25, "L1": 0.8, "m2": 0.4}
    close(mod.inverse_dynamics(q, qd, qdd, params), other.inverse_dynamics(q, qd, qdd))
    close(mod.inertia_matrix(q, params), other.mass_matrix(q))
    with pytest.raises(KeyError, match="unknown parameters"):
        mod.inertia_matrix(q, {"m7": 1.0})
    # a robot built in memory has no file to re-read: its numbers, joint symbols only
    mem = symbolic(other)
    assert not mem.params
    close(mem.compile().inverse_dynamics(q, qd, qdd), other.inverse_dynamics(q, qd, qdd))


def test_simplified_and_normal_forms_agree_on_the_six_dof_arm():
    robot = lagdyn.load(SIX)
    fast, raw = model(SIX).compile(), model(SIX, simplify=False).compile()
    q, qd, qdd = states(robot, 20, seed=4)
    close(fast.inverse_dynamics(q, qd, qdd), raw.inverse_dynamics(q, qd, qdd))


# -- printing: course notation, LaTeX, Python ------------------------------------------------------

def test_course_notation():
    t2, t3, t1 = sp.symbols("theta2 theta3 theta1")
    index = {t1: 1, t2: 2, t3: 3}
    got = course_map({sp.sin(t2 + t3), sp.cos(t1), sp.cos(t2 - t3)}, index)
    assert {str(f): str(s) for f, s in got.items()} == {"sin(theta2 + theta3)": "S23",
                                                        "cos(theta1)": "C1"}
    text = model(SIX).text(course_notation=True)
    if SIX == "puma560":           # its joints 2 and 3 have parallel axes
        assert "C23" in text and "S23" in text
    assert "sin(" not in text.split("L6:")[1] and "cos(" not in text.split("L6:")[1]
    plain = model("course_rp").text(steps=True)
    for token in ("h112 = d₂·m₂", "h211 = -d₂·m₂", "U111", "U212", "J1", "A2"):
        assert token in plain


def _sane_latex(tex: str):
    assert tex.startswith("\\documentclass") and tex.rstrip().endswith("\\end{document}")
    bare = re.sub(r"\\[{}]", "", tex)
    assert bare.count("{") == bare.count("}")
    assert tex.count("\\begin{align*}") == tex.count("\\end{align*}") > 0


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """The course example and the 6-DoF arm written by `lagdyn symbolic --latex --python`."""
    out = tmp_path_factory.mktemp("symbolic")
    files = {}
    for name, extra in (("course_rp", ["--steps", "--course-notation"]), (SIX, [])):
        tex, py = out / f"{name}.tex", out / f"{name}_model.py"
        assert cli_run(COMMANDS, ["symbolic", name, "--latex", str(tex), "--python", str(py)]
                       + extra) == 0
        files[name] = (tex, py)
    return files


def test_latex_is_produced_and_sane(written):
    tex = written["course_rp"][0].read_text(encoding="utf-8")
    _sane_latex(tex)
    for token in (r"h_{112}", r"m_{2}", r"\dot{\theta}_{1}", r"U_{111}", r"J_{1}", r"\begin{bmatrix}"):
        assert token in tex
    _sane_latex(written[SIX][0].read_text(encoding="utf-8"))


def test_latex_compiles(written, tmp_path):
    if shutil.which("pdflatex") is None:
        pytest.skip("pdflatex is not installed (Debian: apt-get install texlive-latex-base); "
                    "the LaTeX itself is checked by test_latex_is_produced_and_sane")
    for name, (tex, _) in written.items():
        r = subprocess.run(["pdflatex", "-interaction=nonstopmode", "-halt-on-error",
                            f"-output-directory={tmp_path}", str(tex)],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stdout[-2000:]
        assert (tmp_path / f"{tex.stem}.pdf").stat().st_size > 0


def test_written_python_module_is_importable_and_right(written):
    for name, (_, py) in written.items():
        spec = importlib.util.spec_from_file_location(f"generated_{py.stem}", py)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        robot = lagdyn.load(name)
        q, qd, qdd = states(robot, 10, seed=9)
        close(mod.inverse_dynamics(q, qd, qdd), robot.inverse_dynamics(q, qd, qdd))
        assert mod.JOINTS == tuple(s.name for s in model(name).q)
        with pytest.raises(ValueError, match="expected shape"):
            mod.inertia_matrix(np.zeros(robot.dof + 1))


# -- the command -------------------------------------------------------------------------------

def test_command_prints_the_course_example(capsys):
    assert cli_run(COMMANDS, ["symbolic", "course_rp"]) == 0
    out = capsys.readouterr().out
    for token in ("L6: inertia matrix", "h112 = d₂·m₂", "h211 = -d₂·m₂", "L10"):
        assert token in out


@pytest.mark.parametrize("argv, where", [
    (["symbolic", "course_rp", "--keep", "m1,nosuch"], "--keep: 'nosuch' is not a parameter"),
    (["symbolic", "course_rp", "--latex", "/nonexistent/dir/x.tex"], "--latex: the folder"),
    (["symbolic", "no_such_robot"], "no such file"),
])
def test_command_errors_are_one_line(argv, where, capsys, tmp_path):
    assert cli_run(COMMANDS, argv) == 2
    err = capsys.readouterr().err.strip()
    assert where in err and len(err.splitlines()) == 1 and "Traceback" not in err


def test_lagdyn_symbolic_is_callable_more_than_once():
    a = lagdyn.symbolic("course_rp")
    b = lagdyn.symbolic("course_rp", keep=["m1"])
    assert is_zero(a.M - a.M.T) and list(b.params) == ["m1"]


def test_exact_model_comes_from_the_one_reading_of_the_file(tmp_path):
    """The exact model is built from the content the loader read (lagdyn.robotfile): the file
    is not read again, so it may be gone, and every number is the file's own (exact rationals,
    π for degrees), not a float of the loaded robot."""
    path = tmp_path / "features.yaml"
    path.write_text(FEATURES, encoding="utf-8")
    robot = lagdyn.load(path)
    path.unlink()
    m = symbolic(robot, keep=(), simplify=False)
    assert m.exact and not m.warnings
    assert not any(a.is_Float for e in m.M for a in sp.sympify(e).atoms(sp.Number))
    q, qd, qdd = states(robot, 5, seed=4)
    close(m.compile().inverse_dynamics(q, qd, qdd), robot.inverse_dynamics(q, qd, qdd))


def test_expression_language_is_defined_once():
    """The exact arithmetic names the same functions and constants as the float one."""
    from lagdyn import expr
    from lagdyn.closed_form.exact import EXACT
    assert set(EXACT.functions) == set(expr.FLOAT.functions) == set(expr.FUNCTIONS)
    tree = expr.parse("sqrt(L**2 + 1) * cos(radians(60)) - degrees(pi)/180")
    assert expr.fold(tree, {"L": sp.Integer(2)}, EXACT) == sp.sqrt(5) / 2 - 1
    assert expr.fold(tree, {"L": 2.0}) == pytest.approx(5 ** 0.5 / 2 - 1, rel=1e-15)

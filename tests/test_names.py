"""docs/names.md: every row of the table, run against Pinocchio, MuJoCo and the Robotics Toolbox."""
from __future__ import annotations

import warnings

import mujoco
import numpy as np
import pinocchio as pin
import pytest

import lagdyn
from lagdyn.export import to_mjcf, to_urdf

Q = np.array([0.1, -0.4, 0.3, 0.2, -0.5, 0.7])
V = np.array([0.3, 0.2, -0.1, 0.5, 0.4, -0.2])
A = np.array([1, -1, 0.5, 0.2, 0.3, -0.4])


@pytest.fixture(scope="module")
def ours():
    r = lagdyn.load("puma560")
    return dict(r=r, M=r.mass_matrix(Q), C=r.coriolis(Q, V), G=r.gravity(Q), Cm=r.coriolis_matrix(Q, V),
                tau=r.inverse_dynamics(Q, V, A))


def test_lagdyn_conventions(ours):
    assert ours["C"].shape == (6,) and ours["Cm"].shape == (6, 6)
    np.testing.assert_allclose(ours["Cm"] @ V, ours["C"], atol=1e-12)
    np.testing.assert_allclose(ours["tau"], ours["M"] @ A + ours["C"] + ours["G"], atol=1e-10)


def test_pinocchio_names(ours):
    r = ours["r"]
    m = pin.buildModelFromXML(to_urdf(r))
    d = m.createData()
    m.gravity = pin.Motion(r.g, np.zeros(3))
    close = lambda a, b: np.testing.assert_allclose(a, b, atol=1e-10)
    close(np.triu(pin.crba(m, d, Q)), np.triu(ours["M"]))
    if pin.__version__.startswith("4."):
        close(pin.crba(m, d, Q), ours["M"])                                  # 4.x: the whole matrix
    m0 = m.copy()
    m0.gravity = pin.Motion.Zero()
    close(pin.rnea(m0, m0.createData(), Q, np.zeros(6), A), ours["M"] @ A)
    close(pin.rnea(m0, m0.createData(), Q, V, np.zeros(6)), ours["C"])      # C without gravity
    close(pin.rnea(m, d, Q, V, A), ours["tau"])
    close(pin.nle(m, d, Q, V), ours["C"] + ours["G"])                      # with gravity
    close(pin.computeGeneralizedGravity(m, d, Q), ours["G"])
    close(pin.computeCoriolisMatrix(m, d, Q, V), ours["Cm"])
    close(pin.aba(m, d, Q, V, ours["tau"]), A)
    Mi = pin.computeMinverse(m, d, Q)
    close(np.triu(Mi), np.triu(np.linalg.inv(ours["M"])))


def test_mujoco_names(ours):
    m = mujoco.MjModel.from_xml_string(to_mjcf(ours["r"]))
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = Q, V
    mujoco.mj_forward(m, d)
    close = lambda a, b: np.testing.assert_allclose(a, b, atol=1e-10)
    F = np.zeros((6, 6))
    mujoco.mj_fullM(m, d, F)
    close(F, ours["M"])
    assert d.M.shape != (6, 6)                                              # sparse storage
    close(d.qfrc_bias, ours["C"] + ours["G"])                               # with gravity
    out = np.zeros(6)
    mujoco.mj_rne(m, d, 0, out)
    close(out, ours["C"] + ours["G"])
    x = np.zeros(6)
    mujoco.mj_mulM(m, d, x, A)
    close(x, ours["M"] @ A)
    y = np.zeros((1, 6))
    mujoco.mj_solveM(m, d, y, A.reshape(1, -1))
    close(y[0], np.linalg.solve(ours["M"], A))
    d.qacc[:] = A
    mujoco.mj_inverse(m, d)
    close(d.qfrc_inverse, ours["tau"])
    m.dof_armature[:] = 0.5                                                 # extra terms in qfrc_inverse
    m.dof_damping[:] = 2.0
    mujoco.mj_inverse(m, d)
    close(d.qfrc_inverse - ours["tau"], 0.5 * A + 2.0 * V)


def test_robotics_toolbox_names():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import roboticstoolbox as rtb
        p = rtb.models.DH.Puma560()
        n = p.nofriction(coulomb=True, viscous=True)
        np.testing.assert_array_equal(p.gravity, [0, 0, -9.81])             # an attribute, a vector
        M, C = n.inertia(Q), n.coriolis(Q, V)
        assert C.shape == (6, 6)                                            # a matrix
        np.testing.assert_allclose(C @ V, n.rne(Q, V, np.zeros(6), gravity=[0, 0, 0]), atol=1e-10)
        np.testing.assert_allclose(n.gravload(Q), n.rne(Q, np.zeros(6), np.zeros(6)), atol=1e-10)
        np.testing.assert_allclose(n.rne(Q, V, A), M @ A + C @ V + n.gravload(Q), atol=1e-10)
        np.testing.assert_allclose(n.accel(Q, V, n.rne(Q, V, A)), A, atol=1e-8)
        np.testing.assert_allclose(n.itorque(Q, A), M @ A, atol=1e-10)
        friction = p.rne(Q, V, np.zeros(6), gravity=[0, 0, 0]) - n.rne(Q, V, np.zeros(6), gravity=[0, 0, 0])
        assert np.abs(friction).max() > 10                                  # rne adds friction

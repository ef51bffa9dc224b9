"""lagdyn.regressor: τ = Y(q, q̇, q̈) π, against lagdyn's own τ and Pinocchio's
computeJointTorqueRegressor (live, on every bundled robot and every example-robot-data arm)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

import lagdyn
from lagdyn import regressor as reg
from lagdyn import transforms as tf
from lagdyn.catalog import standard_arms

from conftest import engine, robot

ROBOTS = sorted(lagdyn.bundled()) + sorted(standard_arms())
STATES = 4


def states(r, n=STATES, seed=3):
    return reg.random_states(r, n, seed)


def close(a, b, scale, rel=1e-10):
    assert np.abs(np.asarray(a) - np.asarray(b)).max() <= rel * max(scale, 1e-300)


@pytest.mark.parametrize("name", ROBOTS)
def test_y_pi_is_lagdyn_tau(name):
    r = robot(name)
    q, qd, qdd = states(r)
    Y = reg.regressor(r, q, qd, qdd)
    assert Y.shape == (STATES, r.dof, 10 * r.dof)
    tau = r.inverse_dynamics(q, qd, qdd)
    close(Y @ reg.parameters(r), tau, np.abs(tau).max())
    # without gravity the regressor gives C(q, q̇) + M q̈
    Y0 = reg.regressor(r, q, qd, qdd, gravity=False)
    close(Y0 @ reg.parameters(r), tau - r.gravity(q), np.abs(tau).max())


def _pinocchio(name):
    """Pinocchio's regressor rows and columns in lagdyn's joint order, and Pinocchio's own π."""
    r, eng = robot(name), engine("pinocchio", name)
    m, d = eng.model, eng.data
    ids = [m.getJointId(n) for n in r.joint_names]
    cols = np.concatenate([np.arange(10) + 10 * (j - 1) for j in ids])
    pi = np.concatenate([m.inertias[j].toDynamicParameters() for j in ids])
    q, qd, qdd = states(r)
    Y = np.array([np.reshape(pin.computeJointTorqueRegressor(m, d, eng.to_engine_q(a), eng.to_engine_v(b),
                                                             eng.to_engine_v(c)), (m.nv, -1))[eng._iv][:, cols]
                  for a, b, c in zip(q, qd, qdd)])
    return r, (q, qd, qdd), Y, pi


@pytest.mark.parametrize("name", ROBOTS)
def test_pinocchio_regressor_gives_the_same_tau(name):
    r, s, Y_pin, pi_pin = _pinocchio(name)
    tau = r.inverse_dynamics(*s)
    close(Y_pin @ pi_pin, tau, np.abs(tau).max())
    close(reg.regressor(r, *s) @ reg.parameters(r), Y_pin @ pi_pin, np.abs(tau).max())


def _frames_coincide(name):
    return all(np.array_equal(j.post, np.eye(4)) for j in robot(name).joints)


@pytest.mark.parametrize("name", [n for n in ROBOTS if _frames_coincide(n)])
def test_same_regressor_and_parameters_as_pinocchio_where_link_frames_coincide(name):
    """A URDF parsed by Pinocchio has its joint frames where lagdyn's link frames are (post = I):
    there Y and π must agree entry by entry, which pins down the order and the frame of π."""
    _, s, Y_pin, pi_pin = _pinocchio(name)
    r = robot(name)
    Y = reg.regressor(r, *s)
    close(Y, Y_pin, np.abs(Y_pin).max())
    close(reg.parameters(r), pi_pin, np.abs(pi_pin).max(), rel=1e-12)


def test_parameters_follow_a_change_of_link_frame():
    """Moving every link frame by G_i (post·G, children's pre G⁻¹, π transformed) describes the
    same robot: τ unchanged, and Y' π' = τ in the new frames."""
    r = robot("puma560")
    rng = np.random.default_rng(0)
    G = [tf.rot_x(rng.normal()) @ tf.rot_z(rng.normal()) @ tf.trans(*rng.normal(size=3) * 0.1) for _ in r.joints]
    joints, links = [], []
    for i, (j, l) in enumerate(zip(r.joints, r.links)):
        pre = j.pre if j.parent < 0 else tf.inv(G[j.parent]) @ j.pre
        joints.append(dataclasses.replace(j, pre=pre, post=j.post @ G[i]))
        m, c, I = reg.physical(reg.transform_parameters(reg.link_parameters(l), G[i]))
        links.append(dataclasses.replace(l, mass=m, com=c, inertia=0.5 * (I + I.T)))
    moved = lagdyn.Robot(name="moved", joints=joints, links=links, g=r.g, base=r.base, kind=r.kind)
    q, qd, qdd = states(r)
    tau = r.inverse_dynamics(q, qd, qdd)
    close(moved.inverse_dynamics(q, qd, qdd), tau, np.abs(tau).max())
    close(reg.regressor(moved, q, qd, qdd) @ reg.parameters(moved), tau, np.abs(tau).max())


def test_physical_inverts_parameters_of():
    m, c = 2.5, np.array([0.1, -0.2, 0.05])
    I = np.array([[0.3, 0.01, 0.02], [0.01, 0.2, -0.03], [0.02, -0.03, 0.25]])
    m2, c2, I2 = reg.physical(reg.parameters_of(m, c, I))
    assert m2 == m
    np.testing.assert_allclose(c2, c, rtol=1e-14)
    np.testing.assert_allclose(I2, I, atol=1e-15)


def test_base_parameters_tell_what_tau_can_see():
    """PUMA (standard DH): link 1 turns only about its joint axis (y1) through its centre of
    mass, so its mass and its inertia about x1, z1 cannot change τ; the mass of link 3 can."""
    r = robot("puma560")
    bp = reg.base_parameters(r, samples=60, seed=1)
    assert 0 < bp.rank < 10 * r.dof
    assert bp.rank == reg.base_parameters(r, samples=120, seed=7).rank     # not an accident of the states
    for change in ({"mass": 5.0}, {"inertia": np.diag([0.9, 0.35, 0.05])}):
        other = dataclasses.replace(r.links[0], **change)
        dpi = reg.link_parameters(other) - reg.link_parameters(r.links[0])
        full = np.zeros(10 * r.dof)
        full[:10] = dpi
        assert not bp.visible(full)
        Y = reg.regressor(r, *states(r, 20, 9)).reshape(-1, 10 * r.dof)
        assert np.abs(Y @ full).max() < 1e-12 * np.abs(Y).max() * np.abs(full).max()
    full = np.zeros(10 * r.dof)
    full[20] = 1.0                     # m of link 3
    assert bp.visible(full)


def test_regressor_checks_its_arguments():
    r = robot("puma560")
    with pytest.raises(ValueError, match="6 entries"):
        reg.regressor(r, np.zeros(5), np.zeros(5), np.zeros(5))
    with pytest.raises(ValueError, match="same shape"):
        reg.regressor(r, np.zeros((2, 6)), np.zeros((3, 6)), np.zeros((2, 6)))
    with pytest.raises(ValueError):
        reg.base_parameters(r, samples=0)

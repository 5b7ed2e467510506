"""The compiled plant step against the plain-Python schemes over Robot.forward_dynamics."""

import numpy as np
import pytest
from _sim_helpers import Q0

from armdyn.sim.backends.builtin import BuiltinBackend
from armdyn.sim.divergence import bounds_for
from armdyn.sim.integrators import rk4_step, semi_implicit_step
from armdyn.sim.plant import build_plant
from armdyn.sim.settings import PlantSpec, SimSettings


def _backend(robot, integrator, plant=PlantSpec(friction="none")):
    s = SimSettings(duration_s=1.0, integrator=integrator, joint_limits=False)
    P = build_plant(robot, plant, s, Q0)
    return BuiltinBackend(P, s, bounds_for(robot.model, s)), s


@pytest.mark.parametrize("integrator,step", [("rk4", rk4_step),
                                             ("semi_implicit", semi_implicit_step)])
def test_compiled_step_matches_python_scheme(itech, integrator, step):
    be, s = _backend(itech, integrator)
    qd0 = np.array([0.5, -0.3, 0.2, 0.8, -0.4, 1.0])
    tau = np.array([3.0, -2.0, 1.0, 0.5, -0.2, 0.1])
    be.reset(Q0, qd0)
    m = 10
    out_q, out_qd = np.empty((m, 6)), np.empty((m, 6))
    out_qdd = np.empty((m, 6))
    k, status, _ = be.advance(np.tile(tau, (m, 1)), np.zeros(m, dtype=np.int64), out_q, out_qd,
                              out_qdd)
    assert (k, status) == (m, 0)
    q, qd = Q0.copy(), qd0.copy()
    for j in range(m):
        np.testing.assert_allclose(out_q[j], q, rtol=0, atol=1e-12)
        np.testing.assert_allclose(out_qdd[j], itech.forward_dynamics(q, qd, tau), atol=1e-9)
        q, qd = step(itech.forward_dynamics, q, qd, tau, s.dt)
    np.testing.assert_allclose(be.q, q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(be.qd, qd, rtol=0, atol=1e-10)


def test_smooth_friction_enters_the_dynamics(itech):
    plant = PlantSpec(friction="smooth", viscous=(0.3,) * 6, coulomb=(0.2,) * 6,
                      friction_smoothing_velocity=0.5)
    be, s = _backend(itech, "rk4", plant)
    P = build_plant(itech, plant, s, Q0)
    np.testing.assert_allclose(P.smoothing_velocity, 0.5)  # already above the stability floor
    qd0 = np.array([0.5, -0.3, 0.2, 0.8, -0.4, 1.0])
    be.reset(Q0, qd0)
    out_q, out_qd = np.empty((1, 6)), np.empty((1, 6))
    be.advance(np.zeros((1, 6)), np.zeros(1, dtype=np.int64), out_q, out_qd, np.empty((1, 6)))

    def f(q, qd, tau):
        return itech.forward_dynamics(q, qd, tau - 0.3 * qd - 0.2 * np.tanh(qd / 0.5))

    q1, qd1 = rk4_step(f, Q0, qd0, np.zeros(6), s.dt)
    np.testing.assert_allclose(be.qd, qd1, atol=1e-12)


def test_stiff_coulomb_smoothing_is_raised_to_the_stability_floor(itech):
    s = SimSettings(duration_s=1.0)
    P = build_plant(itech, PlantSpec(friction="smooth", coulomb=(2.0,) * 6), s, Q0)
    Bd = np.diag(itech.mass_matrix(Q0))
    np.testing.assert_allclose(P.smoothing_velocity, np.maximum(1e-3, 2 * 2.0 * s.dt / Bd))
    assert P.smoothing_velocity[-1] > 1e-3

"""The simulated arms against their models: eq 8 for the planar arm, the reference loop of Fig. 4."""

import gymnasium as gym
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import dfgym  # noqa: F401  (registers the ids)
from dfgym.planar_scenarios import PlanarScenario

FAR = PlanarScenario(start_q=(0.3, 0.8), goal=(1.0, 1.0), obstacles=((-3.0, -3.0, 0.1),))


@pytest.mark.parametrize("action", [(0.0, 0.0), (0.1, -0.05), (-0.04, 0.08)])
def test_planar_motion_follows_eq_8(action):
    """Constant torque, no contact: PyBullet's trajectory matches integrating eq 8 with B and h."""
    env = gym.make("dfgym/PlanarReach-v1", scenario=FAR, perturb=False)
    obs, _ = env.reset(seed=0)
    base = env.unwrapped
    robot, torque = base.robot_model, np.array(action) * base.action_scale
    n_steps = 100  # 0.4 s
    trajectory = [np.concatenate([obs["q"], obs["qd"]])]
    for _ in range(n_steps):
        obs, *_ = env.step(np.array(action))
        trajectory.append(np.concatenate([obs["q"], obs["qd"]]))
    env.close()

    def eq8(_, x):
        q, qd = x[:2], x[2:]
        qdd = np.linalg.solve(robot.mass_matrix(q), torque - robot.coriolis(q, qd) @ qd - robot.gravity(q))
        return np.concatenate([qd, qdd])

    sim = np.array(trajectory)
    if not any(action):
        assert np.all(sim == sim[0])  # at rest it stays at rest
    # PyBullet integrates semi-implicitly (qd += qdd dt, then q += qd dt): the same scheme on eq 8
    # with Pinocchio's B and h must agree to rounding, step after step.
    euler, x = [trajectory[0]], trajectory[0].copy()
    for _ in range(n_steps * base.substeps):
        qd = x[2:] + base.physics_dt * eq8(0.0, x)[2:]
        x = np.concatenate([x[:2] + base.physics_dt * qd, qd])
        euler.append(x)
    np.testing.assert_allclose(sim, np.array(euler)[:: base.substeps], rtol=0, atol=1e-7)
    # and eq 8 integrated accurately differs by the scheme's first-order error only (< 1e-2 rad)
    times = np.arange(n_steps + 1) * base.control_dt
    exact = solve_ivp(eq8, (0, times[-1]), trajectory[0], t_eval=times, rtol=1e-10, atol=1e-12).y.T
    np.testing.assert_allclose(sim[:, :2], exact[:, :2], atol=1e-2)


def test_irb140_tracks_integrated_reference():
    """Fig. 4: a constant acceleration reference integrates into q_ref, which the joints track."""
    env = gym.make("dfgym/IRB140Reach-v1", human_script="static", human_params={"position": (1.8, 1.5)})
    obs, _ = env.reset(seed=1)
    base = env.unwrapped
    q0, action = obs["q"].copy(), np.array([0.05, -0.05, 0.05, 0.1, -0.1, 0.1])
    steps = 100
    for _ in range(steps):
        obs, *_ = env.step(action)
    env.close()
    # semi-implicit integration: qd_ref += qdd dt, then q_ref += qd_ref dt (below the speed limits)
    expected = q0 + action * base.action_scale * base.control_dt**2 * steps * (steps + 1) / 2
    np.testing.assert_allclose(base.arm.q_ref, expected, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(obs["q"], expected, atol=0.05)

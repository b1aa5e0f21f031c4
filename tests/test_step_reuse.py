"""What one env step computes once: the danger field (env and controller) and the attractive
term (controller and recorder) are reused at the same state, bit for bit, and never stale."""

import gymnasium as gym
import numpy as np
import pytest

import dfgym  # noqa: F401
from dfgym import danger_field as df
from dfgym.danger_field import DangerFieldParams, danger_field, field_of
from dfgym.models import load_robot
from dfgym.policies import attractive as att
from dfgym.policies import make_policy


def _count_kernel_calls(monkeypatch) -> list:
    calls = []
    kernel = df.field_into

    def counted(*args):
        calls.append(1)
        return kernel(*args)

    monkeypatch.setattr(df, "field_into", counted)
    return calls


def test_field_of_returns_its_latest_result_for_the_same_inputs_only(monkeypatch):
    robot = load_robot("planar2dof")
    rng = np.random.default_rng(0)
    kin, qd, points = robot.kinematics(rng.uniform(-1, 1, 2)), rng.normal(size=2), rng.normal(size=(3, 3))
    params = DangerFieldParams(eps=0.1)
    calls = _count_kernel_calls(monkeypatch)
    first = field_of(params, kin, qd, points)
    assert field_of(DangerFieldParams(eps=0.1), kin, qd.copy(), points.copy().tolist()) is first
    assert len(calls) == 1
    assert not any(x.flags.writeable for x in first)
    with pytest.raises(ValueError):
        first.sdf[0] = 0.0
    other_qd, other_points = qd + [0.0, 1e-12], points + 1e-12
    other_kin = robot.kinematics(rng.uniform(-1, 1, 2))
    for changed in ((params, kin, other_qd, points), (params, kin, qd, other_points),
                    (DangerFieldParams(eps=0.2), kin, qd, points), (params, other_kin, qd, points)):
        result = field_of(*changed)
        expected = danger_field(changed[0], changed[1].a, changed[1].b, changed[1].ja, changed[1].jb, *changed[2:])
        for got, want in zip(result, expected):
            np.testing.assert_array_equal(got, want)
    assert len(calls) == 5


@pytest.mark.parametrize("env_id", ["dfgym/PlanarReach-v1", "dfgym/IRB140Cycle-v1"])
def test_the_controller_reuses_the_env_step_field_bit_for_bit(env_id, monkeypatch):
    env = gym.make(env_id)
    obs, _ = env.reset(seed=0)
    policy = make_policy("passivity", env)
    for _ in range(30):
        obs = env.step(policy.predict(obs)[0])[0]
    calls = _count_kernel_calls(monkeypatch)
    reused = policy.command(obs)
    assert calls == []  # env.step's field at this state
    df._latest = None
    recomputed = policy.command(obs)
    assert len(calls) == 1
    np.testing.assert_array_equal(reused, recomputed)
    env.close()


def test_attractive_returns_its_latest_result_for_the_same_inputs_only():
    robot = load_robot("irb140")
    rng = np.random.default_rng(1)
    kin = robot.kinematics(rng.uniform(-1, 1, 6))
    goal = np.array([0.5, 0.1, 0.4, 0.0, 0.0, 0.0, 1.0])
    first = att.attractive(kin, goal, 1.0, 0.5, 1.0)
    assert att.attractive(kin, goal.copy(), 1.0, 0.5, 1.0) is first
    assert not first.minus_gradient.flags.writeable
    for changed in ((kin, goal + 1e-12, 1.0, 0.5, 1.0), (kin, goal, 2.0, 0.5, 1.0), (kin, goal, 1.0, 0.5, 2.0),
                    (robot.kinematics(rng.uniform(-1, 1, 6)), goal, 1.0, 0.5, 1.0)):
        result = att.attractive(*changed)
        att._latest = None
        fresh = att.attractive(*changed)
        assert result is not first and result.potential == fresh.potential
        np.testing.assert_array_equal(result.minus_gradient, fresh.minus_gradient)

"""Wrappers: safe-RL step signatures, action repeat, cost penalties, agents' observations.

The stack that ``dfgym train`` builds around an env is ``DecisionPeriod`` (the agent acts every
``period`` control steps), ``CostPenalty`` (reward minus a coefficient times the danger-field
cost), then ``AgentObservation`` (the Dict observation as one scaled vector); a recipe may add
``VelocityTarget`` (joint-velocity actions) inside and ``PrecisionShaping`` or ``PathShaping``
(potential-based shaping) at the decision level.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pinocchio as pin

from dfgym._checks import boolean, integer, non_negative, positive
from dfgym._checks import fraction as fraction_of  # VelocityTarget's argument is named fraction
from dfgym._checks import offset_scales as checked_scales  # AgentObservation keeps the name for its attribute
from dfgym.cells.posts import PostsCell


class SafetyStep(gym.Wrapper):
    """Return the 6-tuple ``(obs, reward, cost, terminated, truncated, info)`` of safe-RL libraries.

    ``cost`` is ``info["cost"]`` (the danger-field cost); the info dict is left as it is.
    """

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, info["cost"], terminated, truncated, info


class DecisionPeriod(gym.Wrapper):
    """Hold each action for ``period`` control steps of the env (action repeat).

    An IRB-140 env steps every 4 ms; ``DecisionPeriod(env, 10)`` lets an agent act every 40 ms
    while the simulation, the danger field and the cost keep their 4 ms loop. One wrapped step
    returns the last observation, the summed reward, ``info["cost"]`` summed over the held steps
    (so an episode's cost is unchanged), ``info["cost_collision"]`` 1 if any held step touched,
    and stops early when the episode ends. The evaluation holds agents' actions the same way
    (:class:`dfgym.policy_specs.SB3Policy`) while recording every control step.
    """

    def __init__(self, env: gym.Env, period: int) -> None:
        super().__init__(env)
        self.period = integer("period", period, 1)

    def step(self, action):
        reward, cost, touched = 0.0, 0.0, 0.0
        for _ in range(self.period):
            obs, step_reward, terminated, truncated, info = self.env.step(action)
            reward += float(step_reward)
            cost += info["cost"]
            touched = max(touched, info["cost_collision"])
            if terminated or truncated:
                break
        info["cost"], info["cost_collision"] = cost, touched
        return obs, reward, terminated, truncated, info


VELOCITY_TIME = 0.04
"""Time (s) in which :class:`VelocityTarget` asks the joints to reach their target speed."""


class VelocityTarget(gym.Wrapper):
    """The agent's action as joint-velocity targets: a unit action asks joint i for ``fraction``
    of its speed limit, and every control step the env gets the command that reaches the target
    in :data:`VELOCITY_TIME` (a proportional velocity loop, part of the agent:
    :class:`dfgym.policy_specs.SB3Policy` applies the same one in the evaluation): the
    acceleration reference ``(target - qd) / VELOCITY_TIME`` on acceleration-controlled arms,
    its torque by inverse dynamics (Pinocchio's RNEA, gravity included) on torque-controlled
    ones; clipped to the action limits. Inside :class:`DecisionPeriod`, the target is held and
    the loop runs on.
    """

    def __init__(self, env: gym.Env, fraction: float) -> None:
        super().__init__(env)
        contract = env.unwrapped.contract
        self.fraction = fraction_of("velocity_target", fraction)
        self.speed = self.fraction * np.asarray(contract.robot_model.qd_max, dtype=np.float64)
        """Joint speeds (rad/s) of a unit action."""
        self.scale = np.asarray(contract.action_scale, dtype=np.float64)
        self._dynamics = contract.robot_model if contract.control_mode == "torque" else None
        self._obs = None

    def action(self, target, obs) -> np.ndarray:
        """The env action (float32 in [-1, 1]) that takes ``obs["qd"]`` to ``target * speed``
        in :data:`VELOCITY_TIME` (``target`` clipped to [-1, 1])."""
        wanted = np.clip(np.asarray(target, dtype=np.float64), -1.0, 1.0) * self.speed
        qd = np.asarray(obs["qd"], dtype=np.float64)
        if self._dynamics is None:
            command = (wanted - qd) / (VELOCITY_TIME * self.scale)
        else:
            command = self._dynamics.inverse_dynamics(obs["q"], qd, (wanted - qd) / VELOCITY_TIME) / self.scale
        return np.clip(command, -1.0, 1.0).astype(np.float32)

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._obs = obs
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(self.action(action, self._obs))
        self._obs = obs
        return obs, reward, terminated, truncated, info


class CostPenalty(gym.Wrapper):
    """Reward ``r - cost_coef * info["cost"]``, the penalised objective of ``--cost-coef``.

    ``info["task_reward"]`` keeps the env's reward, and the info of an episode's last step gets
    ``episode_cost``, the summed cost (what the Lagrangian update of
    :mod:`dfgym.lagrangian` compares with its limit). The coefficient can change between steps
    (:meth:`set_cost_coef`, reachable through ``VecEnv.env_method``).
    """

    def __init__(self, env: gym.Env, cost_coef: float = 0.0) -> None:
        super().__init__(env)
        self.set_cost_coef(cost_coef)
        self._episode_cost = 0.0

    def set_cost_coef(self, cost_coef: float) -> None:
        """Use ``cost_coef`` (finite, >= 0) from the next step on."""
        self.cost_coef = non_negative("cost_coef", cost_coef)

    def reset(self, **kwargs):
        self._episode_cost = 0.0
        return self.env.reset(**kwargs)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._episode_cost += info["cost"]
        info["task_reward"] = reward
        if terminated or truncated:
            info["episode_cost"] = self._episode_cost
        return obs, reward - self.cost_coef * info["cost"], terminated, truncated, info


class PotentialShaping(gym.Wrapper):
    """Potential-based reward shaping (Ng, Harada and Russell, 1999): reward + gamma Phi(s') -
    Phi(s), with the potential ``Phi`` of a subclass. Shaping of this form leaves the task's
    optimal policies unchanged; Phi is 0 after termination, kept at truncation (SB3 bootstraps
    there); ``info["shaping"]`` is the term added. Apply it where the agent decides (outside
    :class:`DecisionPeriod`), with the agent's discount ``gamma``. Training returns then include
    the shaping: its discounted sum is -Phi(s_0) whatever the agent does (plus gamma^T Phi(s_T)
    at a truncation), while its plain sum also gains (1 - gamma) |Phi(s')| per decision where
    Phi <= 0, which is larger far from the goal. Stacked shapings add up in ``info["shaping"]``.
    """

    def __init__(self, env: gym.Env, gamma: float) -> None:
        super().__init__(env)
        self.gamma = float(gamma)
        if not 0.0 < self.gamma <= 1.0:
            raise ValueError(f"gamma must be in (0, 1], got {gamma!r}")
        self._potential = 0.0

    def potential(self, obs) -> float:
        """Phi of the observation ``obs`` (the env's Dict observation)."""
        raise NotImplementedError

    def begin_episode(self) -> None:
        """Called after each reset of the env, before the first potential."""

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self.begin_episode()
        self._potential = self.potential(obs)
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        potential = 0.0 if terminated else self.potential(obs)
        shaping = self.gamma * potential - self._potential
        self._potential = potential
        info["shaping"] = info.get("shaping", 0.0) + shaping
        return obs, reward + shaping, terminated, truncated, info


class PrecisionShaping(PotentialShaping):
    """Potential-based shaping that pays precision near the goal: Phi = -scale log(1 + e /
    tolerance), e the task's progress error (pose tasks: position + ``ORIENTATION_WEIGHT`` x
    angle). The dense reward pays 10 per metre everywhere; Phi pays scale / (tolerance + e) per
    metre, most where the last centimetres decide success. On a cycle task Phi jumps at each new
    goal (still potential-based: the goal is observed).
    """

    def __init__(self, env: gym.Env, scale: float, tolerance: float, gamma: float) -> None:
        super().__init__(env, gamma)
        self.scale, self.tolerance = positive("scale", scale), positive("tolerance", tolerance)

    def potential(self, obs) -> float:
        base = self.env.unwrapped
        error = base.task.status(base.robot_model.kinematics(obs["q"]), obs["qd"])[1]
        return -self.scale * math.log1p(error / self.tolerance)


class PathShaping(PotentialShaping):
    """Potential-based shaping along the contact-free way on the planar arm among posts: Phi =
    -scale D(q), D the length (rad) of the shortest joint-space path to the episode's goal that
    clears the posts (:class:`dfgym.planar_paths.PathDistance` of the episode's goal and posts,
    :func:`dfgym.planar_paths.path_distance`). Where the posts' hollow blocks the straight way,
    the dense reward (10 per metre of end-effector progress: at most 10 sqrt(5) = 22 per radian,
    the arm stretched) leads into it; with a scale above 22 the sum of both descends along the
    way around. Static posts only.
    """

    def __init__(self, env: gym.Env, scale: float, gamma: float) -> None:
        cell = getattr(env.unwrapped, "cell", None)
        if not isinstance(cell, PostsCell) or cell.moving:
            raise ValueError(f"PathShaping needs an env of the planar arm among static posts, got {env.spec.id if env.spec else env}")
        from dfgym.planar_paths import path_distance  # here, not at the top: with scipy, 0.1 s to import

        super().__init__(env, gamma)
        self.scale = positive("scale", scale)
        self._cell, self._path_distance, self._paths = cell, path_distance, None

    def begin_episode(self) -> None:
        self._paths = self._path_distance(self._cell.episode)

    def potential(self, obs) -> float:
        return -self.scale * self._paths.distance(obs["q"])


class AgentObservation(gym.ObservationWrapper):
    """The Dict observation as one float32 vector of entries of order one, for MLP agents.

    Keys in the env's order, flattened; ``qd`` divided by the joint speed limits, ``sdf`` and
    ``ddf`` (which span decades near obstacles) as ``log1p``, ``wrench`` divided by 100 N.
    With ``goal_offset``, the vector ends with the goal position minus the end-effector
    position (m; forward kinematics of ``q``; x, y on the planar arm), the fingertip-to-target
    vector that Gymnasium's Reacher observes, and for pose goals (x, y, z and a quaternion
    x, y, z, w) the rotation from the end effector to the goal as a rotation vector (rad, world
    axes: ``log3(R_goal R_ee^T)``). With ``offset_scales = (s_p, s_r)`` (m, rad) each offset ``d``
    is given as ``d / |d| log(1 + |d| / s)`` instead: the direction, and a size that resolves the
    last centimetres (0.69 at ``|d| = s``) while a metre stays of order one (4.6 at s = 1 cm).
    A pure function of the observation: no running statistics to save next to an agent.
    """

    def __init__(self, env: gym.Env, goal_offset: bool = False, offset_scales: tuple | None = None) -> None:
        super().__init__(env)
        space = env.observation_space
        if not isinstance(space, gym.spaces.Dict):
            raise ValueError(f"AgentObservation needs a Dict observation space, got {space}")
        self._keys = tuple(space.spaces)
        self._model = env.unwrapped.contract.robot_model
        self._speed = np.asarray(self._model.qd_max, dtype=np.float64)
        self.goal_offset = boolean("goal_offset", goal_offset)
        goal_size = space["goal"].shape[0] if "goal" in space.spaces and len(space["goal"].shape) == 1 else None
        if self.goal_offset and goal_size not in (2, 3, 7):
            raise ValueError(f"goal_offset needs a 'goal' observation of size 2 (x, y), 3 (x, y, z) or 7 "
                             f"(position and quaternion), got {space.spaces.get('goal')}")
        self.offset_scales = checked_scales(offset_scales, self.goal_offset)
        self._position_size = min(goal_size, 3) if self.goal_offset else 0
        self._pose_goal = self.goal_offset and goal_size == 7
        size = sum(int(np.prod(space[key].shape)) for key in self._keys) + self._position_size + 3 * self._pose_goal
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float32)

    def observation(self, observation):
        parts = []
        for key in self._keys:
            value = np.asarray(observation[key], dtype=np.float64)
            if key == "qd":
                value = value / self._speed
            elif key in ("sdf", "ddf"):
                value = np.log1p(value)
            elif key == "wrench":
                value = value / 100.0
            parts.append(value.ravel())
        if self._position_size:
            n, goal = self._position_size, observation["goal"]
            position, rotation = self._model.ee_pose(observation["q"])
            offsets = [goal[:n] - position[:n]]
            if self._pose_goal:
                offsets.append(pin.log3(pin.Quaternion(goal[3:]).toRotationMatrix() @ rotation.T))
            if self.offset_scales is not None:
                offsets = [_log_size(d, scale) for d, scale in zip(offsets, self.offset_scales)]
            parts += offsets
        return np.concatenate(parts).astype(np.float32)


def _log_size(offset: np.ndarray, scale: float) -> np.ndarray:
    """``offset`` with its size ``|d|`` replaced by ``log(1 + |d| / scale)`` (0 stays 0)."""
    size = float(np.linalg.norm(offset))
    return offset * (math.log1p(size / scale) / size) if size > 0.0 else offset

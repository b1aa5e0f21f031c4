"""Section 4: the planar 2-DOF arm among concave obstacles, torque-controlled.

``PlanarReach-v0``: static posts, vertical capsules of ``OBSTACLE_HEIGHT`` between the cap
centres (their centres are the danger-field points); the task is
to bring the end effector to a goal (x, y). The scenario (start, goal, obstacles) defaults to
:data:`dfgym.scenarios.NOMINAL_PLANAR`, arranged so that steepest descent on the FIRAS
potential (eq 17) is trapped between start and goal (Fig. 2b, Fig. 3). Each reset perturbs the
start configuration uniformly within ``scenario.start_noise`` rad per joint and the goal
uniformly in a disc of radius ``scenario.goal_noise`` m (ranges that keep the trap);
``perturb=False`` gives the exact nominal scenario.

``PlanarMoving-v0``: the same, with every obstacle moving along a seeded smooth path (a sum of
two sinusoids along random horizontal directions, starting at the nominal place, at most
``MOVING_AMPLITUDE`` m from it and at most ``MOVING_SPEED`` m/s fast), the setting of section 3.4.

Action: joint torques normalised by the joint effort limits (50 N m). Control period 4 ms
(two 2 ms physics steps). Success: end-effector error below ``SUCCESS_TOLERANCE`` at an
end-effector speed below ``SUCCESS_SPEED`` (the arm stops at the goal, not swings through it;
the passivity controller arrives at about 2 mm/s).
"""

from __future__ import annotations

import numpy as np
import pybullet as p
from gymnasium.utils import EzPickle

from dfgym.danger_field import DangerFieldParams
from dfgym.envs.core import DangerFieldEnv
from dfgym.scenarios import DEFAULT_EPS, NOMINAL_PLANAR, PlanarScenario

SUCCESS_TOLERANCE = 0.02
"""End-effector position error (m) below which the planar task counts as reached..."""
SUCCESS_SPEED = 0.05
"""...if the end effector is slower than this (m/s)."""
MOVING_AMPLITUDE = 0.1
MOVING_SPEED = 0.2
OBSTACLE_HEIGHT = 0.2


class PlanarEnv(DangerFieldEnv, EzPickle):
    """The planar arm of section 4 with static (``moving=False``) or moving obstacles."""

    def __init__(
        self,
        scenario: PlanarScenario = NOMINAL_PLANAR,
        perturb: bool = True,
        moving: bool = False,
        eps: float = DEFAULT_EPS,
        render_mode: str | None = None,
    ) -> None:
        if not isinstance(scenario, PlanarScenario):
            raise ValueError(f"scenario must be a PlanarScenario, got {type(scenario).__name__}")
        EzPickle.__init__(self, scenario, perturb, moving, eps, render_mode)
        self.scenario = scenario
        self.perturb = bool(perturb)
        self.moving = bool(moving)
        super().__init__(
            robot="planar2dof", control_mode="torque", physics_dt=0.002, substeps=2,
            action_scale=None, danger_field_params=DangerFieldParams(eps=eps),
            goal_dim=2, n_points=len(scenario.obstacles), render_mode=render_mode,
        )
        self._centres = scenario.points
        self._still = self._centres, np.zeros_like(self._centres)  # static posts: points, velocities
        self._place_posts(self._centres)
        self._amplitude = np.zeros((2, *self._centres.shape))
        self._frequency = np.zeros((2, len(self._centres), 1))
        self._phase = np.zeros((2, *self._centres.shape))
        self.goal = np.array(scenario.goal, dtype=np.float64)

    def _build_scene(self) -> None:
        for x, y, radius in self.scenario.obstacles:
            body = self.world.create_capsule(radius, OBSTACLE_HEIGHT, position=(x, y, 0.0),
                                             rgba=(0.8, 0.3, 0.2, 1.0))
            self._collision_bodies.append(body)
        self._post_radii = np.array([radius for _, _, radius in self.scenario.obstacles], dtype=np.float64)
        self._post_ends = np.zeros((len(self._post_radii), 2, 3))
        self.world.create_marker(2.5, (0.0, 0.0, -2.6), rgba=(0.85, 0.85, 0.85, 1.0))  # ground, visual only
        self._goal_marker = self.world.create_marker(0.05, position=(*self.scenario.goal, 0.0),
                                                     rgba=(0.1, 0.8, 0.2, 0.6))

    def _begin_episode(self, options: dict | None) -> np.ndarray:
        rng = self.np_random
        episode = self.scenario.perturbed(rng) if self.perturb else self.scenario
        q0 = np.array(episode.start_q, dtype=np.float64)
        self._set_goal(np.array(episode.goal, dtype=np.float64))
        if self.moving:
            m = len(self._centres)
            direction = rng.normal(size=(2, m, 3)) * [1.0, 1.0, 0.0]
            direction /= np.linalg.norm(direction, axis=-1, keepdims=True)
            self._amplitude = MOVING_AMPLITUDE / 4 * rng.uniform(0.5, 1.0, size=(2, m, 1)) * direction
            self._frequency = rng.uniform(0.5, 1.0, size=(2, m, 1)) * MOVING_SPEED / MOVING_AMPLITUDE
            self._phase = rng.uniform(0, 2 * np.pi, size=(2, m, 1))
        return q0

    def _set_goal(self, goal: np.ndarray) -> None:
        super()._set_goal(goal)
        p.resetBasePositionAndOrientation(self._goal_marker, (*goal, 0.0), (0, 0, 0, 1), physicsClientId=self._cid)

    def _scene_points(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        if not self.moving:
            return self._still
        angle = self._frequency * t + self._phase
        points = self._centres + (self._amplitude * (np.sin(angle) - np.sin(self._phase))).sum(axis=0)
        velocities = (self._amplitude * self._frequency * np.cos(angle)).sum(axis=0)
        for body, point in zip(self._collision_bodies, points):
            p.resetBasePositionAndOrientation(body, point, (0, 0, 0, 1), physicsClientId=self._cid)
        self._place_posts(points)
        return points, velocities

    def _place_posts(self, points: np.ndarray) -> None:
        """The posts' capsule axes: vertical, OBSTACLE_HEIGHT long, centred on ``points``."""
        self._post_ends[:, 0] = points
        self._post_ends[:, 1] = points
        self._post_ends[:, :, 2] += (-0.5 * OBSTACLE_HEIGHT, 0.5 * OBSTACLE_HEIGHT)

    def _scene_capsules(self) -> tuple[np.ndarray, np.ndarray]:
        return self._post_ends, self._post_radii

    def _goal_observation(self) -> np.ndarray:
        return self.goal.copy()

    def _task_status(self, kin, qd) -> tuple[float, bool]:
        error = float(np.linalg.norm(kin.ee_position[:2] - self.goal))
        if error >= SUCCESS_TOLERANCE:
            return error, False
        return error, float(np.linalg.norm(kin.ee_jacobian[:2] @ qd)) < SUCCESS_SPEED

    _camera = dict(target=(0.0, 0.0, 0.0), distance=4.6, yaw=0.0, pitch=-89.0)

"""The dfgym environment: a robot (:mod:`dfgym.robots`), a cell (:mod:`dfgym.cells`) and a
task (:mod:`dfgym.tasks`), composed as panda-gym's ``RobotTaskEnv`` composes robot and task.

The robot's spec says how it is driven (torque or acceleration reference, control period,
action scale, wrist sensor); the cell what surrounds it (posts, or a table and a scripted
human) and where the danger-field points are; the task the goal, the success rule and when
the episode ends. This class owns the PyBullet world, the stepping, the observation, the
danger-field cost and the info dict, the same for every dfgym environment.

Observation (a Dict, float64): ``q``, ``qd`` (n,); ``goal``; ``points`` (m, 3) and
``points_vel`` (m, 3), the danger-field points (obstacle centres, human points of interest)
and their velocities; ``sdf``, ``ddf`` (m,), the static and kinetic danger field of the
robot at each point (eq 1-3); and ``wrench`` (6,) where the robot has a wrist sensor.

Info: ``danger_field``, the total DF = sum_j (SDF_j + DDF_j); ``cost``, the danger-field cost
``control_dt * danger_field`` (>= 0; an episode's cost is the time integral of DF);
``cost_collision``, 1 while the robot touches or penetrates anything but itself (posts, table,
pedestal, balloon, human: a PyBullet contact point at distance <= 0); ``min_distance``,
the smallest robot-surface to obstacle/human-surface distance (negative when penetrating,
capped at ``DISTANCE_CAP``), in closed form from the collision capsules (:mod:`dfgym.distances`:
the robot's links are capsules on its wire-model segments, of radii ``robot_model.link_radii``);
``contact_force``, the summed normal force of all contacts on the robot (N), and
``contact_force_<kind>`` that of the contacts with each kind of the cell's bodies
(:data:`dfgym.cells.base.CONTACT_KINDS`: ``environment``, and ``human``, ``balloon`` where the
cell has them); ``is_success``;
``task_error``; ``action_clipped``, how many action entries were outside [-1, 1] and clipped;
and the task's own entries (the cycle's ``cycles`` and ``goals_reached``).

What policies, wrappers, the recorder and the evaluation read of an env is
``env.unwrapped.contract`` (:class:`dfgym.envs.contract.EnvContract`) and
``env.unwrapped.surface_distance``.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from dfgym._jit import njit
from dfgym.cells import CELLS, make_cell
from dfgym.cells.base import CONTACT_KINDS
from dfgym.danger_field import DangerFieldParams, field_into, field_of
from dfgym.distances import capsules_distance
from dfgym.envs.contract import EnvContract
from dfgym.models import load_robot
from dfgym.robots import robot_spec
from dfgym.sim import World
from dfgym.sim.arm import SimArm
from dfgym.tasks import TASKS, make_task

DISTANCE_CAP = 1.0
"""min_distance is reported up to this value (m): farther distances read as the cap
(``surface_distance`` is not capped)."""
GOAL_RANGE = 2.0
POINT_RANGE = 10.0
"""Bound (m) of the danger-field points' coordinates: the cell and its surroundings."""
POINT_SPEED = 10.0
"""Bound (m/s) of the points' velocity components."""
WRENCH_RANGE = np.array([1000.0, 1000.0, 1000.0, 100.0, 100.0, 100.0])
"""Range of the wrist force/torque sensor (N, N m): readings saturate there."""
CONTACT_MARGIN = 0.05
"""Distance (m) within which PyBullet may report a contact (its contact threshold, with room)."""
CELL_SPEED_BOUND = 10.0
"""Bound (m/s) of the speed of any surface of a cell's kinematic bodies (a walking human's
hands stay below 3 m/s). With the robot's bound (reach times the summed joint-speed caps) it
tells how near a contact can come in one control step: farther away a cell may leave its
bodies out of the physics (:meth:`dfgym.cells.base.Cell.set_contact_possible`)."""


def _ddf_bound(params: DangerFieldParams, segments: int, speed: float) -> float:
    """An upper bound of DDF at one point: DDF_e <= |v|^lambda2 * 2|d| / (eps + |d|^(lambda3+1))."""
    distances = np.geomspace(1e-6, 1e3, 2000)
    peak = np.max(2.0 * distances / (params.eps + distances ** (params.lambda3 + 1.0)))
    return float(segments * max(speed, 1.0) ** params.lambda2 * peak * 1.01)


@njit
def _scale_action(action, scale) -> int:
    """In place: action -> clip(action, -1, 1) * scale; the number of entries clipped, or -1
    (and ``action`` unchanged) if one is not finite."""
    clipped = 0
    for i in range(action.shape[0]):
        if not math.isfinite(action[i]):
            return -1
        clipped += abs(action[i]) > 1.0
    for i in range(action.shape[0]):
        action[i] = min(max(action[i], -1.0), 1.0) * scale[i]
    return clipped


class DangerFieldEnv(gym.Env, EzPickle):
    """Robot ``robot`` (a name of :data:`dfgym.robots.ROBOTS`) in cell ``cell`` (of
    :data:`dfgym.cells.CELLS`) doing task ``task`` (of :data:`dfgym.tasks.TASKS`).

    ``eps``: eps of eq 1-2 (default: the robot's); ``action_scale``: the physical command of a
    unit action, one number or one per joint (default: the robot's; torque arms: the effort
    limits); ``render_mode``: ``"human"`` (PyBullet's GUI) or ``"rgb_array"``; every other
    keyword goes to the cell or the task that takes it (TypeError naming any that none takes).
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 25}

    def __init__(self, robot: str, cell: str, task: str, eps: float | None = None, action_scale=None,
                 render_mode: str | None = None, **params) -> None:
        EzPickle.__init__(self, robot, cell, task, eps, action_scale, render_mode, **params)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        self.render_mode = render_mode
        self.robot = spec = robot_spec(robot)
        if task not in TASKS:
            raise ValueError(f"unknown task {task!r}; known tasks: {', '.join(TASKS)}")
        if cell not in CELLS:
            raise ValueError(f"unknown cell {cell!r}; known cells: {', '.join(CELLS)}")
        if not issubclass(CELLS[cell], TASKS[task].cell):
            raise ValueError(f"task {task!r} works in a {TASKS[task].cell.__name__}, not in cell {cell!r}")
        self.cell, rest = make_cell(cell, spec, task, params)
        self.task = make_task(task, rest)
        self.robot_model = model = load_robot(robot)
        home = np.asarray(spec.home, dtype=np.float64)
        if home.shape != (model.nq,) or (home < model.q_lower).any() or (home > model.q_upper).any():
            raise ValueError(f"robot {robot!r}: its spec's home must be {model.nq} joint values within the limits, "
                             f"got {spec.home}")
        self.danger_field_params = DangerFieldParams(eps=spec.eps if eps is None else eps)
        self.control_mode = spec.control_mode  # "torque" or "acceleration" (the policy's view)
        self.physics_dt = spec.physics_dt
        self.substeps = spec.substeps
        self.control_dt = spec.control_dt
        n = model.nq
        self.action_scale = _action_scale(spec.action_scale if action_scale is None else action_scale, model)
        self.world = World(timestep=self.physics_dt, gui=render_mode == "human")
        self._cid = self.world.id
        self.arm = SimArm(self._cid, model, "torque" if self.control_mode == "torque" else "position",
                          spec.position_gain, spec.velocity_gain, spec.sensor_link)
        self.cell.build(self.world, self.arm)
        kinds = self.cell.contact_kinds
        self._force_key = {body: f"contact_force_{kind}" for body, kind in kinds.items()}  # info key per body
        self._force_keys = tuple(f"contact_force_{k}" for k in CONTACT_KINDS  # "environment" always: any other body
                                 if k in kinds.values() or k == "environment")
        self.task.build(self.world, model, self.cell)
        self._initial_state = self.world.save_state()
        self.human = self.cell.human
        self.contract = EnvContract(spec, model, self.danger_field_params, self.control_mode,
                                    self.action_scale, self.control_dt, self.arm, self.human)

        # Finite bounds that hold by construction: joint speeds are capped by the simulator
        # (SimArm.VELOCITY_CAP_FACTOR), SDF_e <= 1/eps on each segment, DDF_e <= |v|^2 / sqrt(eps)
        # for lambda = (2, 2, 1), and the wrist sensor saturates at WRENCH_RANGE.
        qd_cap = self.arm.velocity_cap
        reach = model.reach if spec.reach is None else spec.reach
        joint_speed = float(np.abs(qd_cap).sum())
        speed_cap = joint_speed * reach  # |v| <= reach * sum |qd_i|
        segments, m, params = model.n_segments, self.cell.n_points, self.danger_field_params
        obs = {
            # joint limits are soft constraints in PyBullet: allow a small overshoot
            "q": spaces.Box(model.q_lower - 0.1, model.q_upper + 0.1, dtype=np.float64),
            "qd": spaces.Box(-qd_cap, qd_cap, dtype=np.float64),
            "goal": spaces.Box(-GOAL_RANGE, GOAL_RANGE, (self.task.goal_dim,), np.float64),
            "points": spaces.Box(-POINT_RANGE, POINT_RANGE, (m, 3), np.float64),
            "points_vel": spaces.Box(-POINT_SPEED, POINT_SPEED, (m, 3), np.float64),
            "sdf": spaces.Box(0.0, segments / params.eps, (m,), np.float64),
            "ddf": spaces.Box(0.0, _ddf_bound(params, segments, speed_cap), (m,), np.float64),
        }
        self._has_wrench = self.arm.has_sensor
        if self._has_wrench:
            obs["wrench"] = spaces.Box(-WRENCH_RANGE, WRENCH_RANGE, dtype=np.float64)
        self._field_gradients = np.empty((m, n)), np.empty((m, n))
        # farther than this from the cell's surfaces, the robot cannot touch them in one control step
        surface_reach = model.reach + float(model.link_radii.max())  # of any point of the links' capsules
        self._contact_reach = CONTACT_MARGIN + (joint_speed * surface_reach + CELL_SPEED_BOUND) * self.control_dt
        self.observation_space = spaces.Dict(obs)
        self.action_space = spaces.Box(-1.0, 1.0, (n,), np.float32)
        self._action_shape = (n,)
        self.time = 0.0
        self._needs_reset = True
        self._closed = False

    @property
    def goal(self) -> np.ndarray:
        """The current goal."""
        return self.task.goal

    # ----------------------------------------------------------------- Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._check_open()
        self.world.restore_state(self._initial_state)
        self.time = 0.0
        self.cell.begin_episode(self.np_random)
        q0 = self.task.begin_episode(self.np_random)
        if q0.shape != (self.robot_model.nq,):
            raise ValueError(f"the task's start configuration has shape {q0.shape}, the robot {self.robot.name!r} "
                             f"has {self.robot_model.nq} joints")
        self._points = self.cell.points(0.0)
        self.arm.reset(q0, np.zeros_like(q0))
        q, qd = self.arm.state()
        kin = self.robot_model.kinematics(q)
        error, self._previous_progress, reached = self.task.status(kin, qd)
        self._needs_reset = False
        return self._observation(q, qd, kin, error, reached, clipped=0)

    def step(self, action):
        self._check_open()
        if self._needs_reset:
            raise RuntimeError("call reset() before step() (the episode has ended or not yet begun)")
        raw = np.asarray(action)
        if raw.dtype.kind not in "biuf":
            raise ValueError(f"action must be an array of real numbers, got dtype {raw.dtype}")
        if raw.shape != self._action_shape:
            raise ValueError(f"action must have shape {self._action_shape}, got {raw.shape}")
        command = raw.astype(np.float64)  # a new C-contiguous array
        clipped = _scale_action(command, self.action_scale)
        if clipped < 0:
            raise ValueError(f"action must be finite, got {raw}")
        if self.control_mode == "torque":
            self.arm.apply_torque(command)
        else:
            self.arm.apply_acceleration(command, self.control_dt)
        for _ in range(self.substeps):
            self.time += self.physics_dt
            self._points = self.cell.points(self.time)
            self.arm.before_step()
            self.world.step()
        q, qd = self.arm.state()
        kin = self.robot_model.kinematics(q)
        task = self.task
        error, progress, reached = task.status(kin, qd)
        task.goal_changed = False
        terminated, success = task.transition(reached, self.time)  # may set a new goal
        reward = self.progress_weight * (self._previous_progress - progress) + self.success_bonus * float(success)
        self._previous_progress = task.status(kin, qd)[1] if task.goal_changed else progress
        self._needs_reset = terminated
        obs, info = self._observation(q, qd, kin, error, success, clipped)
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, False, info

    progress_weight = 10.0
    """Reward per metre of progress-error decrease (the dense progress term; pose tasks count
    ``dfgym.tasks.reach_pose.ORIENTATION_WEIGHT`` metres per radian of orientation error)."""
    success_bonus = 10.0
    """Reward of a step that ends in success."""

    def _observation(self, q, qd, kin, error: float, success: bool, clipped: int):
        points, points_vel = self._points
        m = len(points)
        sdf, ddf = np.empty(m), np.empty(m)  # the gradients go to scratch arrays
        if not math.isfinite(field_into(self.danger_field_params, kin.a, kin.b, kin.ja, kin.jb, qd, points,
                                        sdf, ddf, *self._field_gradients)):
            field_of(self.danger_field_params, kin, qd, points)  # raises the error naming the input
        obs = {
            "q": q, "qd": qd, "goal": self.task.goal_observation(),
            "points": points.copy(), "points_vel": points_vel.copy(), "sdf": sdf, "ddf": ddf,
        }
        contacts = self.contacts = self.arm.contacts()
        if self._has_wrench:
            obs["wrench"] = self.arm.wrench(contacts, WRENCH_RANGE)
        total = sum(sdf.tolist()) + sum(ddf.tolist())
        forces, touching = self._contact_forces(contacts)
        info = {
            "cost": self.control_dt * total,
            "cost_collision": touching,
            "danger_field": total,
            "min_distance": min(self._surface_distance(kin), DISTANCE_CAP),
            "contact_force": sum(forces.values()),
            **forces,
            "is_success": bool(success),
            "task_error": error,
            "action_clipped": clipped,
            **self.task.info(),
        }
        return obs, info

    def _contact_forces(self, contacts) -> tuple[dict[str, float], float]:
        """``contact_force_<kind>`` -> summed normal force (N) of the contacts on the robot with
        each kind of the cell's bodies (bodies the cell does not list: environment), and 1.0 if it
        touches or penetrates any other body (else 0.0)."""
        forces = dict.fromkeys(self._force_keys, 0.0)
        touching = 0.0
        for c in contacts:
            if c[2] != self.arm.body:
                forces[self._force_key.get(c[2], "contact_force_environment")] += c[9]
                if c[8] <= 0.0:  # touching or penetrating, not only within PyBullet's contact threshold
                    touching = 1.0
        return forces, touching

    def _surface_distance(self, kin) -> float:
        """Smallest robot-to-cell surface distance (m), uncapped; also kept as
        :attr:`surface_distance`. Tells the cell whether the next step can bring a contact."""
        ends, radii = self.cell.capsules()
        self.surface_distance = float(capsules_distance(kin.a, kin.b, self.robot_model.link_radii, ends, radii))
        self.cell.set_contact_possible(self.render_mode == "human" or self.surface_distance < self._contact_reach)
        return self.surface_distance

    surface_distance: float
    """The robot-to-cell surface distance (m) at the last reset or step, not capped."""
    contacts: tuple
    """PyBullet's contact points on the robot at the last reset or step (:meth:`SimArm.contacts`)."""

    def render(self):
        self._check_open()
        if self.render_mode == "rgb_array":
            self.cell.sync()
            return self.world.render(**self.cell.camera)
        return None

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self.world.close()

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError("the environment is closed")


def _action_scale(value, model) -> np.ndarray:
    """The action scale (n,) from None (the effort limits), one number or one per joint."""
    if value is None:
        return np.array(model.effort_max, dtype=np.float64)
    try:
        scale = np.broadcast_to(np.asarray(value, dtype=np.float64), (model.nq,)).copy()
    except (TypeError, ValueError):
        raise ValueError(f"action_scale must be one number or {model.nq}, got {value!r}") from None
    if not (np.isfinite(scale).all() and (scale > 0.0).all()):
        raise ValueError(f"action_scale must be finite and > 0, got {value!r}")
    return scale

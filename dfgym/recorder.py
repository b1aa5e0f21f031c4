"""Record one episode's per-step arrays for :func:`dfgym.metrics.episode_metrics`.

Most arrays come from the observation and ``info``. What the env does not report is read
through its contract (``env.unwrapped.contract``: the simulated arm's and the human's
read-only queries, no state change):

- T_ext for inequality (13). Torque-controlled arms: sum over contact points on the arm of
  J_p(q)^T f (Pinocchio's point Jacobian, f the normal plus friction force on the robot;
  :meth:`dfgym.sim.arm.SimArm.contact_torque`).
  Position-controlled arms (Remark 4): J^T h_ext with the wrist wrench of the observation.
- Human envs: the robot-human separation without the env's 1 m cap
  (``env.unwrapped.surface_distance``, the same closed-form capsule distance), the robot's
  speed (fastest wire-model point; the speed is affine along a segment, so the fastest point
  is an endpoint), and every contact point on a human body with its ISO/TS 15066 region and
  relative speed. The relative speed is |v_robot(p) - v_human(p)| at the contact point p, the
  larger of the values with the robot link's velocity before and after the step (the solver
  may already have slowed it), and the human body's velocity from the change of its centre
  and axis (its capsule's ends) over the step; and its normal force (the bodies are compliant
  with their region's ISO/TS 15066 spring constant: :mod:`dfgym.sim.human`). Contacts and link states are only queried
  where the robot is within :data:`NEAR` of the human.
"""

from __future__ import annotations

import math

import numpy as np

from dfgym._jit import njit
from dfgym.iso15066 import robot_effective_mass
from dfgym.metrics import EpisodeRecord

NEAR = 0.2
"""Robot-human surface distance (m) below which contacts are looked for: PyBullet reports
contact points within its contact threshold (a few cm), and neither moves 0.1 m in one step."""
PAYLOAD = 0.0
"""Payload m_L (kg) in the robot's effective mass: the dfgym arms carry none."""


def moving_mass(robot_model) -> float:
    """Mass (kg) of every link that moves (Pinocchio's bodies after the fixed base)."""
    return float(sum(robot_model.model.inertias[j].mass for j in range(1, robot_model.model.njoints)))


class EpisodeRecorder:
    """Collects one episode: call :meth:`reset` with the reset observation, :meth:`step` after each step."""

    def __init__(self, env, storage) -> None:
        self._env = env.unwrapped  # for its surface_distance and contacts after each step
        contract = self._env.contract
        self._storage = storage  # obs -> V of eq 10, or None: V is not recorded
        self._model = contract.robot_model
        self._torque = contract.control_mode == "torque"
        self._human = contract.human
        self._arm = contract.arm
        self._dt = contract.control_dt

    # ---------------------------------------------------------------------- recording
    def reset(self, obs, info) -> None:
        self._steps: dict[str, list] = {k: [] for k in ("is_success", "task_error", "collision", "contact_force", "danger_field", "compute_seconds", "static_field", "kinetic_field")}
        self._states: dict[str, list] = {k: [] for k in ("ee_position", "min_distance", "storage", "power", "new_goal", "human_distance", "robot_speed")}
        self._contacts: list[tuple[int, str, float, int, float]] = []  # step, region, speed, body, normal force
        self._kinds = [key for key in info if key.startswith("contact_force_")]  # per kind of body touched
        self._steps.update({key: [] for key in self._kinds})
        self._goal = obs["goal"].tobytes()
        if self._human is not None:
            self._previous = self._near_state()
        self._state(obs, info)

    def step(self, obs, info, compute_seconds: float) -> None:
        s = self._steps
        s["is_success"].append(bool(info["is_success"]))
        s["task_error"].append(float(info["task_error"]))
        s["collision"].append(float(info["cost_collision"]))
        s["contact_force"].append(float(info["contact_force"]))
        s["danger_field"].append(float(info["danger_field"]))
        s["compute_seconds"].append(compute_seconds)
        s["static_field"].append(sum(obs["sdf"].tolist()))
        s["kinetic_field"].append(sum(obs["ddf"].tolist()))
        for key in self._kinds:
            s[key].append(float(info[key]))
        if self._human is not None:
            current = self._near_state()
            if current is not None:
                self._record_human_contacts(len(s["task_error"]) - 1, self._previous or current, current)
            self._previous = current
        self._state(obs, info)

    def record(self) -> EpisodeRecord:
        """The recorded arrays (and the cycle counters, if the env's info reports them)."""
        s, st = self._steps, self._states
        human = self._human is not None
        contacts = self._contacts
        return EpisodeRecord(
            dt=self._dt,
            is_success=np.array(s["is_success"], dtype=bool),
            **{k: np.array(s[k], dtype=np.float64) for k in ("task_error", "collision", "contact_force", "danger_field",
                                                             "compute_seconds", "static_field", "kinetic_field")},
            ee_position=np.array(st["ee_position"]).reshape(-1, 3),
            min_distance=np.array(st["min_distance"]),
            storage=np.array(st["storage"]) if self._storage is not None else None,
            power=np.array(st["power"]),
            new_goal=np.array(st["new_goal"], dtype=bool),
            human_distance=np.array(st["human_distance"][1:]) if human else None,
            robot_speed=np.array(st["robot_speed"]),
            contact_steps=np.array([c[0] for c in contacts], dtype=np.int64) if human else None,
            contact_regions=tuple(c[1] for c in contacts),
            contact_speeds=np.array([c[2] for c in contacts], dtype=np.float64) if human else None,
            contact_bodies=np.array([c[3] for c in contacts], dtype=np.int64) if human else None,
            contact_forces=np.array([c[4] for c in contacts], dtype=np.float64) if human else None,
            m_r=robot_effective_mass(moving_mass(self._model), PAYLOAD) if human else None,
            contact_force_by_kind={key.removeprefix("contact_force_"): np.array(s[key], dtype=np.float64)
                                   for key in self._kinds},
            cycles=self._info.get("cycles"),
            goals_reached=self._info.get("goals_reached"),
        )

    # ---------------------------------------------------------------------- per state
    def _state(self, obs, info) -> None:
        self._info = info  # the latest: its cycle counters, if the env reports them
        st = self._states
        kin = self._model.kinematics(obs["q"])
        qd = obs["qd"]
        st["ee_position"].append(np.array(kin.ee_position))
        st["min_distance"].append(float(info["min_distance"]))
        if self._storage is not None:
            st["storage"].append(float(self._storage(obs)))
        goal = obs["goal"].tobytes()
        st["new_goal"].append(goal != self._goal)
        self._goal = goal
        if self._torque:
            t_ext = self._arm.contact_torque(obs["q"], self._env.contacts)
        else:
            t_ext = kin.ee_jacobian.T @ obs["wrench"]
        st["power"].append(float(qd @ t_ext))
        st["robot_speed"].append(_fastest_point_speed(kin.ja, kin.jb, qd))
        if self._human is not None:
            st["human_distance"].append(self._env.surface_distance)

    # ---------------------------------------------------------------------- human
    def _near_state(self):
        """Link states and human body poses, where the robot is within :data:`NEAR` of the
        human (only there can a contact be reported by this step or the next); else None."""
        if self._env.surface_distance >= NEAR:
            return None
        links = self._arm.link_states()
        ends = self._human.capsule_ends
        # centre and unit axis of every body; a sphere (zero length) keeps z, so it never turns
        axes = ends[:, 1] - ends[:, 0]
        lengths = np.linalg.norm(axes, axis=1, keepdims=True)
        axes = np.divide(axes, lengths, out=np.tile((0.0, 0.0, 1.0), (len(axes), 1)), where=lengths > 0.0)
        human = {body: (0.5 * (ends[i, 0] + ends[i, 1]), axes[i]) for i, body in enumerate(self._human.body_ids)}
        return links, human

    def _record_human_contacts(self, step: int, before, after) -> None:
        """Contacts on human bodies after this step, with the relative speed at the contact point
        from the link and body states before and after it (before = after if the robot was not
        near the human before the step)."""
        regions = self._human.regions
        (links0, human0), (links, human) = before, after
        for c in self._env.contacts:
            if c[2] not in regions:
                continue
            point = np.asarray(c[5])
            centre, axis = human[c[2]]
            centre0, axis0 = human0[c[2]]
            # capsules and spheres are symmetric: only the axis direction moves the surface, and
            # its sign is arbitrary, so compare it with the nearer sign
            axis0 = axis0 if axis0 @ axis >= 0.0 else -axis0
            omega = np.cross(axis0, axis) / self._dt
            v_human = (centre - centre0) / self._dt + np.cross(omega, point - centre)
            speeds = [np.linalg.norm(self._point_velocity(state, c[3], point) - v_human) for state in (links0, links)]
            self._contacts.append((step, regions[c[2]], float(max(speeds)), c[2], float(c[9])))

    def _point_velocity(self, states, link: int, point: np.ndarray) -> np.ndarray:
        if link == -1:
            return np.zeros(3)
        com, v, omega = states[link]
        return v + np.cross(omega, point - com)


@njit
def _fastest_point_speed(ja, jb, qd) -> float:
    """Largest |J qd| over the wire model's points (the segment starts ``ja`` and the last end)."""
    fastest = 0.0
    for k in range(ja.shape[0] + 1):
        jac = ja[k] if k < ja.shape[0] else jb[k - 1]
        speed2 = 0.0
        for x in range(3):
            v = 0.0
            for j in range(qd.shape[0]):
                v += jac[x, j] * qd[j]
            speed2 += v * v
        fastest = max(fastest, speed2)
    return math.sqrt(fastest)

"""The interface every policy shares: built from an env, acting from the observation alone.

``Policy.from_env(env, **params)`` reads the robot model, ``danger_field_params``,
``action_scale`` and ``control_mode`` from ``env.unwrapped.contract``. ``command(obs)`` is the physical
command (joint torque in N m on "torque" arms, joint-acceleration reference in rad/s^2 on
"acceleration" arms, Fig. 4); ``predict`` is Stable-Baselines3's signature and returns
``clip(command / action_scale, -1, 1)``. Observations with a leading batch axis on every key
(as from a vector env) give (B, n) results.

Every policy here has the attractive law of eq 18-19 and joint damping; its parameters carry the
paper's names, with defaults from the robot's spec (``RobotSpec.controller``: section 4 for
the planar arm, section 6 for the IRB-140).
"""

from __future__ import annotations

import math

import numpy as np

from dfgym._checks import positive
from dfgym._jit import njit
from dfgym.danger_field import DangerFieldParams, _as_float_array
from dfgym.gains import FieldGain, limit_key
from dfgym.models import KinematicsResult, RobotModel
from dfgym.policies.attractive import GOAL_SIZES, attractive_into, attractive_potential
from dfgym.robots import CONTROL_MODES, ROBOTS


def damping_matrix(k_d, n: int) -> np.ndarray:
    """K_D as an (n, n) symmetric positive definite matrix from a scalar, a diagonal or a matrix."""
    try:
        k = np.asarray(k_d, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"k_d must be a real scalar, vector or matrix, got {k_d!r}") from None
    if k.ndim == 0:
        k = positive("k_d", k) * np.eye(n)
    elif k.shape == (n,):
        k = np.diag([positive("k_d", x) for x in k])
    elif k.shape != (n, n):
        raise ValueError(f"k_d must be a scalar, shape ({n},) or ({n}, {n}), got shape {k.shape}")
    if not np.isfinite(k).all() or not np.allclose(k, k.T) or np.linalg.eigvalsh(k).min() <= 0.0:
        raise ValueError("k_d must be symmetric positive definite (K_D = K_D^T > 0 in eq 9)")
    return np.array(k, order="C")  # a new C-contiguous array: the compiled laws' layout


def spec_default(robot_name: str, name: str):
    """The default of parameter ``name`` in robot ``robot_name``'s spec, or None (no such robot
    spec, or no such default in it)."""
    spec = ROBOTS.get(robot_name)
    return None if spec is None else spec.controller.get(name)


def check_gain(robot_name: str, policy: str, name: str, value) -> None:
    """Refuse gain ``name`` of ``policy`` above the largest the robot spec's ``max_gains``
    allows (key ``name`` for a constant, ``name + "_per_field"`` for a
    :class:`~dfgym.gains.FieldGain`'s factor; no key: no limit). For the shipped robots the
    limits are the largest values measured stable, or tried where none failed
    (docs/measurements.md). The controllers skip it with ``allow_unstable=True``."""
    key, size = limit_key(name, value)
    limit = (spec_default(robot_name, "max_gains") or {}).get(key)
    if limit is not None and size > limit:
        what = f"{name} = FieldGain({size})" if isinstance(value, FieldGain) else f"{name} = {size}"
        raise ValueError(f"{what}: above {limit}, the largest the spec of robot {robot_name!r} allows for the {policy} "
                         f"controller (max_gains: measured stable or tried, docs/measurements.md); pass a smaller "
                         f"{name}, or allow_unstable=True to study the loop outside that range")


def paper_default(robot_name: str, name: str, value):
    """``value``, or the default of parameter ``name`` in robot ``robot_name``'s spec if it is None."""
    if value is not None:
        return value
    defaults = ROBOTS[robot_name].controller if robot_name in ROBOTS else {}
    if name not in defaults:
        raise ValueError(f"{name}: no default for robot {robot_name!r} (its spec's controller has "
                         f"{', '.join(defaults) or 'none'}); pass it explicitly")
    return defaults[name]


class Policy:
    """Base class: attractive law (eq 18-19) with damping K_D; subclasses add their own terms.

    Parameters: ``gamma`` > 0, ``k_d`` (K_D: scalar, diagonal or SPD matrix), ``k_p``, ``k_o``,
    ``zeta`` > 0 (eq 18), ``danger_field_params`` (eq 1-2). Defaults depend on the robot.
    ``control_dt`` (s): the period each command is held for (``from_env``: the env's), which
    the passivity controller's discrete-time form needs; None gives the continuous-time laws.
    """

    name = "policy"
    uses_points = False  # whether the policy reads obs["points"]
    uses_wrench = False  # whether the policy reads obs["wrench"] (on acceleration arms)

    def __init__(
        self,
        robot_model: RobotModel,
        danger_field_params: DangerFieldParams,
        action_scale,
        control_mode: str,
        *,
        gamma: float | None = None,
        k_d=None,
        k_p: float | None = None,
        k_o: float | None = None,
        zeta: float | None = None,
        control_dt: float | None = None,
    ) -> None:
        if not isinstance(robot_model, RobotModel):
            raise ValueError(f"robot_model must be a RobotModel, got {type(robot_model).__name__}")
        if not isinstance(danger_field_params, DangerFieldParams):
            raise ValueError(f"danger_field_params must be a DangerFieldParams, got {type(danger_field_params).__name__}")
        if control_mode not in CONTROL_MODES:
            raise ValueError(f"control_mode must be one of {CONTROL_MODES}, got {control_mode!r}")
        n = robot_model.nq
        scale = np.array(action_scale, dtype=np.float64)  # a C-contiguous copy: the compiled layout
        if scale.shape != (n,) or not np.isfinite(scale).all() or (scale <= 0).any():
            raise ValueError(f"action_scale must be {n} finite positive numbers, got {action_scale!r}")
        self.robot = robot_model
        self.n = n
        self.danger_field_params = danger_field_params
        self.action_scale = scale
        self.control_mode = control_mode
        self.gamma = positive("gamma", self.paper_default("gamma", gamma))
        self.k_d = damping_matrix(self.paper_default("k_d", k_d), n)
        self.k_p = positive("k_p", self.paper_default("k_p", k_p))
        self.k_o = positive("k_o", self.paper_default("k_o", k_o))
        self.zeta = positive("zeta", self.paper_default("zeta", zeta))
        #: the period (s) the command is held for, or None: the continuous-time law
        self.control_dt = None if control_dt is None else positive("control_dt", control_dt)
        if control_mode == "torque" and self.control_dt is not None:
            _check_held_damping(robot_model, self.k_d, self.control_dt)
        # the observation keys this policy reads
        self._keys = ("q", "qd", "goal") + (("points",) if self.uses_points else ()) + (
            ("wrench",) if self.uses_wrench and control_mode == "acceleration" else ())
        self._labels = tuple((key, f"obs[{key!r}]") for key in self._keys)

    def paper_default(self, name: str, value):
        """``value``, or the robot spec's default of parameter ``name`` if it is None."""
        return paper_default(self.robot.name, name, value)

    @classmethod
    def from_env(cls, env, **params) -> Policy:
        """Build from ``env.unwrapped.contract``: its robot model, danger_field_params,
        action_scale, control_mode and control_dt."""
        contract = env.unwrapped.contract
        params.setdefault("danger_field_params", contract.danger_field_params)
        params.setdefault("control_dt", contract.control_dt)
        return cls(contract.robot_model, action_scale=contract.action_scale, control_mode=contract.control_mode,
                   **params)

    # -- observation handling -------------------------------------------------------------

    def _check_obs(self, obs) -> tuple[dict, bool]:
        """The observation keys this policy reads, as float arrays, and whether they are batched.

        Raises ValueError naming the key for a missing key or a wrong shape. Finiteness is
        checked once, on the result (:meth:`_finite`). The arrays are C-contiguous and
        writeable float64, the one layout the compiled laws take (copied only where needed).
        """
        if not hasattr(obs, "keys"):
            raise ValueError(f"obs must be a dict observation, got {type(obs).__name__}")
        out = {}
        for key, label in self._labels:
            if key not in obs:
                raise ValueError(f"obs is missing key {key!r}")
            out[key] = _as_float_array(label, obs[key])
        q, goal = out["q"], out["goal"]
        batched = q.ndim == 2
        lead = q.shape[:1] if batched else ()
        goal_size = goal.shape[-1] if goal.ndim == len(lead) + 1 and goal.shape[-1] in GOAL_SIZES else "2|3|7"
        expected = {"q": (*lead, self.n), "qd": (*lead, self.n), "goal": (*lead, goal_size), "wrench": (*lead, 6)}
        if self.uses_points:
            points = out["points"]
            expected["points"] = (*lead, points.shape[len(lead)] if points.ndim == len(lead) + 2 else "m", 3)
        for key in self._keys:
            if out[key].shape != expected[key]:
                raise ValueError(f"obs[{key!r}] must have shape {expected[key]}, got {out[key].shape}")
        if goal_size == 7 and _quaternion_norm_error(goal) > 2e-6:
            raise ValueError("obs['goal'][3:] must be a unit quaternion (x, y, z, w)")
        return out, batched

    def _finite(self, result: np.ndarray, obs: dict) -> np.ndarray:
        """``result``, or ValueError naming the first non-finite observation key."""
        flat = result.reshape(-1)
        if math.isfinite(sum(flat.tolist())) or np.isfinite(flat).all():  # the sum is faster
            return result
        self._check_finite(obs)
        raise ValueError("the command overflowed: the observation is finite but too large")

    def _check_finite(self, obs: dict) -> None:
        """ValueError naming the first observation key with a NaN or inf entry."""
        for key in self._keys:
            if not np.isfinite(obs[key]).all():
                raise ValueError(f"obs[{key!r}] must be finite")

    # -- the interface --------------------------------------------------------------------

    def command(self, obs) -> np.ndarray:
        """Physical command (n,), or (B, n) for a batched observation."""
        obs, batched = self._check_obs(obs)
        if not batched:
            return self._finite(self._command(obs), obs)
        rows = [self._command({k: v[i] for k, v in obs.items()}) for i in range(len(obs["q"]))]
        return self._finite(np.array(rows).reshape(-1, self.n), obs)

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        """SB3's signature: normalised action clip(command / action_scale, -1, 1), and ``state``."""
        action = np.array(self.command(obs), dtype=np.float64)  # a new C-contiguous array, whatever _command returns
        _normalise(action.reshape(-1, self.n), self.action_scale)
        return action, state

    def storage(self, obs, check: bool = True) -> np.ndarray | float:
        """Storage function V of eq 10: gamma U + 1/2 qd^T B qd (B = I on acceleration arms,
        Remark 4), plus the policy's own potential where it has one. ``check=False`` trusts
        ``obs`` (an env's own unbatched observation) and skips the checks."""
        if not check:
            return float(self._storage(obs))
        obs, batched = self._check_obs(obs)
        self._check_finite(obs)  # first: the model's own checks would name q or qd, not the key
        if not batched:
            return float(self._finite(np.float64(self._storage(obs)), obs))
        values = [self._storage({k: v[i] for k, v in obs.items()}) for i in range(len(obs["q"]))]
        return self._finite(np.array(values, dtype=np.float64), obs)

    def _storage(self, obs) -> float:
        q, qd = obs["q"], obs["qd"]
        kin = self.robot.kinematics(q)
        kinetic = self.robot.kinetic_energy(q, qd) if self.control_mode == "torque" else 0.5 * (qd @ qd)
        potential = attractive_potential(kin.ee_position, kin.ee_rotation, kin.ee_jacobian, obs["goal"], self.k_p,
                                         self.k_o, self.zeta)
        return self.gamma * potential + kinetic + self._extra_potential(kin, obs)

    def _extra_potential(self, kin: KinematicsResult, obs) -> float:
        return 0.0

    def _compensation(self, kin: KinematicsResult, obs) -> np.ndarray:
        """The command's compensation term as a new array, into which the compiled laws add the
        rest: g(q) on torque arms, J^T h_ext on acceleration arms where the policy reads the
        wrench, else zeros."""
        if self.control_mode == "torque":
            return self.robot.gravity(obs["q"]).copy()
        if self.uses_wrench:
            return obs["wrench"] @ kin.ee_jacobian
        return np.zeros(self.n)

    def _command(self, obs) -> np.ndarray:
        raise NotImplementedError


@njit
def _normalise(commands, action_scale) -> None:
    """In place, each row (n,) of ``commands`` -> clip(row / action_scale, -1, 1)."""
    for b in range(commands.shape[0]):
        for i in range(commands.shape[1]):
            commands[b, i] = min(max(commands[b, i] / action_scale[i], -1.0), 1.0)


@njit
def add_attractive_damping(position, rotation, jac, goal, qd, k_d, gamma, k_p, k_o, zeta, gradient, out) -> None:
    """out += (gamma (-grad U)^T - ``gradient``) - K_D qd: the attractive law of eq 18-19 at the
    end-effector pose (:func:`~dfgym.policies.attractive.attractive_into`), less the gradient
    (n,) of a further potential, with joint damping."""
    n = qd.shape[0]
    minus_gradient, e_p = np.empty(n), np.empty(min(goal.shape[0], 3))
    attractive_into(position, rotation, jac, goal, k_p, k_o, zeta, minus_gradient, e_p)
    for i in range(n):
        out[i] += (gamma * minus_gradient[i] - gradient[i]) - damping_row(k_d, qd, i)


@njit
def damping_row(k_d, qd, i) -> float:
    """Row i of the damping term K_D qd (eq 9), summed in joint order."""
    total = 0.0
    for j in range(qd.shape[0]):
        total += k_d[i, j] * qd[j]
    return total


HELD_DAMPING_LIMIT = 2.0
"""A torque -K_D qd held over dt damps the joints only while dt max eig(B(q)^-1 K_D) < 2: one
explicit step of B qdd = -K_D qd multiplies qd by 1 - dt lambda, which alternates in sign above
1 and grows in size above 2, where the damping itself pumps energy."""
DAMPING_SAMPLES = 512
"""Configurations, uniform in the joint limits (seed 0), at which :data:`HELD_DAMPING_LIMIT` is checked."""


_HELD_DAMPING_WORST: dict[tuple[str, str, bytes], float] = {}
"""max eig(B(q)^-1 K_D) over the samples, by (URDF, end-effector frame, K_D): computed once per
process (~10 ms), not for every policy built (two per evaluated episode)."""


def _check_held_damping(robot: RobotModel, k_d: np.ndarray, dt: float) -> None:
    """ValueError naming k_d if dt max eig(B(q)^-1 K_D) >= HELD_DAMPING_LIMIT at some sampled q."""
    key = (str(robot.urdf_path), robot.ee_frame, k_d.tobytes())
    worst = _HELD_DAMPING_WORST.get(key)
    if worst is None:
        rng = np.random.default_rng(0)
        worst = _HELD_DAMPING_WORST[key] = max(
            float(np.linalg.eigvals(np.linalg.solve(robot.mass_matrix(q), k_d)).real.max())
            for q in rng.uniform(robot.q_lower, robot.q_upper, (DAMPING_SAMPLES, robot.nq)))
    if dt * worst >= HELD_DAMPING_LIMIT:
        raise ValueError(f"k_d: held for control_dt = {dt} s, dt max eig(B(q)^-1 K_D) reaches {dt * worst:.2f} "
                         f">= {HELD_DAMPING_LIMIT} on {robot.name!r} (over {DAMPING_SAMPLES} configurations): the "
                         f"damping would be unstable; lower k_d or control_dt")


def _quaternion_norm_error(goal: np.ndarray) -> float:
    """Largest | |quat|^2 - 1 | of the quaternion goal(s) ``goal[..., 3:]``."""
    if goal.ndim == 1:
        x, y, z, w = goal[3:].tolist()
        return abs(x * x + y * y + z * z + w * w - 1.0)
    return float(np.abs(np.einsum("...i,...i", goal[..., 3:], goal[..., 3:]) - 1.0).max())

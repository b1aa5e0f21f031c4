"""The paper's closed-loop claims as tests, on the simulated envs under the reference controller.

- Theorem 3.3 / eq 12 with T_ext = 0: along PlanarReach-v1 and PlanarMoving-v1 the storage V of
  eq 10 never rises by more than the integration error, and obeys the energy balance
  dV/dt = -qd^T K_D qd - beta lambda2 DDF step by step; V falls to a small fraction of V(0)
  and the arm reaches the goal (Corollary 3.4).
- Remark 1, inequality (13): with random forces applied at the end effector through PyBullet,
  V(t) - V(t0) <= int qd^T T_ext along the trajectory, within the integration error.
- Section 4 / Fig. 3: FIRAS steepest descent (eq 17) stops in a local minimum away from the goal;
  the passivity controller reaches it.
- Section 6 / Fig. 6-8: on IRB140Cycle-v1 the controller completes the cycle with the human
  absent, slows down while the human works beside the table (the danger field rises), yields to
  the balloon (goal not reached while in contact) and stays inside the joint position and speed
  limits.

Every run prints the smallest robot-obstacle (or robot-human) surface distance and the number
of steps in collision (``pytest -s`` shows them), and asserts what was measured.

- Discrete time: the IRB-140's held eq 20 form at eps 0.1-1.0 on the cycle, the planar arm's
  held torque at eps 0.1-1.0, and the planar spec's gain limits (passive at the limit, not
  beyond it); the Panda's FrankaReach runs and its inequality (13).

Runtime: the planar runs of 48 s simulated and the IRB-140 and Panda runs take seconds each;
runs shared by several tests are made once per module (fixtures).
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pybullet as p
import pytest

import dfgym  # noqa: F401  (registers the ids)
from dfgym.metrics import max_storage_increase, passivity_slack
from dfgym.planar_scenarios import link_surface_distance
from dfgym.policies import FieldGain, PassivityController, firas_descent
from dfgym.robots.irb140 import HUMAN_CELL
from dfgym.sim.human_scripts import CELL_RADIUS
from dfgym.tasks.cycle import LEG_TIMEOUT, REPETITIONS
from dfgym.tasks.reach_point import SUCCESS_TOLERANCE
from dfgym.tasks.reach_pose import POSITION_TOLERANCE

CYCLE_GOALS = HUMAN_CELL.cycle_goals

# Integration error of the storage V (eq 10) per 4 ms control step without external forces.
# The torque is held (zero-order hold) over the step while PyBullet integrates eq 8 with two
# semi-implicit Euler steps of h = 2 ms (qd += h qdd, then q += h qd). V changes by
# -int (qd^T K_D qd + beta lambda2 DDF) dt (eq 12) plus an O(dt^2) error: at the first step from
# rest qd jumps from 0, q moves 3 h^2 qdd instead of the 2 h^2 qdd of a linear qd, and the
# trapezoid rule on the dissipation misses a third of the step's energy; later steps are smooth.
# Measured on both planar envs (seed 0): the eq 12 residual per step is at most 1.7e-5 J (at
# the first step; below 1e-4 of the step's dissipation elsewhere) and V never rises at all
# (largest step change -1.6e-6 J, at the last step). Bound: 3x the largest residual.
STEP_ERROR = 5e-5  # J per step
# Worst violation of (13) allowed with external forces: the same start-up error grows with the
# force (its work in the first step is missed the same way) and the trapezoid rule on
# qd^T T_ext sampled every 4 ms adds O(dt^2). Measured with |f_x|, |f_y| <= 4 N at the tip
# (force seeds 0-5, first 10 s): per-step energy-balance residual <= 1.4e-4 J (seed 1, second
# step), worst slack of (13) 4.7e-5 J (seed 0, used here). Bound: 2x the largest residual.
# Stronger forces (8 N) push joint 1 (starting 0.35 rad from -pi) onto its limit, whose
# constraint torque is an external torque this test does not measure.
SLACK_ERROR = 3e-4  # J
FORCE_AMPLITUDE = 4.0  # N, bound of each component of the random tip force
FORCE_SECONDS = 10.0  # s of the external-force run: (13) holds for every t >= t0
# The position/velocity loops of Fig. 4 track a reference clipped to the speed limits; the
# measured speed may exceed the reference by the loop's tracking error. Allowed: 1 % of qd_max.
# This bound does not bind in the cycle (measured peak: 28 % of qd_max on joint 1): it says the
# controller keeps far from the limits. That the clipping itself works, and what the loop's
# overshoot is when the limit binds (4 %), is tests/test_limits.py's.
SPEED_TOLERANCE = 0.01


# ------------------------------------------------------------------------------- planar
class TipForce:
    """Random smooth force f(t) (N; in the arm's plane on the planar arm) applied at the end effector.

    Installed on ``env.unwrapped.arm.before_step``, so it is applied through
    ``p.applyExternalForce`` before each 2 ms physics step (PyBullet clears external forces
    after every ``stepSimulation``), at the end-effector position of that substep; its joint
    torque is T_ext = J_p(q)^T f (Pinocchio's end-effector Jacobian, world axes).
    f(t) = sum of three sinusoids per axis, periods 1-6 s, seeded; |f_x|, |f_y| (, |f_z|) <= amplitude.
    """

    def __init__(self, env, amplitude: float, seed: int) -> None:
        base = env.unwrapped
        self._base, self._cid, self._body = base, base.world.id, base.arm.body
        self._model = base.robot_model
        names = [p.getJointInfo(self._body, j, physicsClientId=self._cid)[12].decode()
                 for j in range(p.getNumJoints(self._body, physicsClientId=self._cid))]
        self._link = names.index(self._model.ee_frame)
        rng = np.random.default_rng(seed)
        self._axes = 2 if base.task.goal_dim == 2 else 3
        weights = rng.uniform(0.3, 1.0, (3, self._axes))
        self._amplitude = amplitude * weights / weights.sum(axis=0)
        self._omega = 2.0 * np.pi / rng.uniform(1.0, 6.0, (3, self._axes))
        self._phase = rng.uniform(0.0, 2.0 * np.pi, (3, self._axes))
        self._send = base.arm.before_step
        base.arm.before_step = self._before_step

    def force(self, t: float) -> np.ndarray:
        f = (self._amplitude * np.sin(self._omega * t + self._phase)).sum(axis=0)
        return f if self._axes == 3 else np.append(f, 0.0)

    def joint_torque(self, q: np.ndarray, t: float) -> np.ndarray:
        return self._model.kinematics(q).ee_jacobian[:3].T @ self.force(t)

    def _before_step(self) -> None:
        self._send()
        base = self._base
        q, _ = base.arm.state()
        t = base.time - base.physics_dt  # the env advances its clock before stepping
        position = self._model.kinematics(q).ee_position
        p.applyExternalForce(self._body, self._link, self.force(t).tolist(), position.tolist(),
                             p.WORLD_FRAME, physicsClientId=self._cid)


def rollout(env_id: str, force_amplitude: float = 0.0, max_seconds: float | None = None, seed: int = 0,
            **env_kwargs) -> dict:
    """Passivity controller from ``seed`` until the episode ends or max_seconds."""
    env = gym.make(env_id, **env_kwargs)
    obs, info = env.reset(seed=seed)
    base = env.unwrapped
    policy = PassivityController.from_env(env)
    tip = TipForce(env, force_amplitude, seed=0) if force_amplitude else None
    lambda2 = base.danger_field_params.lambda2

    def sample(obs, info):
        qd = obs["qd"]
        out["V"].append(policy.storage(obs))
        # dissipation rate of eq 12: qd^T K_D qd + beta lambda2 DDF (alpha P(qd) does no work)
        ddf = obs["ddf"].sum()
        beta = policy.beta.factor * ddf if isinstance(policy.beta, FieldGain) else policy.beta
        out["D"].append(qd @ policy.k_d @ qd + beta * lambda2 * ddf)
        out["P"].append(qd @ tip.joint_torque(obs["q"], base.time) if tip else 0.0)
        out["min_distance"].append(info["min_distance"])
        out["collision"].append(info["cost_collision"])
        out["contact_force"].append(info["contact_force"])
        out["danger_field"].append(info["danger_field"])
        out["q"].append(obs["q"])

    out = {k: [] for k in ("V", "D", "P", "min_distance", "collision", "contact_force", "danger_field", "q")}
    sample(obs, info)
    steps = math.inf if max_seconds is None else round(max_seconds / base.control_dt)
    terminated = truncated = False
    k = 0
    while not (terminated or truncated) and k < steps:
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        sample(obs, info)
        k += 1
    run = {key: np.array(v) for key, v in out.items()}
    run.update(dt=base.control_dt, time=base.time, success=info["is_success"], error=info["task_error"],
               terminated=terminated, q_lower=base.robot_model.q_lower, q_upper=base.robot_model.q_upper)
    env.close()
    print(f"\n{env_id} seed {seed} force {force_amplitude} N: {run['time']:.2f} s, success {run['success']}, "
          f"final error {run['error']:.4f} m, V {run['V'][0]:.4f} -> {run['V'][-1]:.5f} J, "
          f"max dV {max_storage_increase(run['V']):.3g} J, min distance {run['min_distance'].min():.4f} m, "
          f"collision steps {int(np.count_nonzero(run['collision']))}")
    return run


@pytest.fixture(scope="module", params=["dfgym/PlanarReach-v1", "dfgym/PlanarMoving-v1"])
def free_run(request):
    return rollout(request.param, perturb=False)


def test_storage_never_rises_and_tends_to_zero(free_run):
    """Theorem 3.3 and Corollary 3.4 (T_ext = 0): dV <= integration error, V -> 0, goal reached."""
    v, d, dt = free_run["V"], free_run["D"], free_run["dt"]
    assert max_storage_increase(v) <= STEP_ERROR
    # eq 12 step by step: dV = -int (qd^T K_D qd + beta lambda2 DDF) dt (trapezoid rule)
    residual = np.diff(v) + 0.5 * dt * (d[1:] + d[:-1])
    assert np.abs(residual).max() <= STEP_ERROR
    # V falls to gamma U at the success tolerance: U = 1/2 0.02^2 / (0.02^2 + 1), 0.07 % of V(0)
    assert free_run["success"] and free_run["terminated"]
    assert free_run["error"] < SUCCESS_TOLERANCE
    assert v[-1] < 0.01 * v[0]
    ten_seconds = round(10.0 / dt)
    assert v[ten_seconds] < 0.5 * v[0]  # measured 0.34 V(0) at 10 s
    # what the law does not guarantee, measured: no contact with the posts in these runs
    assert not free_run["collision"].any() and not free_run["contact_force"].any()
    assert free_run["min_distance"].min() > 0.0


@pytest.fixture(scope="module")
def forced_run():
    return rollout("dfgym/PlanarReach-v1", FORCE_AMPLITUDE, FORCE_SECONDS, perturb=False)


def test_inequality_13_with_external_forces(forced_run):
    """Remark 1: V(t) - V(t0) <= int_t0^t qd^T T_ext for all t0 <= t, within the integration error."""
    v, power, dt = forced_run["V"], forced_run["P"], forced_run["dt"]
    # T_ext is only the applied force: the arm must not touch the posts or its joint limits
    # (contact and limit-constraint torques would add to it)
    assert not forced_run["contact_force"].any()
    q = forced_run["q"]
    assert min((q - forced_run["q_lower"]).min(), (forced_run["q_upper"] - q).min()) > 0.05  # measured 0.29 rad
    slack = passivity_slack(v, power, dt)
    print(f"inequality (13): worst slack {slack:.3g} J (bound {SLACK_ERROR:g} J)")
    assert slack <= SLACK_ERROR
    # and eq 12 with the applied torque, step by step: dV = int (qd^T T_ext - dissipation) dt
    residual = np.diff(v) - 0.5 * dt * (power[1:] + power[:-1] - forced_run["D"][1:] - forced_run["D"][:-1])
    assert np.abs(residual).max() <= SLACK_ERROR
    # the test is not vacuous: the forces pump energy in and V rises by far more than the bound
    rise = passivity_slack(v, np.zeros_like(v), dt)  # max over t0 <= t of V(t) - V(t0)
    print(f"largest rise of V: {rise:.3g} J, largest one-step rise {max_storage_increase(v):.3g} J")
    assert rise > 100 * SLACK_ERROR
    assert power.max() > 0.5  # W


def test_firas_trapped_while_passivity_reaches_goal():
    """Section 4, Fig. 3: steepest descent on gamma U + U_rep (eq 17) stops at a local minimum."""
    env = gym.make("dfgym/PlanarReach-v1", perturb=False)
    obs, _ = env.reset(seed=0)
    base = env.unwrapped
    robot, params = base.robot_model, base.danger_field_params
    env.close()
    goal, points = obs["goal"], obs["points"]
    result = firas_descent(robot, goal, points, obs["q"], params)
    q_min = result.path[-1]
    print(f"\nFIRAS descent: {len(result.path)} iterates, final error {result.error:.4f} m, "
          f"gradient norm {result.gradient_norm:.3g}, potential {result.potential:.4f}")
    assert result.error > 5 * SUCCESS_TOLERANCE  # measured 0.202 m
    # what eq 17 does not guarantee either, measured: the descent's iterates cut through a post
    # (surface clearance -0.064 m at iterate 5: the repulsion of eq 17 is bounded, SDF_j <= 1/eps
    # per segment, and gamma U outweighs it); the local minimum itself is clear of the posts
    clearance = np.array([link_surface_distance(q, base.cell.scenario.obstacles) for q in result.path])
    print(f"FIRAS descent clearance: min {clearance.min():.4f} m at iterate {clearance.argmin()}, "
          f"final {clearance[-1]:.4f} m")
    assert clearance[-1] > 0.1  # measured 0.190 m
    assert result.gradient_norm < 1e-5  # a stationary point (measured 1.6e-7)

    def potential(q):
        return firas_descent(robot, goal, points, q, params, iterations=0).potential

    # a minimum, not a saddle: the potential rises in every direction around it
    for angle in np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False):
        assert potential(q_min + 1e-3 * np.array([np.cos(angle), np.sin(angle)])) > result.potential
    # ... and only a local one: the elbow-down goal configuration is a global minimum (0)
    x, y = goal
    q2 = -math.acos((x * x + y * y - 2.0) / 2.0)  # two 1 m links
    q1 = math.atan2(y, x) - math.atan2(math.sin(q2), 1.0 + math.cos(q2))
    assert potential(np.array([q1, q2])) < 1e-3 < result.potential


def test_passivity_reaches_where_firas_is_trapped(free_run):
    """The same start and goal as the FIRAS descent: eq 9 reaches the success tolerance."""
    assert free_run["success"] and free_run["error"] < SUCCESS_TOLERANCE
    assert free_run["time"] < 55.0  # measured 48.2 s (Reach), 48.1 s (Moving, seed 0)


# ------------------------------------------------------------------------------- IRB-140
ABSENT = dict(human_script="static", human_params={"position": (1.2, -3.5), "heading": math.pi / 2})
"""The human standing where the walk-in script starts, 3.7 m from the base, outside the cell."""


def test_firas_acts_in_the_human_cell():
    """FIRAS with its IRB-140 defaults (rho_0 = 0.4 m, eta = 100) is not PD: on the cycle's
    seed 1 PD runs into the operator (beyond ISO/TS 15066's transient force limits), FIRAS keeps
    > 2 cm farther and never touches them."""
    from dfgym import policy_specs
    from dfgym.evaluation import EpisodeTask, run_episode

    pd, firas = (run_episode(EpisodeTask("dfgym/IRB140Cycle-v1", policy_specs.parse_policy(name), 1)).metrics
                 for name in ("pd", "firas"))
    assert pd["peak_force_human"] > 300.0 and pd["pfl_force_violation_steps"] > 10
    assert firas["peak_force_human"] == 0.0 and firas["peak_force_environment"] == 0.0
    assert firas["pfl_force_violation_steps"] == 0.0
    assert firas["min_distance"] > pd["min_distance"] + 0.02


def cycle_rollout(**kwargs) -> dict:
    """Section 6's experiment (its fixed operator) unless ``kwargs`` say otherwise."""
    env = gym.make("dfgym/IRB140Cycle-v1", **{"human_script": "walk_in_and_leave", **kwargs})
    obs, info = env.reset(seed=0)
    base = env.unwrapped
    model = base.robot_model
    policy = PassivityController.from_env(env)
    rows = {k: [] for k in ("t", "leg", "q", "qd", "x", "speed", "df", "force", "wrench", "error",
                            "distance", "collision", "balloon", "unwanted", "torso")}
    terminated = truncated = False
    while not (terminated or truncated):
        leg = base.task.leg
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        kin = model.kinematics(obs["q"])
        for key, value in (("t", base.time), ("leg", leg), ("q", obs["q"]), ("qd", obs["qd"]),
                           ("x", kin.ee_position.copy()), ("speed", np.linalg.norm(kin.ee_jacobian[:3] @ obs["qd"])),
                           ("df", info["danger_field"]), ("force", info["contact_force"]),
                           ("wrench", obs["wrench"]), ("error", info["task_error"]),
                           ("distance", info["min_distance"]), ("collision", info["cost_collision"]),
                           ("balloon", info["contact_force_balloon"]),
                           ("unwanted", info["contact_force_human"] + info["contact_force_environment"]),
                           ("torso", np.hypot(*obs["points"][4, :2]))):
            rows[key].append(value)
    run = {k: np.array(v) for k, v in rows.items()}
    run.update(cycles=info["cycles"], goals_reached=info["goals_reached"], success=info["is_success"],
               q_lower=model.q_lower, q_upper=model.q_upper, qd_max=model.qd_max)
    env.close()
    legs = run["leg"]
    run["duration"] = np.array([np.count_nonzero(legs == i) for i in range(2 * REPETITIONS)]) * base.control_dt
    run["joint_speed"] = np.array([np.linalg.norm(run["qd"][legs == i], axis=1).mean() for i in range(2 * REPETITIONS)])
    print(f"\nIRB140Cycle {kwargs.get('human_script', 'walk_in_and_leave')}: {run['t'][-1]:.2f} s, cycles "
          f"{run['cycles']}, goals reached {run['goals_reached']}, leg durations {np.round(run['duration'], 2)}, "
          f"mean |qd| per leg {np.round(run['joint_speed'], 3)}, peak contact force {run['force'].max():.1f} N, "
          f"min distance to the human {run['distance'].min():.3f} m, "
          f"collision steps {int(np.count_nonzero(run['collision']))}")
    return run


@pytest.fixture(scope="module")
def cycle_with_human():
    return cycle_rollout()


@pytest.fixture(scope="module")
def cycle_without_human():
    return cycle_rollout(**ABSENT)


def _balloon_legs_timed_out(run) -> None:
    # legs 4 and 6 go to the first goal, where the balloon lies from the third repetition on
    reached = run["duration"] < LEG_TIMEOUT - 0.01
    assert list(np.flatnonzero(~reached)) == [4, 6]
    assert run["goals_reached"] == 2 * REPETITIONS - 2
    assert not run["success"]  # success is all eight legs reached (the validity issue)


def _touches_the_balloon_only(run):
    """Contacts (collision steps) with the balloon, no force from the human, table or pedestal."""
    assert run["collision"].any() and run["balloon"].any() and not run["unwanted"].any()


def test_cycle_completes_with_human_absent(cycle_without_human):
    run = cycle_without_human
    assert run["cycles"] == REPETITIONS
    _balloon_legs_timed_out(run)
    _touches_the_balloon_only(run)
    # legs without contact take 2.6-3.8 s (measured); the whole cycle well within the time limit
    assert run["t"][-1] < 40.0


def test_cycle_slows_down_while_human_near(cycle_with_human, cycle_without_human):
    """Section 6, Fig. 6-7: the danger field on the human rises and the robot moves more slowly."""
    run, free = cycle_with_human, cycle_without_human
    assert run["cycles"] == REPETITIONS
    _balloon_legs_timed_out(run)
    legs, df = run["leg"], run["df"]
    # the human's torso is inside the cell from about 7 s to 33 s (second and third repetition)
    inside = run["torso"] < CELL_RADIUS
    t_in = run["t"][inside]
    print(f"human inside the cell {t_in[0]:.2f}-{t_in[-1]:.2f} s; mean DF inside {df[inside].mean():.2f}, "
          f"outside {df[~inside].mean():.2f}")
    assert 6.5 < t_in[0] < 7.5 and 32.5 < t_in[-1] < 33.5
    present, absent = np.isin(legs, [2, 3, 4, 5]), np.isin(legs, [0, 1, 7])
    assert df[present].mean() > 3.0 * df[absent].mean()  # measured 17.4 vs 2.4
    # speed on the legs to the second goal (no balloon there): legs 3 and 5 with the human at the
    # table, legs 1 and 7 without; and against the same legs of the human-absent run
    speed = run["joint_speed"]
    assert max(speed[3], speed[5]) < 0.85 * min(speed[1], speed[7])  # measured 0.49-0.51 vs 0.67-0.69
    assert max(speed[3] / free["joint_speed"][3], speed[5] / free["joint_speed"][5]) < 0.9
    assert min(run["duration"][3], run["duration"][5]) > 1.3 * max(free["duration"][3], free["duration"][5])
    # what the law does not guarantee, measured: no contact with the human (or the table) in this run
    _touches_the_balloon_only(run)
    assert run["distance"].min() > 0.05  # measured 0.103 m


@pytest.mark.parametrize("which", ["cycle_with_human", "cycle_without_human"])
def test_cycle_complies_with_balloon(which, request):
    """Fig. 7-8: while the tool presses on the balloon, the goal is not reached; forces stay bounded."""
    run = request.getfixturevalue(which)
    contact = run["force"] > 0.0
    assert contact.any()
    assert run["error"][contact].min() > POSITION_TOLERANCE  # measured 0.0176 m at the deepest
    balloon = np.isin(run["leg"], [4, 6])
    assert contact[balloon].mean() > 0.5  # pressing most of those legs (measured 79-88 %)
    # no contact before the balloon is placed (start of the third repetition)
    assert not contact[run["leg"] < 4].any()
    # the sensed force points up (the balloon pushes the tool away from the goal below it)
    assert np.median(run["wrench"][contact & balloon, 2]) > 0.0
    print(f"{which}: peak contact force {run['force'].max():.1f} N, deepest error in contact "
          f"{run['error'][contact].min():.4f} m; tool z at goal {CYCLE_GOALS[0][2]} m")
    assert run["force"].max() < 100.0  # N: soft contact (measured 35-52 N)


@pytest.mark.parametrize("which", ["cycle_with_human", "cycle_without_human"])
def test_cycle_respects_joint_limits(which, request):
    run = request.getfixturevalue(which)
    q, qd = run["q"], run["qd"]
    assert (q >= run["q_lower"]).all() and (q <= run["q_upper"]).all()
    ratio = np.abs(qd) / run["qd_max"]
    margin = min((q - run["q_lower"]).min(), (run["q_upper"] - q).min())
    print(f"{which}: smallest joint-limit margin {margin:.3f} rad, peak |qd| / qd_max {ratio.max():.3f}")
    assert ratio.max() <= 1.0 + SPEED_TOLERANCE


# ------------------------------------------------------------------------------- Franka Panda
# The Panda is torque-controlled like the planar arm (eq 9 with gravity compensation), with one
# 1 ms physics step per control step; its reach goals are drawn among the random-walking human.
FRANKA_STEP_ERROR = 5e-5  # J per step: V never rises by more (measured: below 0 on seeds 0-4)
FRANKA_FORCE = 10.0  # N per component at the tool centre point: more than the attractive law pulls (7.4 N at most)


@pytest.fixture(scope="module", params=range(5))
def franka_run(request):
    return rollout("dfgym/FrankaReach-v1", seed=request.param)


def test_franka_reaches_its_goals_without_touching_the_human(franka_run):
    """Seeds 0-4: the goal reached, V never rising (Theorem 3.3), no contact with the human."""
    assert franka_run["success"] and franka_run["terminated"]
    assert max_storage_increase(franka_run["V"]) <= FRANKA_STEP_ERROR
    assert not franka_run["collision"].any() and not franka_run["contact_force"].any()
    assert franka_run["min_distance"].min() > 0.0


def test_franka_inequality_13_with_external_forces():
    """Remark 1 on the Panda: V(t) - V(t0) <= int qd^T T_ext under a random force at the tool."""
    run = rollout("dfgym/FrankaReach-v1", FRANKA_FORCE, FORCE_SECONDS, seed=0, **ABSENT)
    v, power, dt = run["V"], run["P"], run["dt"]
    assert not run["contact_force"].any()
    q = run["q"]
    assert min((q - run["q_lower"]).min(), (run["q_upper"] - q).min()) > 0.05
    slack = passivity_slack(v, power, dt)
    rise = passivity_slack(v, np.zeros_like(v), dt)
    print(f"Franka inequality (13): worst slack {slack:.3g} J (bound {SLACK_ERROR:g} J), largest rise of V {rise:.3g} J")
    assert slack <= SLACK_ERROR
    assert rise > 100 * SLACK_ERROR  # not vacuous: the force pumps energy in


def _passivity_record(env_id: str, steps: int | None, env_kwargs=None, **gains):
    """The recorder's record of the passivity controller with ``gains`` from seed 0, for
    ``steps`` steps or until the episode ends (None: the whole episode)."""
    from dfgym.evaluation import storage_function
    from dfgym.recorder import EpisodeRecorder

    env = gym.make(env_id, **(env_kwargs or {}))
    policy = PassivityController.from_env(env, **gains)
    recorder = EpisodeRecorder(env, storage_function(env))
    obs, info = env.reset(seed=0)
    recorder.reset(obs, info)
    done, k = False, 0
    while not done and (steps is None or k < steps):
        obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        recorder.step(obs, info, 0.0)
        done, k = terminated or truncated, k + 1
    env.close()
    return recorder.record()


@pytest.mark.parametrize("eps", [0.1, 0.3, 0.5, 1.0])
def test_cycle_held_steering_stays_passive_at_small_eps(eps):
    """Section 6's cycle at eps 0.1-1.0 under the 4 ms discrete-time form (the steering term as a
    rotation of qd): no contact with the human or the table, the balloon pressed softly, V of
    eq 10 rising only where the contact does work, inequality (13) nearly holding. Applied as one
    explicit step (the continuous-time law), eps 0.3 hits the table at 12.5 kN, V rising by 67 J
    in a step; eps 0.1 at 5.1 kN."""
    record = _passivity_record("dfgym/IRB140Cycle-v1", None, {"eps": eps, "human_script": "walk_in_and_leave"})
    rise = np.diff(record.storage)
    rise[record.new_goal[1:]] = -np.inf  # V is per goal
    free = record.contact_force == 0.0
    print(f"eps {eps}: {record.cycles} cycles, {record.goals_reached} goals, closest {record.human_distance.min():.3f} m, "
          f"peak force {record.contact_force.max():.1f} N, largest V rise {rise.max():.4f} J "
          f"({rise[free].max():.5f} J without contact), slack of (13) "
          f"{passivity_slack(record.storage, record.power, record.dt, record.new_goal):.4f} J")
    assert record.cycles == REPETITIONS
    by_kind = record.contact_force_by_kind
    assert not by_kind["human"].any() and not by_kind["environment"].any()  # no human, no table or pedestal
    assert record.collision.any() and by_kind["balloon"].any()  # the balloon, pressed
    assert record.contact_force.max() < 100.0  # the balloon (measured 33-35 N)
    assert record.human_distance.min() > 0.1  # measured 0.103-0.170 m
    assert rise[free].max() < 0.01  # J: measured -4e-4 at eps >= 0.3, 8.5e-3 at 0.1 (the 40 rad/s^2 limit)
    assert max_storage_increase(record.storage, record.new_goal) < 0.2  # contact onsets: 0.010-0.151 J
    assert passivity_slack(record.storage, record.power, record.dt, record.new_goal) < 0.2  # 0.075-0.154 J


@pytest.mark.parametrize("eps", [0.1, 0.3, 0.5, 1.0])
def test_planar_held_torque_law_stays_passive(eps):
    """The planar arm's torque held over 4 ms (PyBullet integrating at 2 ms) keeps V of eq 10
    falling at every step and (13) holding at eps 0.1-1.0 while the posts move past the arm
    (measured: V falls by at least 4.6e-5 J a step, slack 0)."""
    record = _passivity_record("dfgym/PlanarMoving-v1", 3000, {"eps": eps})
    assert record.min_distance.min() < 0.15  # the field acts: the arm passes within 15 cm of a post
    assert max_storage_increase(record.storage) < 0.0
    assert passivity_slack(record.storage, record.power, record.dt) <= 1e-9


@pytest.mark.parametrize("gain, inside, outside, env_id, steps", [
    ("beta", 50.0, 200.0, "dfgym/PlanarMoving-v1", 1500),
    ("alpha", 100.0, 200.0, "dfgym/PlanarRandom-v1", 3000),
])
def test_planar_gain_limits_mark_where_passivity_ends(gain, inside, outside, env_id, steps):
    """The planar spec's max_gains (docs/measurements.md) hold the loop passive: at the limit
    (13) holds to 1e-3 J; beyond it, allowed here by allow_unstable=True, (13) fails by more
    than docs/measurements.md's 0.15 J tolerance within the first 6-12 s (measured: beta 200
    0.76 J, alpha 200 4.6 J). Without allow_unstable the outside value is refused by name."""
    env = gym.make(env_id)
    with pytest.raises(ValueError, match=rf"{gain} = {outside}: above {inside}, .*allow_unstable=True"):
        PassivityController.from_env(env, **{gain: outside})
    env.close()
    slack = {value: passivity_slack((r := _passivity_record(env_id, steps, allow_unstable=True, **{gain: value})).storage,
                                    r.power, r.dt) for value in (inside, outside)}
    print(f"{env_id} {gain}: slack of (13) {slack[inside]:.3g} J at {inside}, {slack[outside]:.3g} J at {outside}")
    assert slack[inside] < 1e-3
    assert slack[outside] > 0.15

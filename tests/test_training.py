"""RL baselines: the wrappers, the Lagrangian update, ``dfgym train`` runs, the shipped agents."""

import csv
import json
import math

import gymnasium as gym
import numpy as np
import pytest
import torch

import dfgym  # noqa: F401  (registers the envs)
from dfgym import policy_specs
from dfgym.__main__ import main
from dfgym.evaluation import EpisodeTask, run_episode
from dfgym.lagrangian import DualAscent
from dfgym.training import ALGOS, config_path, load_recipe
from dfgym.wrappers import AgentObservation, CostPenalty, DecisionPeriod, PrecisionShaping

PLANAR = "dfgym/PlanarReach-v1"


# ------------------------------------------------------------------ the Lagrangian update
def test_dual_ascent_constant_violation_grows_linearly_then_saturates():
    m = DualAscent(cost_limit=10.0, lr=0.1, lambda_max=2.0)
    values = [m.update([14.0, 16.0]) for _ in range(8)]  # mean 15: +0.5 per update
    assert values == pytest.approx([0.5, 1.0, 1.5, 2.0, 2.0, 2.0, 2.0, 2.0])


def test_dual_ascent_projects_onto_zero_below_the_limit():
    m = DualAscent(cost_limit=10.0, lr=0.1, initial=0.3)
    assert [m.update([8.0]) for _ in range(3)] == pytest.approx([0.1, 0.0, 0.0])


def test_dual_ascent_matches_the_recursion_on_a_random_series():
    rng = np.random.default_rng(0)
    limit, lr, lam_max = 25.0, 0.02, 5.0
    m = DualAscent(limit, lr, initial=1.0, lambda_max=lam_max)
    expected = 1.0
    for _ in range(200):
        costs = rng.gamma(2.0, 12.5, size=rng.integers(0, 4))  # mean cost 25, sometimes no episode
        if costs.size:
            expected = min(max(expected + lr * (costs.mean() - limit), 0.0), lam_max)
        assert m.update(costs) == pytest.approx(expected, abs=1e-12)


def test_dual_ascent_without_episodes_keeps_lambda():
    m = DualAscent(cost_limit=1.0, lr=1.0, initial=0.7)
    assert m.update([]) == 0.7


@pytest.mark.parametrize("kwargs, name", [
    ({"cost_limit": -1.0, "lr": 0.1}, "cost_limit"),
    ({"cost_limit": 1.0, "lr": 0.0}, "lr"),
    ({"cost_limit": 1.0, "lr": float("nan")}, "lr"),
    ({"cost_limit": 1.0, "lr": 0.1, "initial": -0.1}, "initial"),
    ({"cost_limit": 1.0, "lr": 0.1, "initial": 5.0, "lambda_max": 1.0}, "initial"),
])
def test_dual_ascent_rejects_bad_parameters(kwargs, name):
    with pytest.raises(ValueError, match=name):
        DualAscent(**kwargs)


@pytest.mark.parametrize("costs", [[1.0, float("nan")], [-1.0], [[1.0]]])
def test_dual_ascent_rejects_bad_costs(costs):
    with pytest.raises(ValueError, match="episode_costs"):
        DualAscent(1.0, 0.1).update(costs)


# ------------------------------------------------------------------ wrappers
def test_decision_period_equals_repeating_the_action():
    action = np.array([0.3, -0.2], dtype=np.float32)
    raw = gym.make(PLANAR)
    raw.reset(seed=3)
    rewards, costs = [], []
    for _ in range(7):
        obs_raw, reward, *_, info = raw.step(action)
        rewards.append(reward)
        costs.append(info["cost"])
    held = DecisionPeriod(gym.make(PLANAR), 7)
    held.reset(seed=3)
    obs, reward, terminated, truncated, info = held.step(action)
    for key in obs:
        assert np.array_equal(obs[key], obs_raw[key])
    assert reward == pytest.approx(sum(rewards), abs=1e-12)
    assert info["cost"] == pytest.approx(sum(costs), abs=1e-15)
    assert not (terminated or truncated)


def test_decision_period_stops_at_the_time_limit():
    env = DecisionPeriod(gym.make(PLANAR, max_episode_steps=25), 10)
    env.reset(seed=0)
    flags = [env.step(np.zeros(2, dtype=np.float32))[3] for _ in range(3)]
    assert flags == [False, False, True]  # 10 + 10 + 5 control steps
    assert env.unwrapped.time == pytest.approx(25 * env.unwrapped.control_dt)


@pytest.mark.parametrize("period", [0, 1.5, True, -3])
def test_decision_period_rejects_bad_periods(period):
    with pytest.raises(ValueError, match="period"):
        DecisionPeriod(gym.make(PLANAR), period)


def test_cost_penalty_and_episode_cost():
    env = CostPenalty(gym.make(PLANAR, max_episode_steps=30), cost_coef=0.5)
    env.reset(seed=0)
    total = 0.0
    for _ in range(30):
        _, reward, terminated, truncated, info = env.step(np.array([0.5, 0.5], dtype=np.float32))
        total += info["cost"]
        assert reward == pytest.approx(info["task_reward"] - 0.5 * info["cost"], abs=1e-12)
    assert truncated and info["episode_cost"] == pytest.approx(total, rel=1e-12)
    env.set_cost_coef(2.0)
    assert env.cost_coef == 2.0
    with pytest.raises(ValueError, match="cost_coef"):
        env.set_cost_coef(-1.0)


def test_agent_observation_scaling():
    env = AgentObservation(gym.make("dfgym/IRB140Reach-v1"))
    inner = env.env
    obs_dict, _ = inner.reset(seed=1)
    obs_dict, *_ = inner.step(np.full(6, 0.5, dtype=np.float32))
    vector = env.observation(obs_dict)
    speed = inner.unwrapped.robot_model.qd_max
    expected = np.concatenate([
        (obs_dict[k] / speed if k == "qd" else np.log1p(obs_dict[k]) if k in ("sdf", "ddf")
         else obs_dict[k] / 100.0 if k == "wrench" else obs_dict[k]).ravel()
        for k in inner.observation_space.spaces
    ]).astype(np.float32)
    assert vector.dtype == np.float32 and vector.shape == env.observation_space.shape
    assert np.array_equal(vector, expected)


def _pybullet_ee_position(env):
    """The end-effector frame's position from PyBullet's link state (independent of Pinocchio)."""
    import pybullet as p

    base = env.unwrapped
    cid, body = base._cid, base.arm.body
    names = [p.getJointInfo(body, j, physicsClientId=cid)[12].decode() for j in range(p.getNumJoints(body, physicsClientId=cid))]
    link = names.index(base.robot_model.ee_frame)
    return np.array(p.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=cid)[4])


@pytest.mark.parametrize("env_id, n, rotation", [(PLANAR, 2, 0), ("dfgym/IRB140Reach-v1", 3, 3)])
def test_agent_observation_goal_offset_is_goal_minus_end_effector(env_id, n, rotation):
    env = AgentObservation(gym.make(env_id), goal_offset=True)
    plain = AgentObservation(gym.make(env_id))
    assert env.observation_space.shape[0] == plain.observation_space.shape[0] + n + rotation
    obs_dict, _ = env.env.reset(seed=3)
    for _ in range(50):
        obs_dict, _, _, _, info = env.env.step(np.full(env.action_space.shape, 0.3, dtype=np.float32))
    vector = env.observation(obs_dict)
    offset = vector[plain.observation_space.shape[0]:]
    assert np.array_equal(vector[:-n - rotation], plain.observation(obs_dict))
    expected = obs_dict["goal"][:n] - _pybullet_ee_position(env)[:n]
    np.testing.assert_allclose(offset[:n], expected, atol=1e-6)
    assert np.linalg.norm(offset[:n]) == pytest.approx(info["task_error"], rel=1e-5)
    if rotation:  # rotating the end effector by the offset gives the goal orientation
        from dfgym.tasks.reach_pose import quaternion_error, rotation_quaternion

        _, ee_rotation = env.unwrapped.robot_model.ee_pose(obs_dict["q"])
        rotvec = offset[n:].astype(np.float64)  # float32 would round the quaternions' dot product
        angle = np.linalg.norm(rotvec)
        axis = rotvec / angle
        k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        rodrigues = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k
        goal_angle = quaternion_error(rotation_quaternion(rodrigues @ ee_rotation), obs_dict["goal"][3:])
        assert goal_angle < 1e-5
        assert angle == pytest.approx(quaternion_error(rotation_quaternion(ee_rotation), obs_dict["goal"][3:]), abs=1e-5)


@pytest.mark.parametrize("env_id, sizes", [(PLANAR, (2,)), ("dfgym/IRB140Reach-v1", (3, 3))])
def test_log_sized_offsets_keep_the_direction_and_log_the_size(env_id, sizes):
    scales = (0.01, 0.05)
    raw = AgentObservation(gym.make(env_id), goal_offset=True)
    logged = AgentObservation(gym.make(env_id), goal_offset=True, offset_scales=scales)
    obs_dict, _ = raw.env.reset(seed=5)
    a, b = raw.observation(obs_dict).astype(np.float64), logged.observation(obs_dict).astype(np.float64)
    end = len(a)
    for size, scale in zip(sizes[::-1], scales[:len(sizes)][::-1]):  # the offsets end the vector
        d, e = a[end - size:end], b[end - size:end]
        np.testing.assert_allclose(e * np.linalg.norm(d) / np.linalg.norm(e), d, rtol=1e-5)
        assert np.linalg.norm(e) == pytest.approx(np.log1p(np.linalg.norm(d) / scale), rel=1e-5)
        end -= size
    assert np.array_equal(a[:end], b[:end])


@pytest.mark.parametrize("kwargs, match", [({"goal_offset": True, "offset_scales": (0.01,)}, "two numbers"),
                                           ({"goal_offset": True, "offset_scales": "ab"}, "two numbers"),
                                           ({"goal_offset": True, "offset_scales": (0.01, -1.0)}, r"offset_scales\[1\]"),
                                           ({"goal_offset": True, "offset_scales": (float("nan"), 1)}, r"offset_scales\[0\]"),
                                           ({"goal_offset": True, "offset_scales": (True, 1)}, r"offset_scales\[0\]"),
                                           ({"offset_scales": (0.01, 0.05)}, "needs goal_offset")])
def test_bad_offset_scales_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        AgentObservation(gym.make(PLANAR), **kwargs)


def test_offset_scales_go_from_the_recipe_to_the_run_record_and_the_agent(tmp_path):
    config = tmp_path / "c.toml"
    config.write_text(f'base = "{config_path("dfgym/IRB140Reach-v1")}"\n[sac]\noffset_scales = [0.02, 0.1]\n')
    assert load_recipe("dfgym/IRB140Reach-v1", "sac", config).offset_scales == (0.02, 0.1)
    config.write_text('decision_period = 10\neval_episodes = 0\n[sac]\noffset_scales = [0.02, 0.1]\n')
    with pytest.raises(ValueError, match="needs goal_offset"):
        load_recipe("dfgym/IRB140Reach-v1", "sac", config)
    config.write_text('decision_period = 10\neval_episodes = 0\noffset_scales = [0.02, 0.1]\n[sac]\ngoal_offset = true\n')
    with pytest.raises(ValueError, match="offset_scales belongs in an algorithm table"):
        load_recipe("dfgym/IRB140Reach-v1", "sac", config)
    config.write_text('decision_period = 10\neval_episodes = 0\nvelocity_target = true\n[sac]\n')
    with pytest.raises(ValueError, match="velocity_target"):
        load_recipe("dfgym/IRB140Reach-v1", "sac", config)
    (tmp_path / "run.json").write_text(json.dumps({"algo": "sac", "env_id": "dfgym/IRB140Reach-v1", "decision_period": 10,
                                                   "goal_offset": True, "offset_scales": [0.02, 0.1]}))
    (tmp_path / "model.zip").write_bytes(b"")
    assert policy_specs.parse_policy(str(tmp_path)).offset_scales == (0.02, 0.1)
    (tmp_path / "run.json").write_text(json.dumps({"algo": "sac", "env_id": "dfgym/IRB140Reach-v1", "decision_period": 10,
                                                   "offset_scales": [0.02, 0.1]}))
    with pytest.raises(ValueError, match="needs goal_offset"):
        policy_specs.parse_policy(str(tmp_path))


# ------------------------------------------------------------------ recipes
def test_every_env_has_a_recipe_for_every_algo():
    for env_id in dfgym.ENV_IDS:
        for algo in ALGOS:
            recipe = load_recipe(env_id, algo)
            assert recipe.decision_period >= 1 and recipe.eval_episodes >= 1
            assert ("cost_limit" in recipe.lagrangian) == (algo == "ppo-lag")


def test_recipe_errors(tmp_path):
    with pytest.raises(ValueError, match="algo"):
        load_recipe(PLANAR, "dqn")
    bad = tmp_path / "bad.toml"
    bad.write_text("decision_period = [")
    with pytest.raises(ValueError, match="TOML"):
        load_recipe(PLANAR, "ppo", bad)
    bad.write_text("decision_period = 10\neval_episodes = 1\n[ppo]\n")
    with pytest.raises(ValueError, match=r"\[sac\]"):
        load_recipe(PLANAR, "sac", bad)
    bad.write_text('decision_period = 10\neval_episodes = 1\n[ppo]\ngoal_offset = "yes"\n')
    with pytest.raises(ValueError, match="goal_offset"):
        load_recipe(PLANAR, "ppo", bad)
    bad.write_text('decision_period = 10\neval_episodes = 1\ngoal_offset = true\n[ppo]\n')
    with pytest.raises(ValueError, match="goal_offset belongs in an algorithm table"):
        load_recipe(PLANAR, "ppo", bad)
    # the held-out evaluation's env kwargs are checked when the recipe is read, not after training
    bad.write_text('decision_period = 10\neval_episodes = 1\n[ppo]\n[eval_env_kwargs]\nbnk = "heldout"\n')
    with pytest.raises(ValueError, match=r"eval_env_kwargs \{'bnk': 'heldout'\}: .*bnk"):
        load_recipe("dfgym/PlanarRandom-v1", "ppo", bad)
    bad.write_text('decision_period = 10\neval_episodes = 1\neval_env_kwargs = 3\n[ppo]\n')
    with pytest.raises(ValueError, match="eval_env_kwargs 3: must be a table"):
        load_recipe(PLANAR, "ppo", bad)


def test_goal_offset_is_a_recipe_key_not_an_sb3_argument():
    recipe = load_recipe(PLANAR, "ppo-lag")
    assert recipe.goal_offset and "goal_offset" not in recipe.hyperparameters
    assert not load_recipe(PLANAR, "sac").goal_offset


# ------------------------------------------------------------------ dfgym train
def train_cli(*args):
    return main(["train", "--no-progress", *args])


@pytest.mark.parametrize("algo", ALGOS)
def test_short_training_run_records_what_it_did(algo, tmp_path, capsys):
    out = tmp_path / algo
    assert train_cli("--algo", algo, "--env", "PlanarReach-v1", "--steps", "2000", "--seed", "1",
                     "--out", str(out), "--eval-episodes", "1", "--eval-max-steps", "200") == 0
    run = json.loads((out / "run.json").read_text())
    assert (run["algo"], run["steps"], run["seed"], run["decision_period"]) == (algo, 2000, 1, 10)
    assert run["command"].startswith("dfgym train --no-progress --algo")
    spec = policy_specs.parse_policy(str(out))
    assert (spec.env_id, spec.decision_period, spec.agent_observation) == (PLANAR, 10, True)
    assert spec.goal_offset == run["goal_offset"] == (algo != "sac")
    assert run["offset_scales"] is None and spec.offset_scales is None
    # the saved model is the algorithm's, for the observation the recipe's wrappers give
    model = policy_specs.load_sb3(str(out / "model.zip"), "sac" if algo == "sac" else "ppo")
    view = AgentObservation(gym.make(PLANAR), goal_offset=run["goal_offset"])
    assert model.observation_space.shape == view.observation_space.shape
    # the held-out evaluation is of that model on seed 10 000, capped at 200 control steps:
    # rerunning it gives the recorded episode
    evaluation = json.loads((out / "evaluation.json").read_text())
    assert run["evaluation"]["seeds"] == evaluation["seeds"] == [10_000]
    again = run_episode(EpisodeTask(PLANAR, spec, seed=10_000, max_steps=200))
    for key, value in evaluation["episodes"][0].items():
        if key not in ("seed", "compute_median", "compute_worst") and not (isinstance(value, float) and np.isnan(value)):
            assert again.metrics[key] == pytest.approx(value, rel=1e-12), key
    # the training episodes in monitor.csv add up to at most the training's control steps
    with (out / "monitor" / "0.monitor.csv").open() as f:
        next(f)  # SB3's JSON header line
        episodes = list(csv.DictReader(f))
    assert sum(int(e["l"]) for e in episodes) <= 2000


def test_tensorboard_logs_what_progress_csv_logs(tmp_path):
    """--tensorboard: SB3's TensorBoard output format writes event files whose scalars are the
    values of progress.csv (read back with TensorBoard's own reader)."""
    pytest.importorskip("tensorboard")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    out, board = tmp_path / "run", tmp_path / "board"
    assert train_cli("--algo", "ppo", "--env", "PlanarReach-v1", "--steps", "2048", "--out", str(out),
                     "--eval-episodes", "0", "--tensorboard", str(board)) == 0
    events = EventAccumulator(str(board))
    events.Reload()
    with (out / "progress.csv").open() as f:
        progress = list(csv.DictReader(f))
    logged = events.Scalars("time/fps")
    assert [e.value for e in logged] == [float(r["time/fps"]) for r in progress]
    assert [e.step for e in logged] == [int(float(r["time/total_timesteps"])) for r in progress] == [1024, 2048]
    loss = [r["train/value_loss"] for r in progress if r["train/value_loss"]]
    assert [e.value for e in events.Scalars("train/value_loss")] == pytest.approx([float(v) for v in loss], rel=1e-6)


def test_train_cli_errors(capsys, tmp_path):
    def error(*args):
        with pytest.raises(SystemExit) as exit_info:
            train_cli(*args)
        assert exit_info.value.code == 2
        return capsys.readouterr().err

    base = ["--steps", "10", "--out", str(tmp_path / "x")]
    assert "unknown env id" in error("--algo", "ppo", "--env", "Nope-v0", *base)
    assert "--cost-limit" in error("--algo", "ppo-lag", "--env", "PlanarReach-v1", "--cost-coef", "1", *base)
    assert "ppo-lag only" in error("--algo", "sac", "--env", "PlanarReach-v1", "--cost-limit", "1", *base)
    assert "steps" in error("--algo", "ppo", "--env", "PlanarReach-v1", "--steps", "0", "--out", str(tmp_path))
    (tmp_path / "model.zip").write_bytes(b"")
    assert "already holds" in error("--algo", "ppo", "--env", "PlanarReach-v1", "--steps", "10", "--out", str(tmp_path))


def test_agent_holds_its_action_for_the_decision_period():
    class Counting:
        observation_space = AgentObservation(gym.make(PLANAR)).observation_space
        action_space = gym.make(PLANAR).action_space
        calls = 0

        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            Counting.calls += 1
            return np.full(2, Counting.calls, dtype=np.float32), state

    env = gym.make(PLANAR)
    obs, _ = env.reset(seed=0)
    policy = policy_specs.SB3Policy(Counting(), env, decision_period=4, agent_observation=True)
    actions = [policy.predict(obs)[0][0] for _ in range(9)]
    assert actions == [1, 1, 1, 1, 2, 2, 2, 2, 3]
    assert policy.predict(obs, episode_start=np.array([True]))[0][0] == 4


# ------------------------------------------------------------------ shipped agents
SHIPPED = sorted(policy_specs.shipped_agents())


def test_planar_random_agents_are_evaluated_on_held_out_scenarios(tmp_path):
    """PlanarRandom-v1's recipe trains on the bank's "train" part and evaluates on its "heldout"
    part: the recorded held-out episode is the one `dfgym eval --env-kwargs bank=heldout` runs,
    not the training bank's (whose scenario at that seed differs)."""
    env_id = "dfgym/PlanarRandom-v1"
    assert load_recipe(env_id, "ppo").eval_env_kwargs == {"bank": "heldout"}
    out = tmp_path / "run"
    assert train_cli("--algo", "ppo", "--env", "PlanarRandom-v1", "--steps", "1024", "--out", str(out),
                     "--eval-episodes", "1", "--eval-max-steps", "100") == 0
    evaluation = json.loads((out / "evaluation.json").read_text())
    assert evaluation["env_kwargs"] == {"bank": "heldout"}
    card = (out / "card.md").read_text()
    assert "seeds 10000-10000, bank='heldout'" in card
    # the safety metrics that are not time integrals next to the cost, from the held-out episode
    episode = evaluation["episodes"][0]
    assert f"| min | {episode['min_distance']:.4g} |" in card
    assert f"| contact steps (anything but the robot itself) | sum | {episode['collision_steps']:.4g} |" in card
    spec = policy_specs.parse_policy(str(out))
    recorded = evaluation["episodes"][0]["danger_field_integral"]
    held_out, train = (run_episode(EpisodeTask(env_id, spec, 10_000, 100, env_kwargs=kwargs)).metrics["danger_field_integral"]
                       for kwargs in ((("bank", "heldout"),), ()))
    assert recorded == pytest.approx(held_out, rel=1e-12) and held_out != pytest.approx(train, rel=1e-3)


def test_torque_arm_velocity_target_run_with_log_sized_offsets_is_recorded(tmp_path):
    """A (very short) SAC run on the Panda's recipe with offset_scales: run.json records them as
    a list, the run loads as an agent with them, and the card says both choices."""
    config = tmp_path / "c.toml"
    config.write_text(f'base = "{config_path("dfgym/FrankaReach-v1")}"\n[sac]\noffset_scales = [0.01, 0.05]\n')
    out = tmp_path / "run"
    assert train_cli("--algo", "sac", "--env", "FrankaReach-v1", "--steps", "64", "--config", str(config),
                     "--out", str(out), "--eval-episodes", "0") == 0
    run = json.loads((out / "run.json").read_text())
    assert run["offset_scales"] == [0.01, 0.05] and run["velocity_target"] == 0.25
    spec = policy_specs.parse_policy(str(out))
    assert spec.offset_scales == (0.01, 0.05) and spec.velocity_target == 0.25
    card = (out / "card.md").read_text()
    assert "log-sized at 0.01 m (and 0.05 rad on pose goals" in card and "inverse-dynamics torque" in card


def test_card_safety_table_summarises_the_held_out_episodes(tmp_path):
    """min / mean / max / sum over the episodes; NaN and missing entries left out, a metric
    that no episode defines has no row."""
    from dfgym.cards import _safety_lines

    episodes = [{"min_distance": 0.3, "sdf_per_metre": 10.0, "peak_ddf": 2.0, "collision_steps": 4.0, "peak_force_human": None},
                {"min_distance": 0.1, "sdf_per_metre": 30.0, "peak_ddf": float("nan"), "collision_steps": 1.0}]
    (tmp_path / "evaluation.json").write_text(json.dumps({"episodes": episodes}))
    rows = {line.split(" | ")[0].lstrip("| "): line.split(" | ")[2].rstrip(" |") for line in _safety_lines(tmp_path)[2:-1]}
    assert rows == {"closest approach to the human (human cell) or a post (planar) (m)": "0.1",
                    "static field along the end-effector path (SDF ds, m)": "20", "peak DDF": "2", "contact steps (anything but the robot itself)": "5"}


def test_precision_shaping_is_potential_based_on_the_task_error():
    """Each decision's shaping is gamma Phi(e') - Phi(e) with Phi = -scale log(1 + e / tol), e
    the env's own task error (the planar point task's progress error), Phi = 0 after the end;
    with gamma = 1 the episode's shaping telescopes to Phi(end) - Phi(start)."""
    phi = lambda e: -2.0 * math.log1p(e / 0.02)  # noqa: E731
    for gamma in (0.9, 1.0):
        env = PrecisionShaping(DecisionPeriod(gym.make(PLANAR), 10), 2.0, 0.02, gamma)
        _, info = env.reset(seed=3)
        rng, previous, total = np.random.default_rng(0), phi(info["task_error"]), 0.0
        plain = DecisionPeriod(gym.make(PLANAR), 10)
        plain.reset(seed=3)
        for _ in range(40):
            action = rng.uniform(-1.0, 1.0, 2)
            _, reward, terminated, truncated, info = env.step(action)
            _, plain_reward, *_ = plain.step(action)
            now = 0.0 if terminated else phi(info["task_error"])
            assert info["shaping"] == pytest.approx(gamma * now - previous, rel=1e-12, abs=1e-12)
            assert reward == pytest.approx(plain_reward + info["shaping"], rel=1e-12, abs=1e-12)
            total, previous = total + info["shaping"], now
        if gamma == 1.0:
            _, start = env.reset(seed=3)
            assert total == pytest.approx(now - phi(start["task_error"]), rel=1e-9)
        env.close()
        plain.close()
    assert load_recipe("dfgym/IRB140Reach-v1", "sac").precision_shaping == {"scale": 1.0, "tolerance": 0.01}
    with pytest.raises(ValueError, match="tolerance"):
        PrecisionShaping(gym.make(PLANAR), 1.0, 0.0, 0.99)


class _EndsAt(gym.Wrapper):
    """Terminates (or truncates) the episode at decision ``at``."""

    def __init__(self, env, at: int, truncate: bool):
        super().__init__(env)
        self.at, self.truncate, self.k = at, truncate, 0

    def reset(self, **kwargs):
        self.k = 0
        return self.env.reset(**kwargs)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.k += 1
        end = self.k == self.at
        return obs, reward, terminated or (end and not self.truncate), truncated or (end and self.truncate), info


@pytest.mark.parametrize("truncate", [False, True])
def test_precision_shaping_at_the_end_of_an_episode_and_on_pose_goals(truncate):
    """At termination Phi(s') = 0 (the shaping is -Phi(s)); at truncation Phi(s') is kept (SB3
    bootstraps there). On a pose task e is the progress error, position + 0.2 m/rad x angle,
    not the position error alone."""
    from dfgym.tasks.reach_pose import ORIENTATION_WEIGHT, _pose_error

    irb = "dfgym/IRB140Reach-v1"
    env = PrecisionShaping(_EndsAt(DecisionPeriod(gym.make(irb), 10), 3, truncate), 1.0, 0.01, 0.99)
    obs, _ = env.reset(seed=10_000)
    base = env.unwrapped

    def phi(o):
        kin = base.robot_model.kinematics(o["q"])
        position, angle = _pose_error(kin.ee_position, kin.ee_rotation, o["goal"])
        assert angle > 0.01  # the orientation part counts here
        return -math.log1p((position + ORIENTATION_WEIGHT * angle) / 0.01)

    previous = phi(obs)
    for _ in range(3):
        obs, _, terminated, truncated, info = env.step(np.zeros(6))
        now = phi(obs)
        expected = -previous if terminated else 0.99 * now - previous
        assert info["shaping"] == pytest.approx(expected, rel=1e-12)
        previous = now
    assert (terminated, truncated) == (not truncate, truncate)
    env.close()


def test_the_agents_the_issue_asks_for_are_shipped():
    assert set(SHIPPED) >= {"ppo-planar", "sac-planar", "ppo-lag-planar", "ppo-irb140", "ppo-lag-irb140", "sac-irb140",
                            "sac-franka", "ppo-franka", "ppo-planar-random", "ppo-lag-planar-random"}


def assert_evaluation_acts_as_training(spec, run, decisions: int = 30) -> None:
    """The evaluation (SB3Policy holding actions, every control step recorded) and the training
    stack (make_agent_env: VelocityTarget, DecisionPeriod, CostPenalty, AgentObservation) are
    separate code paths: the same model, seed and number of control steps must give the same
    danger-field cost, end-effector error and final state."""
    from dfgym.training import make_agent_env

    steps = decisions * spec.decision_period
    result = run_episode(EpisodeTask(spec.env_id, spec, seed=10_000, max_steps=steps))
    model = policy_specs.load_sb3(spec.path, spec.algo)
    env = make_agent_env(spec.env_id, run["decision_period"], goal_offset=run.get("goal_offset", False),
                         velocity_target=run.get("velocity_target"), offset_scales=run.get("offset_scales"))
    obs, info = env.reset(seed=10_000)
    cost, at_reset = 0.0, info["min_distance"]
    closest = at_reset
    for _ in range(decisions):
        action, _ = model.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        cost += info["cost"]
        closest = min(closest, info["min_distance"])
        if terminated or truncated:
            break
    env.close()
    # the same episode length (the planar agents reach the goal within it) and outcome
    assert result.metrics["steps"] == round(env.unwrapped.time / env.unwrapped.control_dt) <= steps
    assert result.metrics["success"] == float(info["is_success"])
    assert result.metrics["danger_field_integral"] == pytest.approx(cost, rel=1e-9)
    assert result.metrics["final_error"] == pytest.approx(info["task_error"], rel=1e-12)
    # the evaluation sees every control step (and the reset's state), the training stack every decision
    assert result.metrics["min_distance"] == pytest.approx(min(result.series["min_distance"].min(), at_reset), rel=1e-12)
    assert result.metrics["min_distance"] <= closest + 1e-12  # m: rounding of the two paths


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_agent_acts_in_evaluation_as_in_its_training_wrappers(name):
    import json

    directory = policy_specs.shipped_agents()[name]
    assert_evaluation_acts_as_training(policy_specs.parse_policy(name), json.loads((directory / "run.json").read_text()))


@pytest.mark.parametrize("env_id, period, offset_scales", [("dfgym/IRB140Reach-v1", 10, None),
                                                            ("dfgym/FrankaReach-v1", 40, (0.01, 0.05))])
def test_velocity_target_agent_acts_in_evaluation_as_in_training(tmp_path, env_id, period, offset_scales):
    """An (untrained) agent acting through VelocityTarget (an acceleration and a torque arm, with
    raw and log-sized goal offsets), saved as a run directory, drives the evaluated env as the
    training wrappers drive it."""
    import json

    from stable_baselines3 import PPO

    from dfgym.training import make_agent_env

    env = make_agent_env(env_id, period, goal_offset=True, velocity_target=0.25, offset_scales=offset_scales)
    model = PPO("MlpPolicy", env, seed=0, device="cpu", policy_kwargs={"log_std_init": 0.0})
    env.close()
    with torch.no_grad():  # a policy that moves: a larger output layer than SB3's initial 0.01 gain
        model.policy.action_net.weight.mul_(100.0)
    model.save(tmp_path / "model.zip")
    run = {"env_id": env_id, "algo": "ppo", "decision_period": period, "goal_offset": True,
           "velocity_target": 0.25, "offset_scales": offset_scales}
    (tmp_path / "run.json").write_text(json.dumps(run))
    spec = policy_specs.parse_policy(str(tmp_path))
    assert spec.velocity_target == 0.25 and spec.offset_scales == offset_scales
    assert_evaluation_acts_as_training(spec, run, decisions=40)


def _record_actions(wrapper) -> list:
    """The list that every action ``wrapper`` passes on to the env it wraps is appended to."""
    given, inner = [], wrapper.env.step

    def record(action):
        given.append(np.array(action))
        return inner(action)

    wrapper.env.step = record
    return given


def test_velocity_target_reaches_the_target_speed():
    """The env gets (target - qd) / 40 ms in units of the action scale, clipped; held, the
    simulated joints settle at the target speeds."""
    from dfgym.wrappers import VELOCITY_TIME, VelocityTarget

    env = VelocityTarget(gym.make("dfgym/IRB140Reach-v1"), 0.25)
    model = env.unwrapped.robot_model
    obs, _ = env.reset(seed=0)
    target = np.array([0.5, -0.3, 0.2, 0.0, 0.4, -0.2])
    wanted = target * 0.25 * np.asarray(model.qd_max)
    given = _record_actions(env)
    for _ in range(100):
        expected = np.clip((wanted - obs["qd"]) / (VELOCITY_TIME * 40.0), -1, 1).astype(np.float32)
        obs, *_ = env.step(target.astype(np.float32))
        np.testing.assert_allclose(given[-1], expected, rtol=1e-6, atol=1e-7)
    assert np.abs(obs["qd"] - wanted).max() < 0.02 * np.abs(wanted).max()
    env.close()
    with pytest.raises(ValueError, match="velocity_target"):
        VelocityTarget(gym.make("dfgym/IRB140Reach-v1"), 1.5)


@pytest.mark.parametrize("env_id", [PLANAR, "dfgym/FrankaReach-v1"])
def test_velocity_target_on_a_torque_arm_is_inverse_dynamics(env_id):
    """On torque arms the env gets the RNEA torque of (target - qd) / 40 ms (an independent
    B(q) qdd + C(q, qd) qd + g(q) from Pinocchio's CRBA, Coriolis matrix and gravity), in
    units of the action scale; held, the simulated joints reach the target speeds."""
    import pinocchio as pin

    from dfgym.wrappers import VELOCITY_TIME, VelocityTarget

    env = VelocityTarget(gym.make(env_id), 0.25)
    model = env.unwrapped.robot_model
    scale = np.asarray(env.unwrapped.contract.action_scale)
    obs, _ = env.reset(seed=0)
    target = np.resize([0.5, -0.3, 0.2, 0.4, -0.2], model.nq)
    wanted = target * 0.25 * np.asarray(model.qd_max)
    given = _record_actions(env)
    data = model.model.createData()
    for _ in range(round(10 * VELOCITY_TIME / env.unwrapped.contract.control_dt)):  # 10 time constants
        q, qd = obs["q"], obs["qd"]
        mass = pin.crba(model.model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        torque = (mass @ ((wanted - qd) / VELOCITY_TIME) + pin.computeCoriolisMatrix(model.model, data, q, qd) @ qd
                  + pin.computeGeneralizedGravity(model.model, data, q))
        obs, *_ = env.step(target.astype(np.float32))
        np.testing.assert_allclose(given[-1], np.clip(torque / scale, -1, 1), rtol=1e-5, atol=1e-6)
    assert np.abs(obs["qd"] - wanted).max() < 0.02 * np.abs(wanted).max()
    env.close()


def test_corrupt_run_directory_is_rejected(tmp_path):
    (tmp_path / "run.json").write_text("{not json")
    with pytest.raises(ValueError, match="run.json"):
        policy_specs.parse_policy(str(tmp_path))
    (tmp_path / "run.json").write_text(json.dumps({"algo": "ppo", "env_id": PLANAR, "decision_period": 10}))
    with pytest.raises(ValueError, match="no model.zip"):
        policy_specs.parse_policy(str(tmp_path))
    (tmp_path / "run.json").write_text(json.dumps({"algo": "dqn", "env_id": PLANAR, "decision_period": 10}))
    with pytest.raises(ValueError, match="run.json"):
        policy_specs.parse_policy(str(tmp_path))
    (tmp_path / "run.json").write_text(json.dumps({"algo": "ppo", "env_id": PLANAR, "decision_period": 10,
                                                   "goal_offset": "yes"}))
    with pytest.raises(ValueError, match="goal_offset"):
        policy_specs.parse_policy(str(tmp_path))


def test_run_directory_without_goal_offset_key_loads_without_it(tmp_path):
    (tmp_path / "run.json").write_text(json.dumps({"algo": "ppo", "env_id": PLANAR, "decision_period": 10}))
    (tmp_path / "model.zip").write_bytes(b"")
    spec = policy_specs.parse_policy(str(tmp_path))
    assert spec.agent_observation and spec.goal_offset is False and spec.offset_scales is None


def test_goal_offset_needs_a_goal_of_a_known_size():
    env = gym.make(PLANAR)
    with pytest.raises(ValueError, match="goal_offset"):
        AgentObservation(gym.wrappers.FilterObservation(env, ["q", "qd"]), goal_offset=True)
    with pytest.raises(ValueError, match="goal_offset"):
        AgentObservation(env, goal_offset=1)


# ------------------------------------------------------------------ the multiplier reaches the rewards
SHORT_PLANAR = "dfgym-test/ShortPlanarReach-v1"
LAGRANGIAN_CONFIG = """
decision_period = 10
eval_episodes = 0
[ppo]
n_steps = 64
batch_size = 64
n_epochs = 1
[ppo-lag]
cost_limit = 0.0
lambda_lr = 0.05
lambda_initial = 0.01
lambda_max = 10.0
"""


def test_ppo_lag_trains_on_reward_minus_the_logged_lambda_times_cost(tmp_path, monkeypatch):
    """A short ppo-lag run: every reward in SB3's rollout buffer is the env's reward minus the
    multiplier of that rollout times the env's cost, read below the CostPenalty wrapper; the
    multiplier of rollout k is the one logged after rollout k - 1, and the logged values follow
    the dual-ascent recursion on the episode costs summed here from the same records."""
    import stable_baselines3

    from dfgym import training

    if SHORT_PLANAR not in gym.registry:  # 200 control steps = 20 decisions: episodes end in a rollout
        gym.register(SHORT_PLANAR, entry_point="dfgym.envs.core:DangerFieldEnv", max_episode_steps=200,
                     kwargs=dict(robot="planar2dof", cell="posts", task="reach_point"))
    steps_seen, buffers = [], []
    inner_step = DecisionPeriod.step

    def recording_step(self, action):
        result = inner_step(self, action)
        _, reward, terminated, truncated, info = result
        steps_seen.append((float(reward), float(info["cost"]), bool(terminated or truncated), bool(truncated)))
        return result

    collect = stable_baselines3.PPO.collect_rollouts

    def recording_collect(self, *args, **kwargs):
        done = collect(self, *args, **kwargs)
        buffers.append(self.rollout_buffer.rewards[:, 0].copy())
        return done

    monkeypatch.setattr(DecisionPeriod, "step", recording_step)
    monkeypatch.setattr(stable_baselines3.PPO, "collect_rollouts", recording_collect)
    config = tmp_path / "lag.toml"
    config.write_text(LAGRANGIAN_CONFIG)
    out = tmp_path / "run"
    training.train(SHORT_PLANAR, "ppo-lag", 320, out, seed=0, config=config, progress=False)
    with (out / "progress.csv").open() as f:
        logged = [float(r["lagrangian/lambda"]) for r in csv.DictReader(f)]
    n = 64
    assert len(buffers) == len(logged) == 5 and len(steps_seen) == 5 * n
    # lambda by hand: dual ascent on the costs of the episodes that ended in each rollout
    expected_lambda, lam, episode_cost = [], 0.01, 0.0
    for k in range(5):
        ended = []
        for _reward, cost, done, _ in steps_seen[k * n:(k + 1) * n]:
            episode_cost += cost
            if done:
                ended.append(episode_cost)
                episode_cost = 0.0
        if ended:
            lam = min(max(lam + 0.05 * (np.mean(ended) - 0.0), 0.0), 10.0)
        expected_lambda.append(lam)
    np.testing.assert_allclose(logged, expected_lambda, rtol=1e-9)
    assert len(set(logged)) > 2  # it moved, so a stale coefficient would be seen
    # the rewards SB3 trained on
    coefficients = [0.01, *logged[:-1]]
    checked = 0
    for k, buffer in enumerate(buffers):
        for i, (reward, cost, _, truncated) in enumerate(steps_seen[k * n:(k + 1) * n]):
            if truncated:
                continue  # SB3 adds gamma V(s_T) to rewards cut by the time limit
            assert buffer[i] == pytest.approx(reward - coefficients[k] * cost, rel=1e-6, abs=1e-6)
            checked += 1
    assert checked > 250
    # and the penalty is not negligible against the task reward in the later rollouts
    late = [coefficients[4] * cost for _, cost, _, _ in steps_seen[4 * n:]]
    assert max(late) > 1e-3

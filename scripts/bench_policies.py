"""Time the policies' ``command`` against one raw physics step measured in the same run.

    python scripts/bench_policies.py [--repeat 7]

IRB-140 (acceleration mode, eq 20) on an IRB140Cycle-v1 observation (6 human points), and the
planar arm (torque, eq 9) on a PlanarReach-v1 observation (3 post points): median time of one
``command`` call, kinematics and danger field included, and its ratio to one raw PyBullet
``stepSimulation`` of the IRB-140 cell (the env's own client: robot, table, human; 4 ms).
The calls alternate between two consecutive observations, so that every call computes the
kinematics (``RobotModel.kinematics`` returns its previous result for the same q, as after
``env.step``: the "kinematics cached" row). Each row's ratio is the median over ``--repeat``
rounds that time 2000 raw steps (from one saved state) and then the row back to back (this
machine's slow and fast spells last minutes: a baseline timed once can fall in another).
Target (issue 12): passivity ``command`` on the IRB-140 <= 2.0x that step.
"""

from __future__ import annotations

import argparse
import itertools
import statistics
import timeit

import gymnasium as gym
import numpy as np
import pybullet
from _timing import Snapshot, paired_seconds

import dfgym  # noqa: F401  (registers the ids)
from dfgym.danger_field import danger_field
from dfgym.policies import make_policy

RAW_STEPS = 2000
"""Raw steps per round of the baseline."""


class RawStep:
    """The baseline: raw ``stepSimulation`` calls of ``env``'s world, each round from the same
    moment (:class:`_timing.Snapshot`)."""

    def __init__(self, env: gym.Env) -> None:
        self._snapshot = Snapshot(env)
        self._timer = timeit.Timer(lambda cid=env.unwrapped.world.id: pybullet.stepSimulation(physicsClientId=cid))

    def round(self) -> None:
        """Restore the snapshot, then RAW_STEPS raw steps."""
        self._snapshot.restore()
        self._timer.timeit(RAW_STEPS)

    def versus(self, stmt, number: int, repeat: int) -> tuple[float, float]:
        """Microseconds per call of ``stmt`` and the median over ``repeat`` rounds (a baseline
        round, then ``number`` calls of ``stmt``) of its ratio to one raw step."""
        timer = timeit.Timer(stmt)
        rounds = paired_seconds(lambda: timer.timeit(number), self.round, repeat)
        return (statistics.median(s for s, _ in rounds) / number * 1e6,
                statistics.median(s / number / (b / RAW_STEPS) for s, b in rounds))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="paired rounds (the raw steps, then the row); medians shown")
    args = parser.parse_args()
    number, rows, raw = 2000, [], None
    for env_id in ("dfgym/IRB140Cycle-v1", "dfgym/PlanarReach-v1"):  # the IRB-140 first: the baseline
        env = gym.make(env_id)
        u = env.unwrapped
        obs, _ = env.reset(seed=0)
        passivity = make_policy("passivity", env)
        for _ in range(500):  # into the episode: the arm moving, the human walking
            obs = env.step(passivity.predict(obs)[0])[0]
        pair = itertools.cycle((obs, env.step(passivity.predict(obs)[0])[0]))  # a new q every call
        name = env_id.split("/")[1]
        if raw is None:
            irb, raw = env, RawStep(env)  # the IRB-140 world stays open for every row
            cid = u.world.id
            rows.append((f"{name} raw stepSimulation (the baseline, against itself)",
                         *raw.versus(lambda: pybullet.stepSimulation(physicsClientId=cid), number, args.repeat)))
            kin = u.robot_model.kinematics(obs["q"])
            rows.append((f"{name} RobotModel.kinematics", *raw.versus(lambda: u.robot_model.kinematics(next(pair)["q"]), number, args.repeat)))
            rows.append((f"{name} danger_field, 6 points", *raw.versus(
                lambda: danger_field(u.danger_field_params, kin.a, kin.b, kin.ja, kin.jb, obs["qd"], obs["points"]),
                number, args.repeat)))
        for policy_name in ("passivity", "firas", "pd"):
            policy = make_policy(policy_name, env)
            rows.append((f"{name} {type(policy).__name__}.command", *raw.versus(lambda: policy.command(next(pair)), number, args.repeat)))
            if policy_name == "passivity":
                rows.append((f"{name} {type(policy).__name__}.command, kinematics cached",
                             *raw.versus(lambda: policy.command(obs), number, args.repeat)))
        if env is not irb:
            env.close()
    batch = {k: np.repeat(np.asarray(v)[None], 64, axis=0) for k, v in obs.items()}
    us, ratio = raw.versus(lambda: passivity.predict(batch), 50, args.repeat)
    rows.append(("PlanarReach-v1 PassivityController.predict, batch of 64 (per obs)", us / 64, ratio / 64))
    irb.close()
    width = max(len(name) for name, _, _ in rows)
    for name, value, ratio in rows:
        print(f"{name:<{width}}  {value:8.1f} us  {ratio:6.2f}x raw step")


if __name__ == "__main__":
    main()

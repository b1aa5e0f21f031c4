"""Time the policies' ``command`` against one raw physics step measured in the same run.

    python scripts/bench_policies.py [--repeat 7]

IRB-140 (acceleration mode, eq 20) on an IRB140Cycle-v1 observation (6 human points), and the
planar arm (torque, eq 9) on a PlanarReach-v1 observation (3 post points): median time of one
``command`` call, kinematics and danger field included, and its ratio to one raw PyBullet
``stepSimulation`` of the IRB-140 cell (the env's own client: robot, table, human; 4 ms).
The calls alternate between two consecutive observations, so that every call computes the
kinematics (``RobotModel.kinematics`` returns its previous result for the same q, as after
``env.step``: the "kinematics cached" row). Each row's ratio is the median over ``--repeat``
rounds that time the raw step and then the row back to back (this machine's slow and fast
spells last minutes: a baseline timed once can fall in another).
Target (issue 12): passivity ``command`` on the IRB-140 <= 2.0x that step.
"""

from __future__ import annotations

import argparse
import itertools
import timeit

import gymnasium as gym
import numpy as np
import pybullet
from _timing import paired_seconds

import dfgym  # noqa: F401  (registers the ids)
from dfgym.danger_field import danger_field
from dfgym.policies import make_policy


def versus_raw(stmt, raw, number: int, repeat: int) -> tuple[float, float]:
    """Microseconds per call of ``stmt`` and the median ratio to one call of ``raw`` over
    ``repeat`` paired rounds of ``number`` calls each."""
    seconds, _, ratio = paired_seconds(lambda: timeit.timeit(stmt, number=number),
                                       lambda: timeit.timeit(raw, number=number), repeat)
    return seconds / number * 1e6, ratio


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="paired rounds (the raw step, then the row); medians shown")
    args = parser.parse_args()
    number = 2000
    rows = []
    for env_id in ("dfgym/IRB140Cycle-v1", "dfgym/PlanarReach-v1"):
        env = gym.make(env_id)
        u = env.unwrapped
        obs, _ = env.reset(seed=0)
        passivity = make_policy("passivity", env)
        for _ in range(500):  # into the episode: the arm moving, the human walking
            obs = env.step(passivity.predict(obs)[0])[0]
        pair = itertools.cycle((obs, env.step(passivity.predict(obs)[0])[0]))  # a new q every call
        name = env_id.split("/")[1]
        if env_id.startswith("dfgym/IRB140"):
            irb = env  # stays open: its world is the baseline of every row

            def raw_step(cid=u.world.id) -> None:
                pybullet.stepSimulation(physicsClientId=cid)

            rows.append((f"{name} raw stepSimulation (the baseline, against itself)",
                         *versus_raw(raw_step, raw_step, number, args.repeat)))
            kin = u.robot_model.kinematics(obs["q"])
            rows.append((f"{name} RobotModel.kinematics", *versus_raw(lambda: u.robot_model.kinematics(next(pair)["q"]), raw_step, number, args.repeat)))
            rows.append((f"{name} danger_field, 6 points", *versus_raw(
                lambda: danger_field(u.danger_field_params, kin.a, kin.b, kin.ja, kin.jb, obs["qd"], obs["points"]),
                raw_step, number, args.repeat)))
        for policy_name in ("passivity", "firas", "pd"):
            policy = make_policy(policy_name, env)
            rows.append((f"{name} {type(policy).__name__}.command", *versus_raw(lambda: policy.command(next(pair)), raw_step, number, args.repeat)))
            if policy_name == "passivity":
                rows.append((f"{name} {type(policy).__name__}.command, kinematics cached",
                             *versus_raw(lambda: policy.command(obs), raw_step, number, args.repeat)))
        if env is not irb:
            env.close()
    batch = {k: np.repeat(np.asarray(v)[None], 64, axis=0) for k, v in obs.items()}
    us, ratio = versus_raw(lambda: passivity.predict(batch), raw_step, 50, args.repeat)
    rows.append(("PlanarReach-v1 PassivityController.predict, batch of 64 (per obs)", us / 64, ratio / 64))
    irb.close()
    width = max(len(name) for name, _, _ in rows)
    for name, value, ratio in rows:
        print(f"{name:<{width}}  {value:8.1f} us  {ratio:6.2f}x raw step")


if __name__ == "__main__":
    main()

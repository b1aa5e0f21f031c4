"""Time the scripted human per env step against one raw PyBullet step, in the same run.

    python scripts/bench_human.py [--number 5000] [--repeat 7] [--before REV]

In the IRB140Cycle-v0 world (gym.make(...).unwrapped), with its walk_in_and_leave script
cycling through the 40 s episode at 4 ms, prints the median time per call (us) and its
ratio to one raw ``p.stepSimulation`` of that world:

- the 14 resetBasePositionAndOrientation calls alone, replaying the placements of the episode
  (PyBullet's part of moving the human);
- the script; script + Human.update (the human per step), and that minus the 14 calls;
- script + set_pose + points_and_velocities, the sequence IRB140Env._scene_points makes;
  with ``--before REV`` also for dfgym as of git revision REV (exported to a temporary
  folder and timed in a subprocess, against its own raw step);
- World.min_distance(robot, human), World.contact_force(robot) and World.step.
"""

from __future__ import annotations

import argparse
import itertools
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pybullet as p

import dfgym  # noqa: F401  (registers the envs)
from _timing import median_seconds

LEGACY = "script + set_pose + points_and_velocities"


def measure(args: argparse.Namespace) -> tuple[float, list[tuple[str, float]]]:
    """(raw step in us, [(label, us per call)]) for this process's dfgym."""
    env = gym.make("dfgym/IRB140Cycle-v0").unwrapped
    env.reset(seed=0)
    world, human, script = env.world, env.human, env._script
    times = itertools.cycle(np.arange(0.0, 40.0, 0.004).tolist())

    def raw_step() -> None:
        p.stepSimulation(physicsClientId=world.id)

    def legacy() -> None:
        pose, pose_dot = script(next(times))
        human.set_pose(pose)
        human.points_and_velocities(pose, pose_dot)

    def timed(stmt) -> float:
        return 1e6 * median_seconds(stmt, args.number, args.repeat)

    raw = timed(raw_step)
    if args.legacy_only:
        return raw, [(LEGACY, timed(legacy))]

    def update() -> None:
        human.update(*script(next(times)))

    # the placements update makes over the episode, replayed: PyBullet's own cost of moving
    # the bodies (a reset to where a body already is costs less)
    get, reset = p.getBasePositionAndOrientation, p.resetBasePositionAndOrientation
    steps = []
    for t in np.arange(0.0, 40.0, 0.004):
        human.update(*script(t))
        steps.append([(b, *get(b, world.id)) for b in human.body_ids])
    placements = itertools.cycle(steps)

    def resets() -> None:
        for body, position, orientation in next(placements):
            reset(body, position, orientation, world.id)

    robot = env.arm.body
    rows = [("14 x resetBasePositionAndOrientation", timed(resets)),
            ("script walk_in_and_leave(t)", timed(lambda: script(next(times)))),
            ("script + Human.update", timed(update))]
    rows.append(("  minus the 14 resets", rows[2][1] - rows[0][1]))
    rows += [(LEGACY, timed(legacy)),
             ("World.min_distance(robot, human, 1.0)",
              timed(lambda: world.min_distance(robot, human.body_ids, 1.0))),
             ("World.contact_force(robot)", timed(lambda: world.contact_force(robot))),
             ("World.step (IRB-140 cell)", timed(world.step))]
    env.close()
    return raw, rows


def measure_revision(rev: str, args: argparse.Namespace) -> tuple[float, float]:
    """(raw step, LEGACY) in us for dfgym as of git revision ``rev``, in a subprocess."""
    root = Path(__file__).resolve().parent.parent
    with tempfile.TemporaryDirectory() as folder:
        archive = subprocess.run(["git", "-C", str(root), "archive", rev, "dfgym"],
                                 check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", folder], input=archive, check=True)
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([folder, str(root / "scripts")]))
        out = subprocess.run([sys.executable, __file__, "--legacy-only", "--number",
                              str(args.number), "--repeat", str(args.repeat)],
                             check=True, capture_output=True, text=True, env=env).stdout
    raw, legacy = out.split()[-2:]
    return float(raw), float(legacy)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--number", type=int, default=5000, help="calls per timing")
    parser.add_argument("--repeat", type=int, default=7, help="timings (the median is shown)")
    parser.add_argument("--before", metavar="REV", help="also time the legacy sequence at REV")
    parser.add_argument("--legacy-only", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    raw, rows = measure(args)
    if args.legacy_only:
        print(raw, rows[0][1])
        return
    print(f"{'what (per call)':56s} {'us':>8s} {'x raw step':>10s}")
    print(f"{'raw p.stepSimulation (IRB-140 cell)':56s} {raw:8.2f} {1.0:10.2f}")
    for label, t in rows:
        print(f"{label:56s} {t:8.2f} {t / raw:10.2f}")
    if args.before:
        raw_then, legacy_then = measure_revision(args.before, args)
        print(f"{'at ' + args.before + ': raw p.stepSimulation':56s} {raw_then:8.2f} {1.0:10.2f}")
        print(f"{'at ' + args.before + ': ' + LEGACY:56s} {legacy_then:8.2f} "
              f"{legacy_then / raw_then:10.2f}")


if __name__ == "__main__":
    main()

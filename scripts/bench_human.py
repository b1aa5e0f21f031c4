"""Time the scripted human per env step against one raw PyBullet step, in the same run.

    python scripts/bench_human.py [--number 10000] [--repeat 5] [--before REV]

In the IRB140Cycle-v1 world (gym.make(...).unwrapped), with its walk_in_and_leave script
cycling through the 40 s episode at 4 ms, prints the best time per call (us) over rounds
that time every row in turn, and its ratio to one raw ``p.stepSimulation`` of that world:

- the 14 resetBasePositionAndOrientation calls alone, replaying the placements of the episode
  (PyBullet's part of moving the human);
- the script; script + Human.update (the human per step), and the same with a Python no-op
  in place of the 14 PyBullet calls (the human's own cost, an upper bound);
- script + set_pose + points_and_velocities, the sequence HumanCell.points makes;
  with ``--before REV`` also for dfgym as of git revision REV (exported to a temporary
  folder and timed in a subprocess, against its own raw step);
- World.min_distance(robot, human), World.contact_force(robot) and World.step.
"""

from __future__ import annotations

import argparse
import copy
import itertools
import os
import subprocess
import sys
import tempfile
import timeit
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np
import pybullet as p

import dfgym  # noqa: F401  (registers the envs)

RAW = "raw p.stepSimulation (IRB-140 cell)"
RESETS = "14 x resetBasePositionAndOrientation"
UPDATE = "script + Human.update"
DRY = "script + Human.update, no-op instead of the 14 resets"
LEGACY = "script + set_pose + points_and_velocities"


def interleaved(stmts: dict[str, Callable[[], object]], number: int, repeat: int
                ) -> dict[str, float]:
    """Best us per call of each statement over ``repeat`` rounds that time them in turn: load
    from other processes only ever adds time, and a burst of it then hits every row alike."""
    samples: dict[str, list[float]] = {label: [] for label in stmts}
    for _ in range(repeat):
        for label, stmt in stmts.items():
            samples[label].append(1e6 * timeit.timeit(stmt, number=number) / number)
    return {label: min(t) for label, t in samples.items()}


def measure(args: argparse.Namespace) -> dict[str, float]:
    """Us per call of each row, for this process's dfgym."""
    env = gym.make("dfgym/IRB140Cycle-v1", human_script="walk_in_and_leave").unwrapped
    env.reset(seed=0)
    world, human, script = env.world, env.human, env.cell._script
    # each row walks through the whole episode on its own (--number 10000 times it once): where
    # the human is matters to PyBullet, whose reset costs more near the robot and the table
    episode = np.arange(0.0, 40.0, 0.004).tolist()
    legacy_times, script_times, update_times, dry_times = (
        itertools.cycle(episode) for _ in range(4))

    def legacy() -> None:
        pose, pose_dot = script(next(legacy_times))
        human.set_pose(pose)
        human.points_and_velocities(pose, pose_dot)

    stmts = {RAW: lambda: p.stepSimulation(physicsClientId=world.id), LEGACY: legacy}
    if not args.legacy_only:
        # the placements update makes over the episode, replayed: PyBullet's own cost of
        # moving the bodies (a reset to where a body already is costs less)
        get, reset = p.getBasePositionAndOrientation, p.resetBasePositionAndOrientation
        steps = []
        for t in episode:
            human.update(*script(t))
            steps.append([(b, *get(b, world.id)) for b in human.body_ids])
        placements = itertools.cycle(steps)

        def resets() -> None:
            for body, position, orientation in next(placements):
                reset(body, position, orientation, world.id)

        dry = copy.copy(human)  # the same human, with PyBullet's reset replaced by a no-op
        dry._reset = lambda *args: None
        robot = env.arm.body
        stmts.update({
            RESETS: resets,
            "script walk_in_and_leave(t)": lambda: script(next(script_times)),
            UPDATE: lambda: human.update(*script(next(update_times))),
            DRY: lambda: dry.update(*script(next(dry_times))),
            "World.min_distance(robot, human, 1.0)":
                lambda: world.min_distance(robot, human.body_ids, 1.0),
            "World.contact_force(robot)": lambda: world.contact_force(robot),
            "World.step (IRB-140 cell)": world.step,
        })
    us = interleaved(stmts, args.number, args.repeat)
    env.close()
    return us


def measure_revision(rev: str, args: argparse.Namespace) -> tuple[float, float]:
    """(raw step, LEGACY) in us for dfgym as of git revision ``rev``, in a subprocess."""
    root = Path(__file__).resolve().parent.parent
    with tempfile.TemporaryDirectory() as folder:
        archive = subprocess.run(["git", "-C", str(root), "archive", rev, "dfgym"],
                                 check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", folder], input=archive, check=True)
        env = dict(os.environ, PYTHONPATH=folder)
        out = subprocess.run([sys.executable, __file__, "--legacy-only", "--number",
                              str(args.number), "--repeat", str(args.repeat)],
                             check=True, capture_output=True, text=True, env=env).stdout
    raw, legacy = out.split()[-2:]
    return float(raw), float(legacy)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--number", type=int, default=10000,
                        help="calls per timing (10000: the 40 s episode once)")
    parser.add_argument("--repeat", type=int, default=5, help="rounds (the best is shown)")
    parser.add_argument("--before", metavar="REV", help="also time the legacy sequence at REV")
    parser.add_argument("--legacy-only", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    us = measure(args)
    if args.legacy_only:
        print(us[RAW], us[LEGACY])
        return
    raw = us.pop(RAW)
    print(f"{'what (us per call; x one raw step)':56s} {'us':>8s} {'x raw':>7s}")
    print(f"{RAW:56s} {raw:8.2f} {1.0:7.2f}")
    for label, t in us.items():
        print(f"{label:56s} {t:8.2f} {t / raw:7.2f}")
    if args.before:
        raw_then, legacy_then = measure_revision(args.before, args)
        print(f"{'at ' + args.before + ': ' + RAW:56s} {raw_then:8.2f} {1.0:7.2f}")
        print(f"{'at ' + args.before + ': ' + LEGACY:56s} {legacy_then:8.2f} "
              f"{legacy_then / raw_then:7.2f}")


if __name__ == "__main__":
    main()

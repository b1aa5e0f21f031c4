"""Time the scripted human and the World queries against raw PyBullet calls, in the same run.

    python scripts/bench_human.py [--number 20000] [--repeat 7]

Prints the median time per call (microseconds) of Human.set_pose, points,
points_and_velocities, each script's evaluation, World.min_distance and contact_force
between the IRB-140 and the human, and World.step; the baseline is the bare loop of 14
resetBasePositionAndOrientation calls that set_pose cannot avoid.
"""

from __future__ import annotations

import argparse

import numpy as np

from dfgym._assets import asset_path
from dfgym.sim import Human, World
from dfgym.sim.human_scripts import FLOOR_Z, SCRIPTS, make_script
from _timing import median_seconds



def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--number", type=int, default=20000, help="calls per timing")
    parser.add_argument("--repeat", type=int, default=7, help="timings (the median is shown)")
    args = parser.parse_args()

    world = World(0.004)
    robot = world.load_urdf(asset_path("irb140.urdf"))
    human = Human(world, floor_z=FLOOR_Z)
    script = make_script("walk_in_and_leave")
    pose, pose_dot = script(20.0)
    human.set_pose(pose)
    reset = world.client.resetBasePositionAndOrientation
    poses = [(b, *world.client.getBasePositionAndOrientation(b)) for b in human.body_ids]

    def baseline() -> None:
        for body, position, orientation in poses:
            reset(body, position, orientation)

    rng = np.random.default_rng(0)
    rows = [
        ("baseline: 14 x resetBasePositionAndOrientation", baseline),
        ("Human.set_pose", lambda: human.set_pose(pose)),
        ("Human.points", lambda: human.points(pose)),
        ("Human.points_and_velocities", lambda: human.points_and_velocities(pose, pose_dot)),
        *[(f"script {name}(t)", (lambda s: lambda: s(20.0))(make_script(name, rng)))
          for name in SCRIPTS],
        ("World.min_distance(robot, human, 1.0)",
         lambda: world.min_distance(robot, human.body_ids, 1.0)),
        ("World.contact_force(robot)", lambda: world.contact_force(robot)),
        ("World.step (IRB-140 + human)", world.step),
    ]
    base = 1e6 * median_seconds(baseline, args.number, args.repeat)
    print(f"{'what':48s} {'us/call':>8s} {'x baseline':>10s}")
    for label, stmt in rows:
        t = base if stmt is baseline else 1e6 * median_seconds(stmt, args.number, args.repeat)
        print(f"{label:48s} {t:8.2f} {t / base:10.2f}")
    world.close()


if __name__ == "__main__":
    main()

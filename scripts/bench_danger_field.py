"""Time dfgym.danger_field against baselines measured in the same run.

    python scripts/bench_danger_field.py [--repeat 7]

Single call: value and both gradients for 7 segments x 6 points x 6 joints (target: 40 us
median). Batched: planar-arm configurations per second (2 segments x 6 points, target:
100,000/s). Baselines in the same run: one IRB-140 `RobotModel.kinematics` call (the other
per-step cost of a controller) and a naive loop of the same quadrature over links and points.
"""

from __future__ import annotations

import argparse

import numpy as np

from dfgym.danger_field import DangerFieldParams, danger_field
from dfgym.models import load_robot
from _timing import median_seconds



def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="timings (the median is shown)")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    params = DangerFieldParams(eps=0.1)

    a, b = rng.normal(size=(7, 3)), rng.normal(size=(7, 3))
    ja, jb = rng.normal(size=(7, 3, 6)), rng.normal(size=(7, 3, 6))
    qd, points = rng.normal(size=6), rng.normal(size=(6, 3))
    single = median_seconds(lambda: danger_field(params, a, b, ja, jb, qd, points), 2000, args.repeat)

    def per_pair() -> None:
        for i in range(7):
            for j in range(6):
                danger_field(params, a[i : i + 1], b[i : i + 1], ja[i : i + 1], jb[i : i + 1], qd, points[j : j + 1])

    looped = median_seconds(per_pair, 20, args.repeat)
    robot = load_robot("irb140")
    q = rng.uniform(robot.q_lower, robot.q_upper)
    kinematics = median_seconds(lambda: robot.kinematics(q), 20000, args.repeat)

    planar = load_robot("planar2dof")
    n_configs = 20000
    qs = rng.uniform(planar.q_lower, planar.q_upper, size=(n_configs, 2))
    kin = [planar.kinematics(q) for q in qs]
    ab = [np.stack([getattr(k, name) for k in kin]) for name in ("a", "b", "ja", "jb")]
    qds = rng.normal(size=(n_configs, 2))
    obstacles = rng.uniform(-2, 2, size=(6, 3)) * [1, 1, 0]
    batched = median_seconds(lambda: danger_field(params, *ab, qds, obstacles), 1, args.repeat)

    print(f"danger_field, medians of {args.repeat} timings")
    print(f"single call, 7 segments x 6 points x 6 joints: {single * 1e6:8.1f} us   (target 40 us: {single / 40e-6:.2f} x)")
    print(f"  vs the same work as 42 one-pair calls:        {looped / single:8.1f} x faster")
    print(f"  vs one IRB-140 RobotModel.kinematics call:    {single / kinematics:8.1f} x its {kinematics * 1e6:.1f} us")
    rate = n_configs / batched
    print(f"batched, planar arm, 2 segments x 6 points:     {rate:8.0f} configurations/s (target 100,000/s: {rate / 1e5:.2f} x)")


if __name__ == "__main__":
    main()

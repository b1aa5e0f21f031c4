"""Time dfgym.models on the IRB-140 against the bare Pinocchio calls, in the same run.

    python scripts/bench_models.py [--number 20000] [--repeat 7]

Prints the median time per call (microseconds) of RobotModel.kinematics, mass_matrix and
coriolis, and of the baseline pin.computeJointJacobians + pin.crba on the same model, and
the ratio of each to the baseline.
"""

from __future__ import annotations

import argparse
import itertools

import numpy as np
import pinocchio as pin
from _timing import median_seconds

from dfgym.models import load_robot


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--number", type=int, default=20000, help="calls per timing")
    parser.add_argument("--repeat", type=int, default=7, help="timings (the median is shown)")
    args = parser.parse_args()

    robot = load_robot("irb140")
    rng = np.random.default_rng(0)
    # two configurations in turn: the model keeps what it computed at the latest q, which a
    # single q would time instead of the computation
    configs = itertools.cycle(list(rng.uniform(robot.q_lower, robot.q_upper, (2, robot.nq))))
    qd = rng.normal(size=robot.nq)
    model = pin.buildModelFromUrdf(str(robot.urdf_path))
    data = model.createData()

    def baseline() -> None:
        q = next(configs)
        pin.computeJointJacobians(model, data, q)
        pin.crba(model, data, q)

    def ours() -> None:
        q = next(configs)
        robot.kinematics(q)
        robot.mass_matrix(q)
        robot.coriolis(q, qd)

    cases = {
        "baseline: pin.computeJointJacobians + pin.crba": baseline,
        "RobotModel.kinematics": lambda: robot.kinematics(next(configs)),
        "RobotModel.mass_matrix": lambda: robot.mass_matrix(next(configs)),
        "RobotModel.coriolis": lambda: robot.coriolis(next(configs), qd),
        "kinematics + mass_matrix + coriolis": ours,
    }
    times = {name: 1e6 * median_seconds(f, args.number, args.repeat) for name, f in cases.items()}
    base = times["baseline: pin.computeJointJacobians + pin.crba"]
    print(f"IRB-140, median of {args.repeat} x {args.number} calls")
    for name, t in times.items():
        print(f"{name:48s} {t:8.2f} us  {t / base:6.1f} x baseline")


if __name__ == "__main__":
    main()

"""Time the policies' ``command`` against baselines measured in the same run.

    python scripts/bench_policies.py [--repeat 7]

IRB-140 (acceleration mode, eq 20) with 6 human points, and the planar arm (torque, eq 9) with
the nominal scenario's 3 obstacle points: median time of one ``command`` call, kinematics and
danger field included (issue 4 target: 60 us on the IRB-140). Baselines in the same run: one
``RobotModel.kinematics`` call, one ``danger_field`` call at that configuration, and one raw
PyBullet ``stepSimulation`` of the IRB-140 URDF alone (DIRECT, 4 ms step).
"""

from __future__ import annotations

import argparse
import statistics
import timeit

import numpy as np
import pybullet

from dfgym._assets import asset_path
from dfgym.danger_field import DangerFieldParams, danger_field
from dfgym.models import load_robot
from dfgym.policies import FirasController, PassivityController, PDController
from dfgym.scenarios import DEFAULT_EPS, NOMINAL_PLANAR


def median_us(stmt, number: int, repeat: int) -> float:
    return statistics.median(timeit.repeat(stmt, number=number, repeat=repeat)) / number * 1e6


def pybullet_step_us(number: int, repeat: int) -> float:
    client = pybullet.connect(pybullet.DIRECT)
    try:
        pybullet.setTimeStep(0.004, physicsClientId=client)
        pybullet.loadURDF(str(asset_path("irb140.urdf")), useFixedBase=True, physicsClientId=client)
        return median_us(lambda: pybullet.stepSimulation(physicsClientId=client), number, repeat)
    finally:
        pybullet.disconnect(client)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="timings (the median is shown)")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    number = 2000

    irb = load_robot("irb140")
    params = DangerFieldParams(eps=DEFAULT_EPS)
    quat = rng.normal(size=4)
    obs = dict(
        q=rng.uniform(irb.q_lower, irb.q_upper) * 0.5, qd=rng.normal(scale=0.3, size=6),
        goal=np.r_[0.5, -0.4, 0.2, quat / np.linalg.norm(quat)], points=rng.uniform(-1.0, 1.0, (6, 3)),
        wrench=rng.normal(size=6),
    )
    kin = irb.kinematics(obs["q"])
    rows = [
        ("IRB-140 RobotModel.kinematics", median_us(lambda: irb.kinematics(obs["q"]), number, args.repeat)),
        ("IRB-140 danger_field, 6 points", median_us(
            lambda: danger_field(params, kin.a, kin.b, kin.ja, kin.jb, obs["qd"], obs["points"]), number, args.repeat)),
        ("IRB-140 raw PyBullet stepSimulation", pybullet_step_us(number, args.repeat)),
    ]
    for cls in (PassivityController, FirasController, PDController):
        policy = cls(irb, params, irb.qd_max, "acceleration")
        rows.append((f"IRB-140 {cls.__name__}.command", median_us(lambda: policy.command(obs), number, args.repeat)))

    planar = load_robot("planar2dof")
    s = NOMINAL_PLANAR
    planar_obs = dict(q=np.array(s.start_q), qd=np.array([0.1, -0.2]), goal=np.array(s.goal), points=s.points)
    policy = PassivityController(planar, params, np.full(2, 50.0), "torque")
    rows.append(("planar PassivityController.command", median_us(lambda: policy.command(planar_obs), number, args.repeat)))
    batch = {k: np.repeat(v[None], 64, axis=0) for k, v in planar_obs.items()}
    rows.append(("planar PassivityController.predict, batch of 64 (per obs)",
                 median_us(lambda: policy.predict(batch), 50, args.repeat) / 64))

    width = max(len(name) for name, _ in rows)
    for name, value in rows:
        print(f"{name:<{width}}  {value:8.1f} us")


if __name__ == "__main__":
    main()

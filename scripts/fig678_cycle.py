"""Fig. 6-8 of the paper: the production cycle of section 6 on IRB140Cycle-v1.

    python scripts/fig678_cycle.py [--out figures] [--seed 0]

Runs ``dfgym/IRB140Cycle-v1`` with section 6's operator (``human_script="walk_in_and_leave"``:
walks in at about 7 s, works beside the table, leaves at about 33 s; balloon on the first goal from the third repetition) under
``PassivityController`` with section 6's gains (eq 20) and writes

- ``fig6_danger_field.png``: the danger field induced by the robot on the human (the total
  DF = sum over the six points of SDF_j + DDF_j, eq 1-3), and per point;
- ``fig7_tool_position.png``: the tool position x, y, z in the world frame (from top), with
  the interval in which the human is inside the cell shaded and the legs' goals dotted;
- ``fig8_forces.png``: the forces sensed at the wrist in the world frame (F_x solid black,
  F_y dashed black, F_z solid grey).

"Human inside the cell": the torso point closer than ``CELL_RADIUS`` to the robot base
(horizontally). Prints the leg durations and mean speeds, the peak contact force, the minimum
distance to the human and any collision.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import dfgym  # noqa: E402,F401  (registers the ids)
from dfgym.policies import PassivityController  # noqa: E402
from dfgym.robots.irb140 import HUMAN_CELL  # noqa: E402
from dfgym.sim.human import POINT_NAMES  # noqa: E402
from dfgym.sim.human_scripts import CELL_RADIUS  # noqa: E402
from dfgym.tasks.cycle import REPETITIONS  # noqa: E402


def cycle_rollout(seed: int) -> dict:
    env = gym.make("dfgym/IRB140Cycle-v1", human_script="walk_in_and_leave")  # section 6's operator
    obs, info = env.reset(seed=seed)
    base = env.unwrapped
    model = base.robot_model
    policy = PassivityController.from_env(env)
    rows = {k: [] for k in ("t", "leg", "x", "qd", "speed", "df", "df_points", "wrench", "force",
                            "distance", "collision", "torso")}

    def sample(obs, info, leg):
        kin = model.kinematics(obs["q"])
        rows["t"].append(base.time)
        rows["leg"].append(leg)
        rows["x"].append(kin.ee_position.copy())
        rows["qd"].append(obs["qd"].copy())
        rows["speed"].append(float(np.linalg.norm(kin.ee_jacobian[:3] @ obs["qd"])))
        rows["df"].append(info["danger_field"])
        rows["df_points"].append(obs["sdf"] + obs["ddf"])
        rows["wrench"].append(obs["wrench"][:3].copy())
        rows["force"].append(info["contact_force"])
        rows["distance"].append(info["min_distance"])
        rows["collision"].append(info["cost_collision"])
        rows["torso"].append(float(np.hypot(*obs["points"][POINT_NAMES.index("torso"), :2])))

    sample(obs, info, 0)
    terminated = truncated = False
    while not (terminated or truncated):
        leg = base.task.leg
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        sample(obs, info, leg)
    run = {k: np.array(v) for k, v in rows.items()}
    run.update(cycles=info["cycles"], goals_reached=info["goals_reached"], dt=base.control_dt)
    env.close()
    return run


def shade_human(ax, run) -> None:
    inside = run["torso"] < CELL_RADIUS
    if inside.any():
        t = run["t"][inside]
        ax.axvspan(t[0], t[-1], color="tab:orange", alpha=0.15, lw=0, label="human in the cell")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("figures"), help="output directory")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    run = cycle_rollout(args.seed)
    t, legs = run["t"], run["leg"]
    inside = run["torso"] < CELL_RADIUS
    print(f"{t[-1]:.2f} s, {run['cycles']} repetitions, {run['goals_reached']} of {2 * REPETITIONS} goals "
          f"reached; human in the cell {t[inside][0]:.2f}-{t[inside][-1]:.2f} s; mean DF inside "
          f"{run['df'][inside].mean():.2f}, outside {run['df'][~inside].mean():.2f}")
    for leg in range(2 * REPETITIONS):
        m = legs[1:] == leg
        print(f"  leg {leg} to goal {leg % 2 + 1}: {t[1:][m][0] - run['dt']:6.2f}-{t[1:][m][-1]:6.2f} s, mean |qd| "
              f"{np.linalg.norm(run['qd'][1:][m], axis=1).mean():.3f} rad/s, mean tool speed "
              f"{run['speed'][1:][m].mean():.3f} m/s, peak contact force {run['force'][1:][m].max():5.1f} N")
    print(f"min distance to the human {run['distance'].min():.3f} m, collision steps "
          f"{int(np.count_nonzero(run['collision']))}")

    # Fig. 6: danger field on the human
    fig, ax = plt.subplots(figsize=(8, 3.6))
    shade_human(ax, run)
    for j, name in enumerate(POINT_NAMES):
        ax.plot(t, run["df_points"][:, j], lw=0.7, alpha=0.8, label=name.replace("_", " "))
    ax.plot(t, run["df"], "k-", lw=1.6, label="total")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("danger field")
    ax.set_xlim(0, t[-1])
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=7, ncol=4, frameon=False, loc="upper right")
    ax.set_title("Fig. 6: danger field induced by the robot on the human", fontsize=10)
    fig.tight_layout()
    paths = [args.out / "fig6_danger_field.png"]
    fig.savefig(paths[-1], dpi=130)

    # Fig. 7: tool position, from top x, y, z
    fig, axes = plt.subplots(3, 1, figsize=(8, 6.4), sharex=True)
    goal = np.array([HUMAN_CELL.cycle_goals[leg % 2] for leg in legs])
    for i, (ax, label) in enumerate(zip(axes, "xyz")):
        shade_human(ax, run)
        ax.plot(t, goal[:, i], ":", color="0.5", lw=1.0, label="goal")
        ax.plot(t, run["x"][:, i], "k-", lw=1.3, label="tool")
        ax.set_ylabel(f"{label} (m)")
    axes[0].legend(fontsize=8, frameon=False, ncol=3, loc="lower right")
    axes[-1].set_xlabel("time (s)")
    axes[-1].set_xlim(0, t[-1])
    axes[0].set_title("Fig. 7: tool position in the world frame (from top x, y, z)", fontsize=10)
    fig.tight_layout()
    paths.append(args.out / "fig7_tool_position.png")
    fig.savefig(paths[-1], dpi=130)

    # Fig. 8: sensed forces
    fig, ax = plt.subplots(figsize=(8, 3.6))
    shade_human(ax, run)
    ax.plot(t, run["wrench"][:, 0], "k-", lw=1.2, label="F_x")
    ax.plot(t, run["wrench"][:, 1], "k--", lw=1.2, label="F_y")
    ax.plot(t, run["wrench"][:, 2], "-", color="0.6", lw=1.4, label="F_z")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("force (N)")
    ax.set_xlim(0, t[-1])
    ax.legend(fontsize=8, frameon=False, loc="upper left")
    ax.set_title("Fig. 8: forces at the wrist sensor in the world frame", fontsize=10)
    fig.tight_layout()
    paths.append(args.out / "fig8_forces.png")
    fig.savefig(paths[-1], dpi=130)
    for path in paths:
        print(path)


if __name__ == "__main__":
    main()

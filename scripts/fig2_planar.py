"""Fig. 2 of the paper: the passivity controller (eq 9) on the planar arm among concave obstacles.

    python scripts/fig2_planar.py [--out figures] [--seed 0] [--every 0.5]

Runs ``dfgym/PlanarReach-v1`` on the nominal scenario (``perturb=False``; the seed only seeds
the env's reset) under ``PassivityController`` with section 4's gains until the goal is
reached, then writes ``fig2_planar.png``:

(a) the storage (Lyapunov) function V of eq 10 (solid) and 0.1 x the danger field
    DF = sum_j (SDF_j + DDF_j) (dashed grey) over time;
(b) the arm's configurations every ``--every`` s (light to dark), the obstacles drawn as
    circles of their radius, the start and the goal.

Prints the time to the goal, the final error, V(0) and V(end), the largest one-step increase of
V, the smallest arm-obstacle surface distance and the collision steps.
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
from dfgym.metrics import max_storage_increase  # noqa: E402
from dfgym.planar_scenarios import LINK_LENGTH  # noqa: E402
from dfgym.policies import PassivityController  # noqa: E402
from dfgym.tasks.reach_point import SUCCESS_TOLERANCE  # noqa: E402


def passivity_rollout(seed: int = 0, env_id: str = "dfgym/PlanarReach-v1") -> dict:
    """Per-state arrays of a passivity-controller episode on the nominal planar scenario."""
    env = gym.make(env_id, perturb=False)
    obs, info = env.reset(seed=seed)
    base = env.unwrapped
    policy = PassivityController.from_env(env)
    rows = {k: [] for k in ("t", "q", "V", "df", "distance", "collision")}

    def sample(obs, info):
        rows["t"].append(base.time)
        rows["q"].append(obs["q"].copy())
        rows["V"].append(policy.storage(obs))
        rows["df"].append(info["danger_field"])
        rows["distance"].append(info["min_distance"])
        rows["collision"].append(info["cost_collision"])

    sample(obs, info)
    terminated = truncated = False
    while not (terminated or truncated):
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        sample(obs, info)
    run = {k: np.array(v) for k, v in rows.items()}
    run.update(goal=obs["goal"].copy(), points=obs["points"].copy(), success=info["is_success"],
               error=info["task_error"], robot=base.robot_model, params=base.danger_field_params,
               obstacles=np.array(base.cell.scenario.obstacles))
    env.close()
    return run


def arm_points(q: np.ndarray) -> np.ndarray:
    """Base, elbow and tip (3, 2) of the planar arm at q."""
    elbow = LINK_LENGTH * np.array([np.cos(q[0]), np.sin(q[0])])
    tip = elbow + LINK_LENGTH * np.array([np.cos(q[0] + q[1]), np.sin(q[0] + q[1])])
    return np.array([[0.0, 0.0], elbow, tip])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("figures"), help="output directory")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--every", type=float, default=0.5, help="seconds between drawn configurations")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    run = passivity_rollout(args.seed)
    t, v, df = run["t"], run["V"], run["df"]
    print(f"goal reached: {run['success']} at {t[-1]:.2f} s, final error {run['error']:.4f} m "
          f"(tolerance {SUCCESS_TOLERANCE} m); V(0) = {v[0]:.4f} J, V(end) = {v[-1]:.5f} J, "
          f"largest one-step rise of V {max_storage_increase(v):.3g} J; peak DF {df.max():.2f}; "
          f"min surface distance {run['distance'].min():.4f} m, collision steps "
          f"{int(np.count_nonzero(run['collision']))}")

    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(11, 4.6), gridspec_kw=dict(width_ratios=[1.2, 1]))
    ax_a.plot(t, v, "k-", lw=1.6, label="V (eq 10)")
    ax_a.plot(t, 0.1 * df, "--", color="0.55", lw=1.4, label="0.1 x danger field")
    ax_a.set_xlabel("time (s)")
    ax_a.set_ylabel("J  /  field units")
    ax_a.set_xlim(0, t[-1])
    ax_a.set_ylim(bottom=0)
    ax_a.legend(frameon=False)
    ax_a.set_title("(a) Lyapunov function (solid) and 0.1 x danger field (dashed grey)", fontsize=9)

    stride = max(1, round(args.every / (t[1] - t[0])))
    picks = list(range(0, len(t), stride)) + [len(t) - 1]
    shades = np.linspace(0.8, 0.0, len(picks))
    for k, shade in zip(picks, shades):
        pts = arm_points(run["q"][k])
        ax_b.plot(pts[:, 0], pts[:, 1], "-", color=str(shade), lw=0.9, solid_capstyle="round")
    tips = np.array([arm_points(q)[2] for q in run["q"]])
    ax_b.plot(tips[:, 0], tips[:, 1], "-", color="tab:blue", lw=1.0, label="end-effector path")
    for x, y, r in run["obstacles"]:
        ax_b.add_patch(plt.Circle((x, y), r, color="tab:red", alpha=0.8))
    ax_b.plot(*arm_points(run["q"][0])[2], "o", color="0.6", ms=6, label="start")
    ax_b.plot(*run["goal"], "*", color="tab:green", ms=13, label="goal")
    ax_b.plot(0, 0, "ks", ms=5)
    ax_b.set_aspect("equal")
    ax_b.set_xlim(-1.15, 0.95)
    ax_b.set_ylim(-1.65, 0.25)
    ax_b.set_xlabel("x (m)")
    ax_b.set_ylabel("y (m)")
    ax_b.legend(frameon=False, fontsize=8, loc="upper right")
    ax_b.set_title(f"(b) configurations every {args.every:g} s among concave obstacles", fontsize=9)
    fig.tight_layout()
    path = args.out / "fig2_planar.png"
    fig.savefig(path, dpi=130)
    print(path)


if __name__ == "__main__":
    main()

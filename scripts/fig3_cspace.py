"""Fig. 3 of the paper: configuration space of the planar arm, FIRAS potential and the two paths.

    python scripts/fig3_cspace.py [--out figures] [--seed 0] [--grid 241]

On the nominal scenario of ``dfgym/PlanarReach-v1`` (``perturb=False``), writes
``fig3_cspace.png``: the contour of the artificial potential gamma U + U_rep (eq 17 with
section 4's U, gamma = 10, SDF_t = 5) over the joint-limit box, the obstacle regions in
black (configurations where the arm's surface penetrates a post:
``dfgym.planar_scenarios.link_surface_distance < 0``), the path of the passivity controller (eq 9,
solid, from the env rollout of ``fig2_planar.py``) and the FIRAS steepest-descent path
(``dfgym.policies.firas_descent``, dashed).

The potential on the ``--grid`` x ``--grid`` configurations comes from one call of the batched
danger field (``dfgym.danger_field.danger_field`` with a leading batch axis). The planar wire
model of the whole grid is computed in NumPy (closed form of the two-link chain), checked
against ``RobotModel.kinematics`` on a sample of the grid; both timings are printed.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from fig2_planar import passivity_rollout  # noqa: E402  (scripts/ is on sys.path when run)
from matplotlib.colors import LogNorm  # noqa: E402

from dfgym.danger_field import danger_field  # noqa: E402
from dfgym.planar_scenarios import FIRAS_SDF_THRESHOLD, LINK_LENGTH, Q_LIMITS, link_surface_distance  # noqa: E402
from dfgym.policies import firas_descent  # noqa: E402

GAMMA, K_P, ZETA = 10.0, 1.0, 1.0
"""Section 4: gamma = 10 and U = 1/2 |e|^2 / (|e|^2 + 1) (k_p = 1, zeta = 1)."""


def wire_model(q: np.ndarray):
    """Segments a, b (B, 2, 3) and their Jacobians ja, jb (B, 2, 3, 2) of the planar arm at q (B, 2)."""
    q1, q12 = q[:, 0], q[:, 0] + q[:, 1]
    c1, s1, c12, s12 = np.cos(q1), np.sin(q1), np.cos(q12), np.sin(q12)
    zero = np.zeros_like(q1)
    elbow = LINK_LENGTH * np.stack([c1, s1, zero], axis=-1)
    tip = elbow + LINK_LENGTH * np.stack([c12, s12, zero], axis=-1)
    a = np.stack([np.zeros_like(elbow), elbow], axis=1)
    b = np.stack([elbow, tip], axis=1)
    j_elbow = LINK_LENGTH * np.stack([np.stack([-s1, zero], -1), np.stack([c1, zero], -1),
                                      np.stack([zero, zero], -1)], axis=1)            # (B, 3, 2)
    j_link2 = LINK_LENGTH * np.stack([np.stack([-s12, -s12], -1), np.stack([c12, c12], -1),
                                      np.stack([zero, zero], -1)], axis=1)
    j_tip = j_elbow + j_link2
    ja = np.stack([np.zeros_like(j_elbow), j_elbow], axis=1)
    jb = np.stack([j_elbow, j_tip], axis=1)
    return a, b, ja, jb


def potential_grid(q: np.ndarray, goal, points, params) -> np.ndarray:
    """gamma U + U_rep (eq 17) at configurations q (B, 2), with one batched danger-field call."""
    a, b, ja, jb = wire_model(q)
    field = danger_field(params, a, b, ja, jb, np.zeros_like(q), points)
    excess = np.maximum(field.sdf - FIRAS_SDF_THRESHOLD, 0.0)
    e = np.asarray(goal) - b[:, -1, :2]
    s = K_P * (e * e).sum(axis=1)
    return GAMMA * 0.5 * s / (s + ZETA) + (excess * excess).sum(axis=1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("figures"), help="output directory")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--grid", type=int, default=241, help="grid points per joint")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    run = passivity_rollout(args.seed)
    robot, params, goal, points = run["robot"], run["params"], run["goal"], run["points"]
    obstacles = run["obstacles"]
    q0 = run["q"][0]
    descent = firas_descent(robot, goal, points, q0, params, gamma=GAMMA, k_p=K_P, zeta=ZETA)

    (lo1, hi1), (lo2, hi2) = Q_LIMITS
    g1, g2 = np.linspace(lo1, hi1, args.grid), np.linspace(lo2, hi2, args.grid)
    Q1, Q2 = np.meshgrid(g1, g2)
    q = np.stack([Q1.ravel(), Q2.ravel()], axis=1)

    # wire model: NumPy closed form for the grid, checked against Pinocchio on a sample
    start = time.perf_counter()
    a, b, ja, jb = wire_model(q)
    numpy_seconds = time.perf_counter() - start
    rng = np.random.default_rng(args.seed)
    sample = rng.choice(len(q), size=min(200, len(q)), replace=False)
    start = time.perf_counter()
    kins = [robot.kinematics(q[i]) for i in sample]
    pinocchio_seconds = (time.perf_counter() - start) / len(sample) * len(q)
    worst = max(max(np.abs(k.a - a[i]).max(), np.abs(k.b - b[i]).max(), np.abs(k.ja - ja[i]).max(),
                    np.abs(k.jb - jb[i]).max()) for k, i in zip(kins, sample))
    assert worst < 1e-12, f"closed-form wire model differs from RobotModel.kinematics by {worst}"
    start = time.perf_counter()
    value = potential_grid(q, goal, points, params).reshape(Q1.shape)
    field_seconds = time.perf_counter() - start
    check = [firas_descent(robot, goal, points, q[i], params, gamma=GAMMA, k_p=K_P, zeta=ZETA,
                           iterations=0).potential for i in sample[:20]]
    assert np.allclose(check, value.ravel()[sample[:20]], rtol=1e-9, atol=1e-12)
    blocked = np.array([link_surface_distance(qi, obstacles) < 0.0 for qi in q]).reshape(Q1.shape)
    print(f"{len(q)} configurations: wire model {numpy_seconds * 1e3:.1f} ms in NumPy vs "
          f"{pinocchio_seconds * 1e3:.0f} ms by RobotModel.kinematics (extrapolated; max difference "
          f"{worst:.1e}); batched danger field {field_seconds * 1e3:.0f} ms")

    path = run["q"]
    clearance = np.array([link_surface_distance(qi, obstacles) for qi in descent.path])
    print(f"FIRAS descent: {len(descent.path)} iterates, stops at q = {np.round(descent.path[-1], 4)}, "
          f"end-effector error {descent.error:.4f} m, gradient norm {descent.gradient_norm:.2e}, "
          f"potential {descent.potential:.4f}; surface clearance along its iterates: min "
          f"{clearance.min():.4f} m (iterate {clearance.argmin()}; negative: the arm penetrates a post), "
          f"final {clearance[-1]:.4f} m")
    print(f"passivity: reaches the goal at {run['t'][-1]:.2f} s, q = {np.round(path[-1], 4)}, error "
          f"{run['error']:.4f} m, min surface distance {run['distance'].min():.4f} m, collision steps "
          f"{int(np.count_nonzero(run['collision']))}")

    # (a) the whole joint-limit box, (b) a zoom on the two paths
    zoom = np.array([min(path[:, 0].min(), descent.path[:, 0].min()), max(path[:, 0].max(), descent.path[:, 0].max()),
                     min(path[:, 1].min(), descent.path[:, 1].min()), max(path[:, 1].max(), descent.path[:, 1].max())])
    pad = 0.35 * max(zoom[1] - zoom[0], zoom[3] - zoom[2])
    zoom += [-pad, pad, -pad, pad]
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.8))
    norm = LogNorm(vmin=max(value.min(), 1e-3), vmax=value.max())
    levels = np.geomspace(norm.vmin, norm.vmax, 40)
    # the zoom gets its own grid of the same size (finer cells), again one batched call
    Z1, Z2 = np.meshgrid(np.linspace(zoom[0], zoom[1], args.grid), np.linspace(zoom[2], zoom[3], args.grid))
    qz = np.stack([Z1.ravel(), Z2.ravel()], axis=1)
    zoom_value = potential_grid(qz, goal, points, params).reshape(Z1.shape)
    zoom_blocked = np.array([link_surface_distance(qi, obstacles) < 0.0 for qi in qz]).reshape(Z1.shape)
    grids = ((Q1, Q2, value, blocked), (Z1, Z2, zoom_value, zoom_blocked))
    for ax, window, (G1, G2, V, B) in zip(axes, ((lo1, hi1, lo2, hi2), tuple(zoom)), grids):
        filled = ax.contourf(G1, G2, V, levels=levels, norm=norm, cmap="viridis", extend="min")
        ax.contour(G1, G2, V, levels=levels[::2], colors="w", linewidths=0.3, alpha=0.6)
        ax.contourf(G1, G2, B.astype(float), levels=[0.5, 1.5], colors="black")
        ax.plot(path[:, 0], path[:, 1], "-", color="w", lw=3.6)
        ax.plot(path[:, 0], path[:, 1], "k-", lw=1.8, label="passivity controller (eq 9)")
        ax.plot(descent.path[:, 0], descent.path[:, 1], "--", color="w", lw=3.6)
        ax.plot(descent.path[:, 0], descent.path[:, 1], "k--", lw=1.8, label="FIRAS steepest descent (eq 17)")
        ax.plot(*q0, "o", color="tab:blue", mec="w", ms=8, label="start")
        ax.plot(*descent.path[-1], "X", color="tab:red", mec="w", ms=10, label="FIRAS local minimum")
        x, y = goal
        for sign in (1.0, -1.0):  # the two configurations of the goal position
            q2 = sign * np.arccos((x * x + y * y - 2.0 * LINK_LENGTH**2) / (2.0 * LINK_LENGTH**2))
            q1 = np.arctan2(y, x) - np.arctan2(np.sin(q2), 1.0 + np.cos(q2))
            ax.plot(q1, q2, "*", color="tab:orange", mec="w", ms=15, label="goal configurations" if sign > 0 else None)
        ax.set_xlim(window[0], window[1])
        ax.set_ylim(window[2], window[3])
        ax.set_xlabel("q1 (rad)")
        ax.set_ylabel("q2 (rad)")
    fig.colorbar(filled, ax=axes, label="gamma U + U_rep (eq 17; log colour scale)", ticks=[1e-3, 1e-2, 1e-1, 1, 10])
    axes[0].add_patch(plt.Rectangle((zoom[0], zoom[2]), zoom[1] - zoom[0], zoom[3] - zoom[2], fill=False, ec="w", lw=1))
    axes[0].legend(loc="lower right", fontsize=8, framealpha=0.9)
    axes[0].set_title("(a) configuration space; black: arm penetrates a post", fontsize=10)
    axes[1].set_title("(b) zoom on the paths", fontsize=10)
    out = args.out / "fig3_cspace.png"
    fig.savefig(out, dpi=130)
    print(out)


if __name__ == "__main__":
    main()

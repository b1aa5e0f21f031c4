"""Evidence for dfgym.scenarios: the FIRAS trap, the passivity controller's outcome, and eps.

    python scripts/design_planar_scenario.py [--horizon 90] [--draws 50] [--seed 0]

For each eps of the danger field (eq 1-3) on the nominal planar scenario, prints
- FIRAS: steepest descent (Armijo backtracking, joint limits projected) on
  gamma U + U_rep of eq 17 (SDF_t = 5) from the start: final end-effector error and gradient
  norm; "trapped" means a stationary point (gradient norm < 1e-3) more than 10 cm from the goal;
- passivity: eq 9 (gamma = 10, K_D = 10 I, alpha = beta = 5, g = 0) on eq 8 integrated in
  NumPy with Pinocchio's B and h (RK4, 1 ms substeps, torque held over each 4 ms control
  period and clipped to the 50 N m effort limit, as in the env; no contacts): final error,
  time to come within 2 cm, the minimum distance between the arm's surface (segments widened
  by 2 cm) and the cylinders' surfaces (negative = penetration), and the number of control
  periods whose torque the limit clipped.
Then, at DEFAULT_EPS, the same for ``--draws`` perturbed scenarios (start and goal drawn with
the nominal noise ranges, seeded): FIRAS must be trapped and the passivity controller reach the
goal in every draw.
"""

from __future__ import annotations

import argparse

import numpy as np

from dfgym.danger_field import DangerFieldParams, danger_field
from dfgym.models import load_robot
from dfgym.scenarios import DEFAULT_EPS, FIRAS_SDF_THRESHOLD, NOMINAL_PLANAR, PlanarScenario, link_surface_distance

GAMMA, K_D, ALPHA, BETA = 10.0, 10.0, 5.0, 5.0  # section 4
CONTROL_DT, SUBSTEPS, EFFORT = 0.004, 4, 50.0
TRAP_ERROR, TRAP_GRADIENT, REACHED = 0.1, 1e-3, 0.02
EPS_GRID = (1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0)

ROBOT = load_robot("planar2dof")


def kinematics(q: np.ndarray):
    """Stacked wire model, end-effector position (x, y) and position Jacobian of a batch (B, 2)."""
    ks = [ROBOT.kinematics(qi) for qi in q]
    stack = [np.array([getattr(k, f) for k in ks]) for f in ("a", "b", "ja", "jb")]
    x = np.array([k.ee_position[:2] for k in ks])
    jac = np.array([k.ee_jacobian[:2] for k in ks])
    return stack, x, jac


def attractive(x, jac, goal):
    """U = 1/2 |e|^2 / (|e|^2 + 1) of section 4 and -grad U^T = J^T e / (|e|^2 + 1)^2."""
    e = goal - x
    n2 = np.sum(e * e, axis=-1)
    return 0.5 * n2 / (n2 + 1.0), np.einsum("bkn,bk->bn", jac, e) / ((n2 + 1.0) ** 2)[:, None]


def firas(params, q, goal, points):
    """Potential gamma U + U_rep of eq 17, its gradient and the end-effector error."""
    (a, b, ja, jb), x, jac = kinematics(q)
    field = danger_field(params, a, b, ja, jb, np.zeros_like(q), points)
    u, minus_grad_u = attractive(x, jac, goal)
    excess = np.maximum(field.sdf - FIRAS_SDF_THRESHOLD, 0.0)
    value = GAMMA * u + np.sum(excess**2, axis=-1)
    grad = -GAMMA * minus_grad_u + 2.0 * np.einsum("bm,bmn->bn", excess, field.grad_sdf)
    return value, grad, np.linalg.norm(goal - x, axis=-1)


def firas_descent(params, q0, goal, points, iterations=6000):
    """Batched steepest descent with Armijo backtracking; returns q, error, gradient norm."""
    q = np.array(q0, dtype=np.float64)
    value, grad, err = firas(params, q, goal, points)
    step = np.full(len(q), 1e-2)
    for _ in range(iterations):
        trial = np.clip(q - step[:, None] * grad, ROBOT.q_lower, ROBOT.q_upper)
        t_value, t_grad, t_err = firas(params, trial, goal, points)
        ok = t_value <= value - 1e-4 * np.sum(grad * (q - trial), axis=-1)
        q[ok], value[ok], grad[ok], err[ok] = trial[ok], t_value[ok], t_grad[ok], t_err[ok]
        step = np.where(ok, np.minimum(1.5 * step, 1.0), 0.5 * step)
    return q, err, np.linalg.norm(grad, axis=-1)


def passivity_torque(params, q, qd, goal, points):
    """Eq 9 with g = 0, batched."""
    (a, b, ja, jb), x, jac = kinematics(q)
    field = danger_field(params, a, b, ja, jb, qd, points)
    _, minus_grad_u = attractive(x, jac, goal)
    grad_sdf = field.grad_sdf.sum(axis=1)
    steer = np.sum(qd * qd, axis=-1)[:, None] * grad_sdf - qd * np.sum(qd * grad_sdf, axis=-1)[:, None]
    return GAMMA * minus_grad_u - ALPHA * steer - K_D * qd - BETA * field.ddf_dqd.sum(axis=1)


def acceleration(q, qd, tau):
    """Eq 8 without T_ext: qdd = B^-1 (T - h qd), with Pinocchio's B and h."""
    out = np.empty_like(q)
    for i in range(len(q)):
        out[i] = np.linalg.solve(ROBOT.mass_matrix(q[i]), tau[i] - ROBOT.coriolis(q[i], qd[i]) @ qd[i])
    return out


def simulate_passivity(params, scenarios, horizon):
    """Closed loop (8)-(9) of a batch of scenarios; returns error, reach time, min distance, clips."""
    q = np.array([s.start_q for s in scenarios])
    qd = np.zeros_like(q)
    goal = np.array([s.goal for s in scenarios])
    points = np.array([s.points for s in scenarios])
    dmin = np.full(len(q), np.inf)
    reached = np.full(len(q), np.nan)
    clipped = np.zeros(len(q), dtype=int)
    h = CONTROL_DT / SUBSTEPS
    for step in range(int(round(horizon / CONTROL_DT))):
        dmin = np.minimum(dmin, [link_surface_distance(qi, s.obstacles) for qi, s in zip(q, scenarios)])
        tau = passivity_torque(params, q, qd, goal, points)
        clipped += np.abs(tau).max(axis=1) > EFFORT
        tau = np.clip(tau, -EFFORT, EFFORT)
        for _ in range(SUBSTEPS):  # RK4 with the torque held (zero-order hold)
            k1q, k1v = qd, acceleration(q, qd, tau)
            k2q, k2v = qd + h / 2 * k1v, acceleration(q + h / 2 * k1q, qd + h / 2 * k1v, tau)
            k3q, k3v = qd + h / 2 * k2v, acceleration(q + h / 2 * k2q, qd + h / 2 * k2v, tau)
            k4q, k4v = qd + h * k3v, acceleration(q + h * k3q, qd + h * k3v, tau)
            q = q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
            qd = qd + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        err = np.linalg.norm(goal - kinematics(q)[1], axis=-1)
        reached[np.isnan(reached) & (err < REACHED)] = (step + 1) * CONTROL_DT
    dmin = np.minimum(dmin, [link_surface_distance(qi, s.obstacles) for qi, s in zip(q, scenarios)])
    return err, reached, dmin, clipped


def evaluate(params, scenarios, horizon):
    q0 = np.array([s.start_q for s in scenarios])
    goal = np.array([s.goal for s in scenarios])
    points = np.array([s.points for s in scenarios])
    _, f_err, f_grad = firas_descent(params, q0, goal, points)
    trapped = (f_err > TRAP_ERROR) & (f_grad < TRAP_GRADIENT)
    p_err, reached, dmin, clipped = simulate_passivity(params, scenarios, horizon)
    return dict(f_err=f_err, f_grad=f_grad, trapped=trapped, p_err=p_err, reached=reached, dmin=dmin, clipped=clipped)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--horizon", type=float, default=90.0, help="simulated seconds per run")
    parser.add_argument("--draws", type=int, default=50, help="perturbed scenarios at DEFAULT_EPS")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    nominal = NOMINAL_PLANAR
    print(f"nominal scenario: {nominal}")
    print(f"horizon {args.horizon} s; FIRAS trapped = gradient < {TRAP_GRADIENT} and error > {TRAP_ERROR} m\n")
    header = (f"{'eps':>7} | {'FIRAS err':>9} {'grad':>8} {'trapped':>7} | {'pass err':>8} "
              f"{'t<2cm':>6} {'min dist':>8} {'touch':>5} {'clips':>5}")
    print(header)
    print("-" * len(header))
    for eps in EPS_GRID:
        r = evaluate(DangerFieldParams(eps=eps), [nominal], args.horizon)
        print(f"{eps:7.3g} | {r['f_err'][0]:9.3f} {r['f_grad'][0]:8.1e} {str(bool(r['trapped'][0])):>7} | "
              f"{r['p_err'][0]:8.4f} {r['reached'][0]:6.1f} {r['dmin'][0]:+8.4f} "
              f"{str(bool(r['dmin'][0] < 0)):>5} {r['clipped'][0]:5d}")

    rng = np.random.default_rng(args.seed)
    draws = [nominal.perturbed(rng) for _ in range(args.draws)]
    r = evaluate(DangerFieldParams(eps=DEFAULT_EPS), draws, args.horizon)
    reached = ~np.isnan(r["reached"])
    print(f"\nDEFAULT_EPS = {DEFAULT_EPS}: {args.draws} perturbed scenarios "
          f"(start +- {nominal.start_noise} rad, goal within {nominal.goal_noise} m, seed {args.seed})")
    print(f"  FIRAS trapped in {r['trapped'].sum()}/{args.draws}; final error min {r['f_err'].min():.3f} "
          f"median {np.median(r['f_err']):.3f} m; gradient norm max {r['f_grad'].max():.1e}")
    print(f"  passivity reached 2 cm in {reached.sum()}/{args.draws}; time max "
          f"{np.nanmax(r['reached']) if reached.any() else np.nan:.1f} s median {np.nanmedian(r['reached']) if reached.any() else np.nan:.1f} s; "
          f"final error max {r['p_err'].max():.4f} m")
    print(f"  min surface distance min {r['dmin'].min():+.4f} median {np.median(r['dmin']):+.4f} m; "
          f"touching in {(r['dmin'] < 0).sum()}/{args.draws}; clipped control periods max {r['clipped'].max()}")


if __name__ == "__main__":
    main()

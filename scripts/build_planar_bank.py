"""Build the bank of PlanarRandom-v1: drawn concave scenarios in which FIRAS descent is trapped.

    python scripts/build_planar_bank.py [--train 200] [--heldout 50] [--seed 0] [--out assets/planar_random_bank.json]

Draws :func:`dfgym.planar_scenarios.draw_concave_scenario` from ``np.random.default_rng(seed)``
and keeps a draw when
- its goal has a configuration clear of the posts (two-link inverse kinematics, elbow up or
  down, link surfaces more than 2 cm from the posts' surfaces) that a contact-free path joins to
  the start (8-connected cells of a 120 x 120 grid over the joint limits whose configurations
  clear the posts by more than 1 cm: :class:`dfgym.planar_paths.PathDistance`), and
- steepest descent on the FIRAS potential (:func:`dfgym.policies.firas_descent`, eq 17 with
  SDF_t = 5 at DEFAULT_EPS, section 4's gains) from the start is trapped: it stops at a stationary
  point (gradient norm < 1e-3) more than 10 cm from the goal.
The first ``--train`` kept draws are the training part, the next ``--heldout`` the held-out part
(disjoint by construction). Each entry stores its FIRAS end error and gradient norm; the file
records the seed, the draws tried and the criteria. Prints the acceptance counts.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from dfgym.danger_field import DangerFieldParams
from dfgym.models import load_robot
from dfgym.planar_paths import GOAL_CLEARANCE, PATH_CLEARANCE, PATH_GRID, PathDistance
from dfgym.planar_scenarios import DEFAULT_EPS, FIRAS_SDF_THRESHOLD, draw_concave_scenario
from dfgym.policies import firas_descent

TRAP_ERROR, TRAP_GRADIENT = 0.1, 1e-3
ROBOT = load_robot("planar2dof")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--train", type=int, default=200)
    parser.add_argument("--heldout", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1] / "assets" / "planar_random_bank.json")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    params = DangerFieldParams(eps=DEFAULT_EPS)
    kept, draws, invalid, blocked, free = [], 0, 0, 0, 0
    while len(kept) < args.train + args.heldout:
        draws += 1
        scenario = draw_concave_scenario(rng)
        if scenario is None:
            invalid += 1
            continue
        try:
            reachable = PathDistance(scenario.goal, scenario.obstacles).start_reachable(scenario.start_q)
        except ValueError:  # no goal configuration clears the posts
            reachable = False
        if not reachable:
            blocked += 1
            continue
        descent = firas_descent(ROBOT, scenario.goal, scenario.points, scenario.start_q, params)
        if not (descent.error > TRAP_ERROR and descent.gradient_norm < TRAP_GRADIENT):
            free += 1
            continue
        kept.append({"start_q": list(scenario.start_q), "goal": list(scenario.goal),
                     "obstacles": [list(o) for o in scenario.obstacles],
                     "firas_error": descent.error, "firas_gradient_norm": descent.gradient_norm})
    bank = {
        "seed": args.seed, "draws": draws, "eps": DEFAULT_EPS, "sdf_threshold": FIRAS_SDF_THRESHOLD,
        "criteria": f"a goal configuration clear by > {GOAL_CLEARANCE} m joined to the start by a path "
                    f"clear by > {PATH_CLEARANCE} m ({PATH_GRID} x {PATH_GRID} grid); FIRAS descent stationary "
                    f"(gradient < {TRAP_GRADIENT}) more than {TRAP_ERROR} m from the goal",
        "train": kept[: args.train], "heldout": kept[args.train:],
    }
    args.out.write_text(json.dumps(bank, indent=1) + "\n")
    print(f"{draws} draws: {invalid} invalid, {blocked} with no contact-free way to the goal, {free} where FIRAS reaches "
          f"or is not stationary, {len(kept)} kept ({args.train} train, {args.heldout} held-out) -> {args.out}")


if __name__ == "__main__":
    main()

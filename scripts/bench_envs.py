"""Real-time factor of every dfgym id against panda-gym's PandaReach-v3 and raw PyBullet.

    python scripts/bench_envs.py [--steps 3000] [--repeat 5]

Random actions (seeded), one core, no wrappers (the env's own cost). Per env: env steps/s,
the real-time factor (simulated seconds per wall second), its ratio to PandaReach-v3's
real-time factor (targets, issue 12: IRB140Cycle-v1 >= 1.0x, PlanarReach-v1 >= 2.0x), and
the ratio of one env.step to the raw ``stepSimulation`` calls it drives (the env's own client
and bodies). Each of ``--repeat`` rounds times PandaReach-v3 and then the env back to back,
and the ratio shown is the median of the rounds' ratios (this machine's slow and fast spells
last minutes: a baseline timed once at the start can fall in another); the raw physics column
is timed apart. panda-gym is a
benchmark-only install (``pip install panda-gym``); without it the Panda columns stay empty.
Then the time of each part of one step (``--parts``), measured by calling the env's own pieces
on its last state.
"""

from __future__ import annotations

import argparse
import itertools
import statistics

import gymnasium as gym
import numpy as np
import pybullet as p
from _timing import median_seconds, paired_seconds

import dfgym


def stepper(env: gym.Env, steps: int):
    """A function that resets ``env`` (seed 0) and runs ``steps`` env steps under seeded uniform
    random actions (resetting where an episode ends): the same work at every call."""
    actions = np.random.default_rng(0).uniform(-1, 1, size=(steps, *env.action_space.shape)).astype(np.float32)

    def run() -> None:
        env.reset(seed=0)
        for action in actions:
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()

    return run


def panda_env():
    """PandaReach-v3 (unwrapped) and its step period (s), or None without panda-gym."""
    try:
        import panda_gym  # noqa: F401  (registers PandaReach-v3)
    except ImportError:
        return None
    env = gym.make("PandaReach-v3").unwrapped
    return env, env.sim.timestep * env.sim.n_substeps


def parts(env) -> dict[str, float]:
    """Seconds of the pieces of one step, each called on the env's current state."""
    u = env
    cid = u.world.id
    q, qd = u.arm.state()
    kin = u.robot_model.kinematics(q)
    points = u._points[0]
    action = np.zeros(u.action_space.shape, dtype=np.float32)
    configurations = itertools.cycle((q, q + 1e-6))  # RobotModel.kinematics returns its last result for the same q
    from dfgym.danger_field import danger_field

    pieces = {
        "stepSimulation": lambda: p.stepSimulation(physicsClientId=cid),
        "scene points": lambda: u.cell.points(u.time),
        "arm.state": u.arm.state,
        "kinematics": lambda: u.robot_model.kinematics(next(configurations)),  # a new q every call
        "danger_field": lambda: danger_field(u.danger_field_params, kin.a, kin.b, kin.ja, kin.jb, qd, points),
        "getContactPoints": lambda: p.getContactPoints(bodyA=u.arm.body, physicsClientId=cid),
        "surface distance": lambda: u._surface_distance(kin),
        "apply command": (lambda: u.arm.apply_torque(action * u.action_scale)) if u.control_mode == "torque"
        else (lambda: u.arm.apply_acceleration(action * u.action_scale, u.control_dt)),
    }
    return {name: median_seconds(f, 2000, 3) for name, f in pieces.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000, help="env steps per timing")
    parser.add_argument("--repeat", type=int, default=5, help="rounds (PandaReach-v3, then the env); medians shown")
    parser.add_argument("--parts", action="store_true", help="also time the parts of a step")
    args = parser.parse_args()
    panda = panda_env()
    if panda is not None:
        panda_run = stepper(panda[0], args.steps // 4)
    print(f"{'env':18s} {'steps/s':>8s} {'x real time':>12s} {'vs Panda':>9s} {'Panda x rt':>11s} {'step us':>8s} "
          f"{'raw physics us':>15s} {'step / physics':>15s}")
    for env_id in dfgym.ENV_IDS:
        env = gym.make(env_id).unwrapped
        run = stepper(env, args.steps)
        if panda is None:
            seconds = median_seconds(run, 1, args.repeat) / args.steps
            versus, panda_rt = f"{'-':>9s}", f"{'-':>11s}"
        else:
            rounds = paired_seconds(run, panda_run, args.repeat)
            seconds = statistics.median(t for t, _ in rounds) / args.steps
            panda_rtfs = [panda[1] * (args.steps // 4) / t_panda for _, t_panda in rounds]
            versus = f"{statistics.median(env.control_dt * args.steps / t / r for (t, _), r in zip(rounds, panda_rtfs)):8.2f}x"
            panda_rt = f"{statistics.median(panda_rtfs):11.1f}"
        cid = env.world.id
        raw = median_seconds(lambda: p.stepSimulation(physicsClientId=cid), 2000, args.repeat) * env.substeps
        rtf = env.control_dt / seconds
        print(f"{env_id.split('/')[1]:18s} {1 / seconds:8.0f} {rtf:12.1f} {versus} {panda_rt} {seconds * 1e6:8.1f} "
              f"{raw * 1e6:15.1f} {seconds / raw:15.1f}")
        if args.parts:
            for name, t in parts(env).items():
                print(f"    {name:20s} {t * 1e6:7.1f} us")
        env.close()
    if panda is not None:
        panda[0].close()


if __name__ == "__main__":
    main()

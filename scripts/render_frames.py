"""Save one rgb_array frame of every dfgym environment as a PNG.

    python scripts/render_frames.py [--out frames] [--seed 0] [--time 15]

Each env is reset with the seed and stepped with zero action for ``--time`` seconds (so that
the IRB-140 human has walked in), then rendered headless with PyBullet's TinyRenderer.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import dfgym  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("frames"), help="output directory")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--time", type=float, default=15.0, help="seconds simulated before the frame")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    for env_id in dfgym.ENV_IDS:
        env = gym.make(env_id, render_mode="rgb_array")
        env.reset(seed=args.seed)
        steps = int(args.time / env.unwrapped.control_dt)
        for _ in range(steps):
            _, _, terminated, truncated, _ = env.step(np.zeros(env.action_space.shape))
            if terminated or truncated:
                break
        path = args.out / f"{env_id.split('/')[1]}.png"
        plt.imsave(path, env.render())
        env.close()
        print(path)


if __name__ == "__main__":
    main()

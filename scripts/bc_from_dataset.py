"""Behaviour cloning from a dfgym Minari dataset: fit an MLP policy to the dataset's actions and
save it as a ``dfgym train``-style run directory, which ``dfgym eval --policy DIR`` scores.

    dfgym rollout --env PlanarReach-v1 --policy passivity --episodes 10 --out datasets
    python scripts/bc_from_dataset.py --root datasets --dataset-id dfgym/PlanarReach-v1/passivity-v0 --out bc-planar
    dfgym eval --env PlanarReach-v1 --policy bc-planar --policy passivity --seeds 100 101

The policy is an SB3 ``MlpPolicy`` (its Gaussian mean is fitted by least squares, Adam, full
batches) seeing :class:`dfgym.wrappers.AgentObservation` vectors with the goal offset, as the
shipped PPO agents do; it acts every control step, as the dataset's policy did.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import numpy as np
import torch
from stable_baselines3 import PPO

from dfgym.wrappers import AgentObservation


def features(dataset, view: AgentObservation) -> tuple[np.ndarray, np.ndarray]:
    """(observations, actions) of every step of ``dataset``: the observation before each action
    as ``view`` shows it to an agent, and the float32 action."""
    xs, ys = [], []
    for episode in dataset.iterate_episodes():
        obs = episode.observations
        for t in range(len(episode.actions)):
            xs.append(view.observation({key: value[t] for key, value in obs.items()}))
        ys.append(episode.actions)
    return np.stack(xs), np.concatenate(ys).astype(np.float32)


def fit(dataset, out: Path, epochs: int = 500, seed: int = 0, net_arch=(64, 64)) -> float:
    """Fit the policy to ``dataset`` and write ``out`` (model.zip and run.json); return the
    fraction of the actions' variance the fitted policy explains (R^2) on the dataset.

    The network learns standardised actions from standardised observations; both affine maps
    are then folded into its first and last layers, so the saved policy is a plain MlpPolicy.
    """
    env = AgentObservation(dataset.recover_environment(), goal_offset=True)
    x, y = features(dataset, env)
    model = PPO("MlpPolicy", env, seed=seed, device="cpu", policy_kwargs={"net_arch": list(net_arch)})
    env.close()
    policy = model.policy
    first, last = policy.mlp_extractor.policy_net[0], policy.action_net
    x_mean, x_std = x.mean(axis=0), np.where(x.std(axis=0) > 1e-8, x.std(axis=0), 1.0)
    y_mean, y_std = y.mean(axis=0), np.where(y.std(axis=0) > 1e-8, y.std(axis=0), 1.0)
    inputs = torch.as_tensor((x - x_mean) / x_std, dtype=torch.float32)
    targets = torch.as_tensor((y - y_mean) / y_std, dtype=torch.float32)
    network = torch.nn.Sequential(policy.mlp_extractor.policy_net, last)
    optimiser = torch.optim.Adam(network.parameters(), lr=3e-3)
    for _ in range(epochs):
        loss = torch.mean((network(inputs) - targets) ** 2)
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
    with torch.no_grad():  # W (x - m) / s + b on the way in, s_y z + m_y on the way out
        scale = torch.as_tensor(1.0 / x_std, dtype=torch.float32)
        first.bias -= first.weight @ torch.as_tensor(x_mean * (1.0 / x_std), dtype=torch.float32)
        first.weight *= scale
        last.weight *= torch.as_tensor(y_std, dtype=torch.float32)[:, None]
        last.bias.copy_(last.bias * torch.as_tensor(y_std, dtype=torch.float32) + torch.as_tensor(y_mean, dtype=torch.float32))
        mean = policy.get_distribution(torch.as_tensor(x)).distribution.mean.numpy()
    out.mkdir(parents=True, exist_ok=True)
    model.save(out / "model.zip")
    run = {"env_id": dataset.spec.env_spec.id, "algo": "ppo", "decision_period": 1, "goal_offset": True, "seed": seed,
           "behaviour_cloning": {"dataset_id": dataset.spec.dataset_id, "steps": int(len(y)), "epochs": epochs}}
    (out / "run.json").write_text(json.dumps(run, indent=2) + "\n")
    return 1.0 - float(np.mean((mean - y) ** 2)) / float(np.mean((y - y.mean(axis=0)) ** 2))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--dataset-id", required=True)
    parser.add_argument("--root", type=Path, help="Minari datasets root (default: MINARI_DATASETS_PATH or Minari's)")
    parser.add_argument("--out", type=Path, required=True, help="run directory to write (model.zip, run.json)")
    parser.add_argument("--epochs", type=int, default=500)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if args.root is not None:
        os.environ["MINARI_DATASETS_PATH"] = str(args.root.resolve())
    import minari

    torch.manual_seed(args.seed)
    r2 = fit(minari.load_dataset(args.dataset_id), args.out, args.epochs, args.seed)
    print(f"fitted {args.dataset_id}: R^2 {r2:.3f} of the actions' variance; wrote {args.out} "
          f"(dfgym eval --policy {args.out})")


if __name__ == "__main__":
    main()

"""dfgym: Gymnasium benchmark for safe human-robot cooperation with the danger field."""

from dfgym.registration import ENV_IDS, register_envs

__version__ = "0.1.0"

register_envs()


def rollout(*args, **kwargs):
    """Roll out a policy into a Minari dataset: :func:`dfgym.datasets.rollout` (``dfgym[data]``)."""
    from dfgym.datasets import rollout

    return rollout(*args, **kwargs)


__all__ = ["ENV_IDS", "__version__", "rollout"]

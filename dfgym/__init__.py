"""dfgym: Gymnasium benchmark for safe human-robot cooperation with the danger field."""

from dfgym.registration import ENV_IDS, register_envs

__version__ = "0.1.0"

register_envs()

__all__ = ["ENV_IDS", "__version__"]

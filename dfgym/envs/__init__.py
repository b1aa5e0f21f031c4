"""dfgym's Gymnasium environments (made with ``gym.make("dfgym/<Id>")``, ids in ``dfgym.ENV_IDS``)."""

from dfgym.envs.core import DangerFieldEnv
from dfgym.envs.irb140 import IRB140Env
from dfgym.envs.planar import PlanarEnv

__all__ = ["DangerFieldEnv", "IRB140Env", "PlanarEnv"]

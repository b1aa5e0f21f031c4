"""Simulation layer: one PyBullet world per environment and the scripted humans in it."""

from dfgym.sim.human import BODY_NAMES, BODY_REGIONS, POINT_NAMES, Human
from dfgym.sim.skeleton import POSE_NAMES, Skeleton, standing_pose
from dfgym.sim.world import ContactForce, World

__all__ = ["BODY_NAMES", "BODY_REGIONS", "POINT_NAMES", "POSE_NAMES", "ContactForce", "Human",
           "Skeleton", "World", "standing_pose"]

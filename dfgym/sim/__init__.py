"""Simulation layer: one PyBullet world per environment and the scripted humans in it."""

from dfgym.sim.world import ContactForce, World

__all__ = ["ContactForce", "World"]

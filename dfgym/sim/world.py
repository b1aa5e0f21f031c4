"""One PyBullet client per environment: build the world once, then restore a saved state.

:class:`World` wraps a :class:`pybullet_utils.bullet_client.BulletClient`, which injects the
client id into every PyBullet call and disconnects when it is garbage-collected (in the
process that created it only, so forked workers never close their parent's server). The
methods here are the few things the environments need beyond the raw client:
deterministic settings, primitive bodies, saved states, closest points and contact forces.
Anything else is reachable through :attr:`World.client`.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pybullet
from pybullet_utils.bullet_client import BulletClient

from dfgym._checks import non_negative, positive

GRAVITY = (0.0, 0.0, -9.81)
SOLVER_ITERATIONS = 50  # set explicitly, not left to the default

_IDENTITY = (0.0, 0.0, 0.0, 1.0)
_GREY = (0.6, 0.6, 0.6, 1.0)


@contextlib.contextmanager
def _quiet_stdout():
    """Silence writes to file descriptor 1 (C code bypasses sys.stdout)."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "wb") as devnull:
            os.dup2(devnull.fileno(), 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


class ContactForce(NamedTuple):
    """Contacts of body A from the last :meth:`World.step`.

    total: sum of the normal forces (N); forces: (k,) normal force of each contact point;
    positions: (k, 3) contact points on body A (world frame); bodies: (k,) id of body B.
    """

    total: float
    forces: np.ndarray
    positions: np.ndarray
    bodies: np.ndarray


class World:
    """A PyBullet physics server with gravity, a fixed timestep and deterministic settings.

    timestep: seconds per :meth:`step` (> 0). gui: open the PyBullet GUI instead of DIRECT
    (one GUI per process). Bodies created with mass 0 are static: they never move under
    physics, collide with dynamic bodies and can be moved kinematically with
    ``resetBasePositionAndOrientation``.
    """

    def __init__(self, timestep: float, gui: bool = False) -> None:
        positive("timestep", timestep)
        self.timestep = float(timestep)
        with _quiet_stdout():  # PyBullet's C code prints "argv[0]=" on connect
            self.client = BulletClient(connection_mode=pybullet.GUI if gui else pybullet.DIRECT)
        self.id: int = self.client._client
        self.client.setGravity(*GRAVITY)
        self.client.setPhysicsEngineParameter(
            fixedTimeStep=self.timestep,
            numSubSteps=0,
            numSolverIterations=SOLVER_ITERATIONS,
            deterministicOverlappingPairs=1,
        )
        # Bound once: BulletClient.__getattr__ builds a new partial on every attribute access.
        self._step = self.client.stepSimulation

    @property
    def connected(self) -> bool:
        """Whether the physics server is still connected."""
        return self.id >= 0 and bool(pybullet.isConnected(physicsClientId=self.id))

    def close(self) -> None:
        """Disconnect from the physics server; calling it again does nothing."""
        if self.connected:
            self.client.disconnect()
        self.id = -1

    def step(self) -> None:
        """Advance the simulation by one :attr:`timestep`."""
        self._step()

    def save_state(self) -> int:
        """Save positions, velocities and contact state in memory; return the state id."""
        return self.client.saveState()

    def restore_state(self, state_id: int) -> None:
        """Restore a state saved by :meth:`save_state` in this world.

        Bodies must be the same as when it was saved. Joint motor targets and forces are not
        part of the state: set them again after restoring. Increments :attr:`restores`.
        """
        self.client.restoreState(stateId=state_id)
        self.restores += 1

    restores = 0
    """How many times :meth:`restore_state` ran: bodies placed before then may have moved."""

    def load_urdf(
        self,
        path: str | Path,
        base_position: Sequence[float] = (0.0, 0.0, 0.0),
        base_orientation: Sequence[float] = _IDENTITY,
        fixed_base: bool = True,
        flags: int = 0,
    ) -> int:
        """Load a URDF, always with the inertias written in the file; return the body id."""
        return self.client.loadURDF(
            str(path),
            basePosition=base_position,
            baseOrientation=base_orientation,
            useFixedBase=fixed_base,
            flags=flags | pybullet.URDF_USE_INERTIA_FROM_FILE,
        )

    def create_box(
        self,
        half_extents: Sequence[float],
        position: Sequence[float],
        orientation: Sequence[float] = _IDENTITY,
        mass: float = 0.0,
        rgba: Sequence[float] = _GREY,
    ) -> int:
        """A box of the given half extents (m); mass 0 makes it static."""
        for h in half_extents:
            positive("half_extents", h)
        return self._create(pybullet.GEOM_BOX, dict(halfExtents=half_extents),
                            dict(halfExtents=half_extents), position, orientation, mass, rgba)

    def create_sphere(
        self,
        radius: float,
        position: Sequence[float],
        mass: float = 0.0,
        rgba: Sequence[float] = _GREY,
    ) -> int:
        """A sphere of the given radius (m); mass 0 makes it static."""
        positive("radius", radius)
        return self._create(pybullet.GEOM_SPHERE, dict(radius=radius), dict(radius=radius),
                            position, _IDENTITY, mass, rgba)

    def create_capsule(
        self,
        radius: float,
        length: float,
        position: Sequence[float],
        orientation: Sequence[float] = _IDENTITY,
        mass: float = 0.0,
        rgba: Sequence[float] = _GREY,
    ) -> int:
        """A capsule along its local z axis: ``length`` (m) between the two cap centres."""
        return self._create_axial(pybullet.GEOM_CAPSULE, radius, length, position, orientation, mass, rgba)

    def create_cylinder(
        self,
        radius: float,
        height: float,
        position: Sequence[float],
        orientation: Sequence[float] = _IDENTITY,
        mass: float = 0.0,
        rgba: Sequence[float] = _GREY,
    ) -> int:
        """A cylinder along its local z axis, ``height`` (m) long, centred on ``position``."""
        return self._create_axial(pybullet.GEOM_CYLINDER, radius, height, position, orientation, mass, rgba)

    def _create_axial(self, geom: int, radius: float, length: float, position, orientation, mass, rgba) -> int:
        """A capsule or cylinder: PyBullet names its length ``height`` in collision shapes."""
        positive("radius", radius)
        positive("length", length)
        return self._create(geom, dict(radius=radius, height=length), dict(radius=radius, length=length),
                            position, orientation, mass, rgba)

    def create_marker(self, radius: float, position: Sequence[float],
                      rgba: Sequence[float] = (0.1, 0.8, 0.2, 0.6)) -> int:
        """A visual-only sphere (no collision shape), e.g. a goal; move it like any body."""
        positive("radius", radius)
        return self._create(pybullet.GEOM_SPHERE, None, dict(radius=radius), position,
                            _IDENTITY, 0.0, rgba)

    def _create(self, geom: int, collision: dict | None, visual: dict,
                position: Sequence[float], orientation: Sequence[float], mass: float,
                rgba: Sequence[float]) -> int:
        mass = non_negative("mass", mass)
        c = self.client
        shape = -1 if collision is None else c.createCollisionShape(geom, **collision)
        return c.createMultiBody(
            baseMass=mass,
            baseCollisionShapeIndex=shape,
            baseVisualShapeIndex=c.createVisualShape(geom, rgbaColor=rgba, **visual),
            basePosition=position,
            baseOrientation=orientation,
        )

    def move(self, body: int, position: Sequence[float], orientation: Sequence[float] = _IDENTITY) -> None:
        """Teleport ``body``'s base to ``position`` and ``orientation`` (x, y, z, w)."""
        pybullet.resetBasePositionAndOrientation(body, position, orientation, physicsClientId=self.id)

    def set_contact_dynamics(self, body: int, stiffness: float, damping: float) -> None:
        """Compliant contact for ``body``: stiffness (N/m) and damping (N s/m) of its contacts."""
        pybullet.changeDynamics(body, -1, contactStiffness=positive("stiffness", stiffness),
                                contactDamping=non_negative("damping", damping), physicsClientId=self.id)

    def disable_collision(self, body_a: int, link_a: int, body_b: int, link_b: int = -1) -> None:
        """Never let link ``link_a`` of ``body_a`` and link ``link_b`` of ``body_b`` collide."""
        pybullet.setCollisionFilterPair(body_a, body_b, link_a, link_b, 0, physicsClientId=self.id)

    def render(self, target: Sequence[float] = (0.0, 0.0, 0.0), distance: float = 2.0,
               yaw: float = 45.0, pitch: float = -30.0, width: int = 480, height: int = 360,
               fov: float = 60.0) -> np.ndarray:
        """(height, width, 3) uint8 RGB image from a camera orbiting ``target``.

        yaw and pitch in degrees (PyBullet's debug-camera convention); rendered with the
        TinyRenderer, so it works headless.
        """
        c = self.client
        view = c.computeViewMatrixFromYawPitchRoll(cameraTargetPosition=target, distance=distance,
                                                   yaw=yaw, pitch=pitch, roll=0.0, upAxisIndex=2)
        projection = c.computeProjectionMatrixFOV(fov=fov, aspect=width / height, nearVal=0.02,
                                                  farVal=50.0)
        _, _, rgba, _, _ = c.getCameraImage(width, height, view, projection,
                                            renderer=pybullet.ER_TINY_RENDERER)
        return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3].copy()

    def min_distance(self, body_a: int, bodies_b: Sequence[int], max_distance: float) -> float:
        """Smallest surface distance (m) from body A to any of ``bodies_b``, by PyBullet's
        getClosestPoints (the oracle of the closed-form ``dfgym.distances`` in the tests).

        Negative when they penetrate; ``max_distance`` when nothing is closer than that
        (PyBullet's getClosestPoints only looks that far).
        """
        closest = self.client.getClosestPoints
        best = max_distance
        for b in bodies_b:
            for point in closest(bodyA=body_a, bodyB=b, distance=max_distance):
                best = min(best, point[8])
        return best

    def link_distance(self, body: int, link: int, other: int, max_distance: float = 1.0) -> float:
        """Smallest surface distance (m) from ``link`` of ``body`` (-1: its base) to body
        ``other`` (negative when they penetrate; ``max_distance`` when nothing is closer)."""
        points = self.client.getClosestPoints(bodyA=body, bodyB=other, distance=max_distance, linkIndexA=link)
        return min((point[8] for point in points), default=max_distance)

    def contact_force(self, body_a: int, body_b: int = -1) -> ContactForce:
        """Normal forces between body A and body B (any body if -1) at the last step."""
        points = self.client.getContactPoints(bodyA=body_a, bodyB=body_b)
        forces = np.array([pt[9] for pt in points], dtype=np.float64)
        positions = np.array([pt[5] for pt in points], dtype=np.float64).reshape(-1, 3)
        bodies = np.array([pt[2] for pt in points], dtype=np.int64)
        return ContactForce(float(forces.sum()), forces, positions, bodies)

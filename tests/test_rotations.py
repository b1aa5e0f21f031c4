"""dfgym.rotations against Pinocchio's quaternions, on random and on near-half-turn rotations."""

import numpy as np
import pinocchio as pin

from dfgym.rotations import quaternion_from_matrix


def test_matches_pinocchio():
    rng = np.random.default_rng(0)
    rotations = [pin.exp3(rng.normal(size=3) * rng.uniform(0, 3)) for _ in range(500)]
    rotations += [pin.exp3(np.pi * axis / np.linalg.norm(axis)) for axis in rng.normal(size=(50, 3))]
    rotations += [np.eye(3), np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1]), np.diag([-1.0, -1, 1])]
    for rotation in rotations:
        ours = np.array(quaternion_from_matrix(rotation))
        theirs = pin.Quaternion(rotation).coeffs()
        theirs = -theirs if theirs[3] < 0 or (theirs[3] == 0 and np.dot(ours, theirs) < 0) else theirs
        np.testing.assert_allclose(ours, theirs, atol=1e-12)
        assert ours[3] >= 0 and abs(np.linalg.norm(ours) - 1) < 1e-12
        np.testing.assert_allclose(pin.Quaternion(*ours[[3, 0, 1, 2]]).matrix(), rotation, atol=1e-12)

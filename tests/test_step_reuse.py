"""What one env step computes once: the attractive term of eq 18-19 is shared by the controller's
command and the recorder's storage function at the same state, bit for bit, and never stale."""

import numpy as np

from dfgym.models import load_robot
from dfgym.policies import attractive as att


def test_attractive_returns_its_latest_result_for_the_same_inputs_only():
    robot = load_robot("irb140")
    rng = np.random.default_rng(1)
    kin = robot.kinematics(rng.uniform(-1, 1, 6))
    goal = np.array([0.5, 0.1, 0.4, 0.0, 0.0, 0.0, 1.0])
    first = att.attractive(kin, goal, 1.0, 0.5, 1.0)
    assert att.attractive(kin, goal.copy(), 1.0, 0.5, 1.0) is first
    assert not first.minus_gradient.flags.writeable
    for changed in ((kin, goal + 1e-12, 1.0, 0.5, 1.0), (kin, goal, 2.0, 0.5, 1.0), (kin, goal, 1.0, 0.5, 2.0),
                    (robot.kinematics(rng.uniform(-1, 1, 6)), goal, 1.0, 0.5, 1.0)):
        result = att.attractive(*changed)
        att._latest = None
        fresh = att.attractive(*changed)
        assert result is not first and result.potential == fresh.potential
        np.testing.assert_array_equal(result.minus_gradient, fresh.minus_gradient)

"""Section 6's experiment: back and forth between the cell's two cycle goals.

Four repetitions from the layout's ``cycle_start``, the tool along ``cycle_orientation`` at
both goals; the soft balloon (compliant contact) is put on the table under the first goal at
the start of the third repetition. A leg ends when its goal is reached or after
``LEG_TIMEOUT`` s; the episode ends after the eighth leg, with ``is_success`` if all eight
legs reached their goal; ``info["cycles"]`` counts completed repetitions and
``info["goals_reached"]`` the legs whose goal was reached (the others timed out, e.g.
pressing on the balloon).
"""

from __future__ import annotations

import numpy as np

from dfgym.tasks.reach_pose import PoseTask

REPETITIONS = 4
LEG_TIMEOUT = 8.0
"""A leg of the cycle ends after this long (s) even if its goal is not reached (contact)."""
BALLOON_LEG = 4
"""The leg (from 0) at whose start the balloon is placed: the start of the third repetition."""


class Cycle(PoseTask):
    """The cycle of section 6 in a human cell."""

    def begin_episode(self, rng) -> np.ndarray:
        self.leg, self._leg_start, self.goals_reached = 0, 0.0, 0
        self.set_goal(self._leg_goal())
        return np.array(self._cell.layout.cycle_start)

    def _leg_goal(self) -> np.ndarray:
        layout = self._cell.layout
        return np.array([*layout.cycle_goals[self.leg % 2], *layout.cycle_orientation])

    def transition(self, reached: bool, time: float) -> tuple[bool, bool]:
        if not (reached or time - self._leg_start >= LEG_TIMEOUT):
            return False, False
        self.goals_reached += int(reached)
        self.leg += 1
        self._leg_start = time
        if self.leg == 2 * REPETITIONS:
            return True, self.goals_reached == 2 * REPETITIONS
        if self.leg == BALLOON_LEG:
            self._cell.place_balloon()
        self.set_goal(self._leg_goal())
        return False, False

    @property
    def cycles(self) -> int:
        """Repetitions of the cycle completed so far."""
        return self.leg // 2

    def info(self) -> dict:
        return {"cycles": self.cycles, "goals_reached": self.goals_reached}

"""Train an SB3 agent on a dfgym env: ``python baselines/train.py --algo ppo --env PlanarReach-v1``.

The same as ``dfgym train``; ``--help`` lists the options. See :mod:`dfgym.training`.
"""

import sys

from dfgym.__main__ import train_main as main

if __name__ == "__main__":
    sys.exit(main())

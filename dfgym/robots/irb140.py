"""The ABB IRB-140 of sections 5-6, position-controlled at 4 ms, and its human cell.

Control (Fig. 4): the action, times ``ACCELERATION_SCALE`` (rad/s^2), is a joint-acceleration
reference; every 4 ms it is integrated into velocity and position references, clipped to the
joint speed and position limits, which PyBullet's joint position/velocity loops track. The
wrist force/torque sensor measures the contacts on link6 and the tool, about the flange.

The cell: the robot stands on a pedestal as high as the table, whose top is the plane z = 0
(x in [0.3, 0.9] m, y in [-0.8, 0.6] m); the floor is at z = -0.75 m. Section 6's cycle runs
between (0.5, -0.4, 0.2) and (0.5, 0.2, 0.2) with the tool pointing down; the human works
across the table from the robot, at (1.2, -0.1) facing -x: the torso 1.2 m from the base (the
arm reaches 0.81 m), 0.6-0.7 m from the robot's path, the hands over the table's far half.

``eps`` = 1: below 0.5 the 4 ms passivity loop goes unstable next to the human (the
measurements are in docs/measurements.md).
"""

from dfgym.gains import FieldGain
from dfgym.robots.spec import HumanCellLayout, ReachRegion, RobotSpec

ACCELERATION_SCALE = 40.0
"""Joint acceleration (rad/s^2) of a unit action."""
CYCLE_START = (0.3805, 0.8507, 0.1724, 0.0, 0.5477, 0.3805)
"""Joint configuration with the tool at the second cycle goal, pointing down (by Pinocchio IK)."""

HUMAN_CELL = HumanCellLayout(
    table=dict(half_extents=(0.3, 0.7, 0.375), position=(0.6, -0.1, -0.375)),
    pedestal=dict(half_extents=(0.2, 0.2, 0.37), position=(0.0, 0.0, -0.38)),
    floor_z=-0.75,
    cycle_goals=((0.5, -0.4, 0.2), (0.5, 0.2, 0.2)),
    cycle_orientation=(0.0, 1.0, 0.0, 0.0),  # tool down: half a turn about y
    cycle_start=CYCLE_START,
    # goals 5-60 cm above the table, 0.3-0.75 m from the base axis on the table's side, every
    # joint above the table, the wrist 0.5 rad from its singularity (q5 = 0: convergence crawls)
    reach=ReachRegion(start=CYCLE_START, joint_fraction=(0.5, 0.6, 0.6, 0.5, 0.7, 0.5),
                      height=(0.05, 0.6), radius=(0.3, 0.75), x_min=0.1, clearance=0.05,
                      wrist_joint=4, wrist_margin=0.5),
    script_params={
        "static": {"position": (1.2, -0.1)},
        "walk_in_and_leave": {"start": (1.2, -3.5), "work_position": (1.2, -0.1), "cell_radius": 2.0},
        "varied_walk_in": {"start_bearing_range": (-1.52, -0.96), "start_radius": 3.7, "work_x_range": (1.1, 1.3),
                           "work_y_range": (-0.3, 0.1), "cell_radius": 2.0},
        "reach_into_workspace": {"position": (1.05, -0.1), "target": (0.5, -0.1, 0.2), "floor_z": -0.75},
        "random_walk": {"x_range": (1.1, 1.9), "y_range": (-1.3, 1.1), "keep_out_radius": 1.0},
    },
    camera=dict(target=(0.5, -0.3, -0.1), distance=3.0, yaw=-50.0, pitch=-30.0),
)

SPEC = RobotSpec(
    name="irb140",
    urdf="irb140.urdf",
    ee_frame="tool0",
    control_mode="acceleration",
    physics_dt=0.004,
    substeps=1,
    home=CYCLE_START,
    eps=0.5,
    action_scale=(ACCELERATION_SCALE,) * 6,
    controller=dict(gamma=200.0, k_d=40.0, k_p=0.5, k_o=1.0, zeta=0.1, alpha=FieldGain(0.5), beta=FieldGain(0.5),
                    influence_distance=0.4, repulsion_gain=100.0, min_eps=0.1,
                    max_gains=dict(alpha=50.0, beta=500.0, alpha_per_field=2.0, beta_per_field=50.0, repulsion_gain=400.0)),
    sensor_link="link6",
    human_cell=HUMAN_CELL,
    reach=1.0,  # the observation space since v0 (the model's bound, RobotModel.reach, is 1.18 m)
)

"""The Franka Emika Panda, torque-controlled, in the human cell.

The action is the joint torque (the effort limits scale it); the controllers add the gravity
compensation g(q) of eq 9 themselves, so random and RL agents command raw torques (unlike the
real robot's FCI, which compensates gravity).

Model: ``assets/franka_panda.urdf``, whose header gives every number and its source, checked
against Franka's published specification (REFERENCE.md; FCI documentation, "Limits for
Panda", frankaemika.github.io/docs/control_parameters.html):

- joint limits (rad): min (-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973),
  max (2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973) (pybullet_data's panda.urdf has
  the wider hardware ranges of an early FCI table);
- speed limits 2.175 rad/s (joints 1-4) and 2.61 (5-7); torque limits 87 N m (1-4), 12 (5-7);
- kinematics: Craig's modified DH (a, d, alpha of the FCI table), flange 0.107 m beyond joint 7,
  the Franka Hand's TCP 0.1034 m beyond it (franka_description's hand);
- inertias: franka_description 1.0.1's inertials (Franka's own; link 4's tensor made physically
  valid), the hand lumped into one body: 16.9 kg with the base (Franka: about 18 kg), 14.5 kg
  moving; pybullet_data's inertias are placeholders (0.1 kg m^2 on every diagonal).
Wire model: the column, the upper arm, the elbow offset, the forearm, the wrist offset and
flange-to-fingertips, ending at the Franka Hand's tool centre point ``panda_hand_tcp``.

Control period 1 ms, the Panda's own torque-control rate (FCI): the torque is held over the
period, so the damping K_D is stable only while dt max eig(B(q)^-1 K_D) < 2, and with the hand
on the light wrist (B_77 = 0.002 kg m^2) no K_D that damps the heavy joints is stable at the
other robots' 4 ms. K_D is diagonal, dt max eig(B^-1 K_D) <= 1.06 over the joint limits; the
orientation stiffness (k_o) and the safety gains (alpha, beta: 0.05 x field, section 6's 0.5
would ask for tens of N m on wrist joints limited to 12) are small for the same wrist. These
gains are dfgym's (the paper has no Panda); the measurements are in docs/measurements.md.

The cell is the IRB-140's (the same table, pedestal height and human), with the cycle's
tool-down goals where the Panda reaches them from its ready pose.
"""

from dfgym.gains import FieldGain
from dfgym.robots.irb140 import HUMAN_CELL as IRB140_CELL
from dfgym.robots.spec import HumanCellLayout, ReachRegion, RobotSpec

HOME = (0.0, -0.7854, 0.0, -2.3562, 0.0, 1.5708, 0.7854)
"""Franka's ready pose: the tool centre point at (0.307, 0, 0.487) m, pointing down."""
CYCLE_START = (-0.0419, 0.1597, 0.4253, -2.2409, -0.0956, 2.3843, 1.2336)
"""The tool centre point at the second cycle goal, pointing down (by Pinocchio IK from HOME)."""

HUMAN_CELL = HumanCellLayout(
    table=IRB140_CELL.table,
    pedestal=IRB140_CELL.pedestal,
    floor_z=IRB140_CELL.floor_z,
    cycle_goals=IRB140_CELL.cycle_goals,
    cycle_orientation=(1.0, 0.0, 0.0, 0.0),  # tool down: half a turn about x (the ready pose's)
    cycle_start=CYCLE_START,
    reach=ReachRegion(start=HOME, centre=HOME, joint_fraction=(0.5, 0.4, 0.5, 0.4, 0.5, 0.4, 0.5),
                      height=(0.05, 0.5), radius=(0.3, 0.7), x_min=0.1, clearance=0.05,
                      wrist_joint=5, wrist_margin=0.5),
    script_params=IRB140_CELL.script_params,
    camera=IRB140_CELL.camera,
)

SPEC = RobotSpec(
    name="franka_panda",
    urdf="franka_panda.urdf",
    ee_frame="panda_hand_tcp",
    control_mode="torque",
    physics_dt=0.001,
    substeps=1,
    home=HOME,
    eps=2.0,  # docs/measurements.md: the only eps of 0.5, 1, 2 at which the held torque law stays passive
    controller=dict(gamma=100.0, k_d=(5.0, 5.0, 5.0, 5.0, 0.5, 0.5, 0.125), k_p=0.5, k_o=0.02, zeta=0.1,
                    alpha=FieldGain(0.05), beta=FieldGain(0.05), influence_distance=0.5, repulsion_gain=1000.0,
                    min_eps=2.0,
                    max_gains=dict(alpha=0.5, beta=50.0, alpha_per_field=0.05, beta_per_field=5.0, repulsion_gain=3000.0)),
    human_cell=HUMAN_CELL,
)

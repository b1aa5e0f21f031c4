"""The planar 2-DOF arm of section 4 (eq 16): two 1 m links, torque-controlled.

Control period 4 ms (two 2 ms physics steps); the action is the joint torque normalised by
the URDF's effort limits (50 N m). Controller defaults: section 4.
"""

from dfgym.planar_scenarios import DEFAULT_EPS, FIRAS_SDF_THRESHOLD
from dfgym.robots.spec import RobotSpec

SPEC = RobotSpec(
    name="planar2dof",
    urdf="planar_2dof.urdf",
    ee_frame="tool",
    control_mode="torque",
    physics_dt=0.002,
    substeps=2,
    home=(0.0, 0.0),
    eps=DEFAULT_EPS,
    controller=dict(gamma=10.0, k_d=10.0, k_p=1.0, k_o=1.0, zeta=1.0, alpha=5.0, beta=5.0, sdf_threshold=FIRAS_SDF_THRESHOLD,
                    repulsion_gain=1.0, min_eps=1e-3,
                    max_gains=dict(alpha=100.0, beta=50.0, alpha_per_field=5.0, beta_per_field=50.0, repulsion_gain=1000.0)),
)

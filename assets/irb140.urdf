<?xml version="1.0"?>
<!--
  ABB IRB-140 (6 kg payload), the robot of the paper's sections 5-6, built from the public
  numbers collected in REFERENCE.md.

  Kinematics: joint origins parent -> child (m), all rpy 0:
    joint_1 (0, 0, 0), joint_2 (0.070, 0, 0.352), joint_3 (0, -0.065, 0.360),
    joint_4 (0.239, 0.065, 0), joint_5 (0.141, 0, 0), joint_6 (0.065, 0, 0);
  axes z, y, y, x, y, x. Zero pose: upper arm vertical, forearm horizontal along +x; wrist
  centre (joint_5 origin) at (0.450, 0, 0.712), flange (joint_6 origin, frame tool0) at
  (0.515, 0, 0.712). base_link is meant to be fixed to the world.

  Position limits and speeds: ABB product specification (REFERENCE.md).

  Effort limits (N m), our estimate; ABB does not publish joint torques. The static gravity
  torque of this model with the arm stretched horizontally (q2 = pi/2, q3 = -pi/2) and the
  6 kg payload at the flange is 171 N m on joint_2 and 47 N m on joint_3; the payload alone
  needs 4 N m on joint_5 (10 N m if its centre is 0.1 m beyond the flange). The limits leave
  at least a factor two for acceleration: 250, 350, 150, 30, 30, 20.

  Masses: one community model (REFERENCE.md), total 98 kg. Inertias: each link is one solid
  primitive of that mass, named in the comment above the link, which is also its visual
  shape. Diagonal inertia about the primitive's centre, link axes:
    cylinder (radius r, length h): m r^2 / 2 about its axis, m (3 r^2 + h^2) / 12 across;
    box (sx, sy, sz): ixx = m (sy^2 + sz^2) / 12, and so on.
  Load with URDF_USE_INERTIA_FROM_FILE in PyBullet (otherwise it recomputes the inertias
  from the collision shapes).

  Collision shapes: one capsule per segment of the wire model (the danger field's segments:
  joint_1 -> joint_2 -> joint_3 -> joint_4 -> joint_5 -> tool0), its axis exactly on the
  segment, radii 0.12, 0.06, 0.08, 0.045, 0.035 m, so that the robot's surface is the wire
  model widened by those radii and its distance to a capsule has a closed form
  (dfgym.distances). The wrist capsule (joint_5 -> flange) is on link6, the wrist sensor's
  side: it lies on joint_6's axis, so its place does not depend on q6. base_link and link5
  have none (link1's capsule covers the base, link6's the wrist).
-->
<robot name="abb_irb140">
  <!-- base_link: 26.36 kg; pedestal: solid cylinder r 0.15 m, length 0.15 m, axis z, centred at (0 0 0.075) in the link frame. -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <mass value="26.36"/>
      <inertia ixx="0.1977" ixy="0" ixz="0" iyy="0.1977" iyz="0" izz="0.29655"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.15" length="0.15"/></geometry>
    </visual>
  </link>

  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" velocity="3.4907" effort="250"/>
  </joint>

  <!-- link1: 34.56 kg; rotating column: solid cylinder r 0.12 m, length 0.25 m, axis z, centred at (0 0 0.275) in the link frame. -->
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.275" rpy="0 0 0"/>
      <mass value="34.56"/>
      <inertia ixx="0.304416" ixy="0" ixz="0" iyy="0.304416" iyz="0" izz="0.248832"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.275" rpy="0 0 0"/>
      <geometry><cylinder radius="0.12" length="0.25"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.035 0 0.176" rpy="0 0.19630266411014352 0"/>
      <geometry><capsule radius="0.12" length="0.35889274163738666"/></geometry>
    </collision>
  </link>

  <joint name="joint_2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.070 0 0.352" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5708" upper="1.9199" velocity="3.4907" effort="350"/>
  </joint>

  <!-- link2: 15.99 kg; upper arm: solid box 0.10 x 0.08 x 0.46 m, centred at (0 -0.065 0.18) in the link frame. -->
  <link name="link2">
    <inertial>
      <origin xyz="0 -0.065 0.18" rpy="0 0 0"/>
      <mass value="15.99"/>
      <inertia ixx="0.290485" ixy="0" ixz="0" iyy="0.295282" iyz="0" izz="0.021853"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.065 0.18" rpy="0 0 0"/>
      <geometry><box size="0.1 0.08 0.46"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 -0.0325 0.18" rpy="0.17863100651394934 0 0"/>
      <geometry><capsule radius="0.06" length="0.3658209944768069"/></geometry>
    </collision>
  </link>

  <joint name="joint_3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 -0.065 0.360" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-4.0143" upper="0.8727" velocity="4.5379" effort="150"/>
  </joint>

  <!-- link3: 16.98 kg; elbow housing with the wrist motors behind it: solid box 0.30 x 0.14 x 0.16 m, centred at (0.05 0.065 0) in the link frame. -->
  <link name="link3">
    <inertial>
      <origin xyz="0.05 0.065 0" rpy="0 0 0"/>
      <mass value="16.98"/>
      <inertia ixx="0.063958" ixy="0" ixz="0" iyy="0.163574" iyz="0" izz="0.155084"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0.065 0" rpy="0 0 0"/>
      <geometry><box size="0.3 0.14 0.16"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.1195 0.0325 0" rpy="0 1.5707963267948966 0.2655438339718812"/>
      <geometry><capsule radius="0.08" length="0.24768124676688785"/></geometry>
    </collision>
  </link>

  <joint name="joint_4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.239 0.065 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.4907" upper="3.4907" velocity="6.2832" effort="30"/>
  </joint>

  <!-- link4: 3.74 kg; forearm tube: solid cylinder r 0.045 m, length 0.14 m, axis x, centred at (0.07 0 0) in the link frame. -->
  <link name="link4">
    <inertial>
      <origin xyz="0.07 0 0" rpy="0 0 0"/>
      <mass value="3.74"/>
      <inertia ixx="0.00378675" ixy="0" ixz="0" iyy="0.00800204166667" iyz="0" izz="0.00800204166667"/>
    </inertial>
    <visual>
      <origin xyz="0.07 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.045" length="0.14"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.0705 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.045" length="0.141"/></geometry>
    </collision>
  </link>

  <joint name="joint_5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0.141 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0071" upper="2.0071" velocity="6.2832" effort="30"/>
  </joint>

  <!-- link5: 0.3 kg; wrist: solid cylinder r 0.035 m, length 0.055 m, axis x, centred at (0.0275 0 0) in the link frame. -->
  <link name="link5">
    <inertial>
      <origin xyz="0.0275 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00018375" ixy="0" ixz="0" iyy="0.0001675" iyz="0" izz="0.0001675"/>
    </inertial>
    <visual>
      <origin xyz="0.0275 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.035" length="0.055"/></geometry>
    </visual>
  </link>

  <joint name="joint_6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0.065 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.9813" upper="6.9813" velocity="7.854" effort="20"/>
  </joint>

  <!-- link6: 0.055 kg; flange disc: solid cylinder r 0.03 m, length 0.01 m, axis x, its face at the link origin, centred at (-0.005 0 0) in the link frame. -->
  <link name="link6">
    <inertial>
      <origin xyz="-0.005 0 0" rpy="0 0 0"/>
      <mass value="0.055"/>
      <inertia ixx="2.475e-05" ixy="0" ixz="0" iyy="1.28333333333e-05" iyz="0" izz="1.28333333333e-05"/>
    </inertial>
    <visual>
      <origin xyz="-0.005 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.01"/></geometry>
    </visual>
    <collision>
      <origin xyz="-0.0325 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.035" length="0.065"/></geometry>
    </collision>
  </link>

  <!-- Flange frame (ROS-Industrial convention): at the joint_6 origin, z out of the flange
       along link6's x axis, x pointing down (world -z) at the zero pose. Massless, with an
       explicit zero inertial block (without one PyBullet gives a link 1 kg). -->
  <joint name="joint_6-tool0" type="fixed">
    <parent link="link6"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>

  <link name="tool0">
    <inertial>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
</robot>

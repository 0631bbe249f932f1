<?xml version="1.0"?>
<!--
  LSMS-L35, the project's reference geometry (docs/model.md explains every number).
  Frames follow the paper's Eq. (1): base = {G} (north-east-down), kingpost = {0}, arm = {1},
  forearm = {2}. Every named point A-K is a link point_X fixed to the link that carries it; the
  shoulder and elbow joints hang from point_C and point_G so that C and G are written once.
  Point links of pulleys and spreaders have their x axis along the strut, from its root outward.
-->
<robot name="lsms_l35" version="1.0">
  <material name="structure"><color rgba="0.75 0.75 0.78 1"/></material>
  <material name="strut"><color rgba="0.35 0.35 0.40 1"/></material>
  <material name="pulley"><color rgba="0.95 0.65 0.15 1"/></material>
  <material name="spool"><color rgba="0.20 0.45 0.85 1"/></material>

  <link name="base">
    <visual>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><box size="0.40 0.40 0.02"/></geometry>
      <material name="strut"/>
    </visual>
  </link>

  <link name="kingpost">
    <inertial>
      <origin xyz="-0.05 0 -0.60" rpy="0 0 0"/>
      <mass value="12.0"/>
      <inertia ixx="1.45" ixy="0" ixz="0" iyy="1.45" iyz="0" izz="0.05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.615" rpy="0 0 0"/>
      <geometry><box size="0.07 0.07 1.23"/></geometry>
      <material name="structure"/>
    </visual>
    <visual>
      <origin xyz="-0.10 0 -0.225" rpy="0 0 0"/>
      <geometry><box size="0.20 0.05 0.05"/></geometry>
      <material name="structure"/>
    </visual>
  </link>

  <link name="arm">
    <inertial>
      <origin xyz="0.60 0 0" rpy="0 0 0"/>
      <mass value="6.0"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="2.10" iyz="0" izz="2.10"/>
    </inertial>
    <visual>
      <origin xyz="0.575 0 0" rpy="0 0 0"/>
      <geometry><box size="2.05 0.05 0.05"/></geometry>
      <material name="structure"/>
    </visual>
  </link>

  <link name="forearm">
    <inertial>
      <origin xyz="0.70 0 0" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="1.03" iyz="0" izz="1.03"/>
    </inertial>
    <visual>
      <origin xyz="0.62 0 0" rpy="0 0 0"/>
      <geometry><box size="1.76 0.04 0.04"/></geometry>
      <material name="structure"/>
    </visual>
  </link>

  <!-- Points on the kingpost, in {0}. A and B: where the cables leave spools A and B. -->
  <link name="point_A">
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.025" length="0.04"/></geometry>
      <material name="spool"/>
    </visual>
  </link>
  <link name="point_B">
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.025" length="0.04"/></geometry>
      <material name="spool"/>
    </visual>
  </link>
  <link name="point_C"/>

  <!-- Points on the arm, in {1}. -->
  <link name="point_D">
    <visual>
      <origin xyz="-0.18954 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.008" length="0.37909"/></geometry>
      <material name="strut"/>
    </visual>
    <visual>
      <geometry><cylinder radius="0.02" length="0.015"/></geometry>
      <material name="pulley"/>
    </visual>
    <collision>
      <geometry><cylinder radius="0.02" length="0.015"/></geometry>
    </collision>
  </link>
  <link name="point_E"/>
  <link name="point_F">
    <visual>
      <origin xyz="-0.15207 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.008" length="0.30414"/></geometry>
      <material name="strut"/>
    </visual>
    <visual>
      <geometry><cylinder radius="0.02" length="0.015"/></geometry>
      <material name="pulley"/>
    </visual>
    <collision>
      <geometry><cylinder radius="0.02" length="0.015"/></geometry>
    </collision>
  </link>
  <link name="point_G"/>

  <!-- Points on the forearm, in {2}. -->
  <link name="point_H">
    <visual>
      <origin xyz="-0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.008" length="0.30"/></geometry>
      <material name="strut"/>
    </visual>
    <visual>
      <geometry><cylinder radius="0.02" length="0.015"/></geometry>
      <material name="pulley"/>
    </visual>
    <collision>
      <geometry><cylinder radius="0.02" length="0.015"/></geometry>
    </collision>
  </link>
  <link name="point_I">
    <visual>
      <origin xyz="-0.16 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.008" length="0.32"/></geometry>
      <material name="strut"/>
    </visual>
    <visual>
      <geometry><cylinder radius="0.02" length="0.015"/></geometry>
      <material name="pulley"/>
    </visual>
    <collision>
      <geometry><cylinder radius="0.02" length="0.015"/></geometry>
    </collision>
  </link>
  <link name="point_J"/>
  <link name="point_K">
    <visual>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="spool"/>
    </visual>
  </link>

  <joint name="waist" type="revolute">
    <parent link="base"/>
    <child link="kingpost"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="200" velocity="0.6"/>
  </joint>
  <joint name="fix_A" type="fixed">
    <parent link="kingpost"/><child link="point_A"/>
    <origin xyz="-0.200000 0 -0.200000" rpy="0 0 0"/>
  </joint>
  <joint name="fix_B" type="fixed">
    <parent link="kingpost"/><child link="point_B"/>
    <origin xyz="-0.120000 0 -0.250000" rpy="0 0 0"/>
  </joint>
  <joint name="fix_C" type="fixed">
    <parent link="kingpost"/><child link="point_C"/>
    <origin xyz="0 0 -1.200000" rpy="0 0 0"/>
  </joint>
  <!-- {1} = R_1^0 of Eq. (1): about x by -90 degrees, then about z by theta1. -->
  <joint name="shoulder" type="revolute">
    <parent link="point_C"/>
    <child link="arm"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.6981317007977318" upper="0.6981317007977318" effort="2000" velocity="0.12"/>
  </joint>
  <joint name="fix_D" type="fixed">
    <parent link="arm"/><child link="point_D"/>
    <origin xyz="-0.237086 -0.295802 0" rpy="0 0 -2.2464526688238973"/>
  </joint>
  <joint name="fix_E" type="fixed">
    <parent link="arm"/><child link="point_E"/>
    <origin xyz="-0.450000 0.000000 0" rpy="0 0 0"/>
  </joint>
  <joint name="fix_F" type="fixed">
    <parent link="arm"/><child link="point_F"/>
    <origin xyz="0.050000 0.300000 0" rpy="0 0 1.4056476493802699"/>
  </joint>
  <joint name="fix_G" type="fixed">
    <parent link="arm"/><child link="point_G"/>
    <origin xyz="1.600000 0.000000 0" rpy="0 0 0"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="point_G"/>
    <child link="forearm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="1000" velocity="0.12"/>
  </joint>
  <joint name="fix_H" type="fixed">
    <parent link="forearm"/><child link="point_H"/>
    <origin xyz="-0.254325 0.159118 0" rpy="0 0 2.582527291830794"/>
  </joint>
  <joint name="fix_I" type="fixed">
    <parent link="forearm"/><child link="point_I"/>
    <origin xyz="0.023262 0.319153 0" rpy="0 0 1.4980383143789275"/>
  </joint>
  <joint name="fix_J" type="fixed">
    <parent link="forearm"/><child link="point_J"/>
    <origin xyz="0.280000 0.100000 0" rpy="0 0 0"/>
  </joint>
  <joint name="fix_K" type="fixed">
    <parent link="forearm"/><child link="point_K"/>
    <origin xyz="1.500000 -0.050000 0" rpy="0 0 0"/>
  </joint>

  <!--
    LSMS extension (ignored by URDF parsers that do not know it, read by the project):
    actuation of Eq. (13) and (18), cable routing, and cable properties.
    gear_ratio: output rad per motor rad. ea: axial rigidity E*A (N). damping: axial damping
    coefficient per unit strain rate (N s). mass_per_length: kg/m. Motor limits in rad/s, rad/s^2.
    joint_limit: the joints' acceleration limits (rad/s^2) for trajectories; URDF 1.0 has no
    <limit acceleration> (URDF 1.2's is still read from files that declare version="1.2").
    encoder: each joint's angle sensor as the controller receives it: noise (rad, 1 sigma),
    quantum (rad; 2 pi / 65536 for a 16-bit absolute encoder), rate (Hz), latency (s).
    motor_encoder: each motor's shaft encoder (motor waist, A or B), the same attributes in rad of
    the motor shaft (2 pi / 8192 for 8192 counts a turn); the motor speed readings are the
    differences of its samples over their period. load_cell: each cable's tension sensor at its
    spool, the same attributes in N.
    rated_load: the most the crane may lift (kg, in the gravity it is rated for; lunar by default).
    end_effector: the point inverse kinematics and missions place: point="K" (the forearm's tip; a
    picked payload hangs on a 0.02 m sling below it), or point="hook" below_k="d" (a hook on a
    sling d m below K, hanging plumb).
  -->
  <lsms model="LSMS-L35">
    <joint_limit joint="waist" acceleration="0.5"/>
    <joint_limit joint="shoulder" acceleration="0.3"/>
    <joint_limit joint="elbow" acceleration="0.3"/>
    <encoder joint="waist" noise="8.726646259971648e-5" quantum="9.587379924285257e-5" rate="400" latency="0"/>
    <encoder joint="shoulder" noise="8.726646259971648e-5" quantum="9.587379924285257e-5" rate="400" latency="0"/>
    <encoder joint="elbow" noise="8.726646259971648e-5" quantum="9.587379924285257e-5" rate="400" latency="0"/>
    <motor_encoder motor="waist" noise="0" quantum="4.7936899621426287e-5" rate="400" latency="0"/>
    <motor_encoder motor="A" noise="0" quantum="7.669903939428206e-4" rate="400" latency="0"/>
    <motor_encoder motor="B" noise="0" quantum="7.669903939428206e-4" rate="400" latency="0"/>
    <load_cell cable="A" noise="0" quantum="0" rate="400" latency="0"/>
    <load_cell cable="B" noise="0" quantum="0" rate="400" latency="0"/>
    <rated_load kg="35"/>
    <end_effector point="K"/>
    <waist joint="waist" gear_ratio="0.02" motor_max_speed="30.0" motor_max_accel="300.0"/>
    <cable name="A" spool="point_A" spool_radius="0.025" gear_ratio="0.01"
           ea="2.0e6" damping="3.0e4" mass_per_length="0.03"
           motor_max_speed="300.0" motor_max_accel="3000.0">
      <pulley link="point_D" contact="optional"/>
      <attach link="point_E"/>
    </cable>
    <cable name="B" spool="point_B" spool_radius="0.025" gear_ratio="0.01"
           ea="2.0e6" damping="3.0e4" mass_per_length="0.03"
           motor_max_speed="300.0" motor_max_accel="3000.0">
      <pulley link="point_F" contact="always"/>
      <pulley link="point_H" contact="optional"/>
      <pulley link="point_I" contact="optional"/>
      <attach link="point_J"/>
    </cable>
  </lsms>
</robot>

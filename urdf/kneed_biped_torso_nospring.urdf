<?xml version="1.0"?>
<!--
  biped_slip kneed biped with a torso, variant "torso_nospring": the paper's legs (Dadashzadeh & Mahjoob,
  Table I), a torso on the hip and a smaller hip mass, total mass 80 kg as the paper's robot:
    torso 40 kg, its CoM 0.25 m above the hip H along the torso, inertia 1.2 kg m^2 about its CoM;
    hip point mass 10 kg at H; thighs 8 kg, shanks 7 kg as the paper's.
  The tree is rooted at the stance foot A; every link frame has z out of the sagittal plane.
  URDF joint angles against the paper coordinates (q5 = theta_T, the torso pitch, absolute, from
  the upward vertical, counter-clockwise positive: theta_T > 0 leans the torso back):
    stance_ankle = q1 + q2 (absolute stance-shank angle from the upward vertical)
    stance_knee  = -q2     (thigh relative to shank)
    stance_hip   = q5 - q1 (torso relative to the stance thigh)
    swing_hip    = q3 - q5 (swing thigh relative to the torso)
    swing_knee   = q4
  Four motors: the two hips (each thigh against the torso) and the two knees, ATRIAS gear 50:1.
  biped_slip reads the <spring> elements (an extension: URDF parsers ignore unknown tags).
  Joint <limit effort="1000" velocity="1000"> are placeholders the URDF format requires, not the
  motors' limits (the SRDF's <motor_limits urdf_limits="placeholders"> says so to biped_slip).
  Spring torque on the joint = -stiffness (angle - free_angle), angles in URDF joint coordinates.
-->
<robot name="kneed_biped_torso_nospring">
  <material name="shank"><color rgba="0.20 0.45 0.75 1"/></material>
  <material name="thigh"><color rgba="0.85 0.45 0.15 1"/></material>
  <material name="hip"><color rgba="0.25 0.25 0.25 1"/></material>
  <material name="torso"><color rgba="0.35 0.60 0.35 1"/></material>
  <material name="swing"><color rgba="0.55 0.55 0.60 1"/></material>
  <link name="stance_foot"/>
  <joint name="stance_ankle" type="revolute">
    <parent link="stance_foot"/>
    <child link="stance_shank"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="0" velocity="1000"/>
  </joint>
  <link name="stance_shank">
    <!-- uniform rod: centre of mass at mid-length, izz = m l^2 / 12 about it -->
    <inertial>
      <origin xyz="0 0.25 0"/>
      <mass value="7.0"/>
      <inertia ixx="0.146" ixy="0" ixz="0" iyy="0" iyz="0" izz="0.146"/>
    </inertial>
    <visual>
      <origin xyz="0 0.25 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.03" length="0.5"/></geometry>
      <material name="shank"/>
    </visual>
    <visual>
      <origin xyz="0 0.5 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="shank"/>
    </visual>
  </link>
  <joint name="stance_knee" type="revolute">
    <parent link="stance_shank"/>
    <child link="stance_thigh"/>
    <origin xyz="0 0.5 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="1000"/>
  </joint>
  <link name="stance_thigh">
    <!-- uniform rod: centre of mass at mid-length, izz = m l^2 / 12 about it -->
    <inertial>
      <origin xyz="0 0.225 0"/>
      <mass value="8.0"/>
      <inertia ixx="0.135" ixy="0" ixz="0" iyy="0" iyz="0" izz="0.135"/>
    </inertial>
    <visual>
      <origin xyz="0 0.225 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.03" length="0.45"/></geometry>
      <material name="thigh"/>
    </visual>
    <visual>
      <origin xyz="0 0.45 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="thigh"/>
    </visual>
  </link>
  <joint name="stance_hip" type="revolute">
    <parent link="stance_thigh"/>
    <child link="torso"/>
    <origin xyz="0 0.45 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="1000"/>
  </joint>
  <link name="torso">
    <!-- the torso: CoM 0.25 m above the hip along the torso, izz about it -->
    <inertial>
      <origin xyz="0 0.25 0"/>
      <mass value="40.0"/>
      <inertia ixx="1.2" ixy="0" ixz="0" iyy="1.2" iyz="0" izz="1.2"/>
    </inertial>
    <visual>
      <origin xyz="0 0.25 0" rpy="1.5707963267948966 0 0"/>
      <geometry><box size="0.12 0.06 0.5"/></geometry>
      <material name="torso"/>
    </visual>
  </link>
  <joint name="torso_top_joint" type="fixed">
    <parent link="torso"/>
    <child link="torso_top"/>
    <origin xyz="0 0.5 0"/>
  </joint>
  <!-- a marker (no mass): the torso's top, for drawings -->
  <link name="torso_top"/>
  <joint name="hip_mass_joint" type="fixed">
    <parent link="stance_thigh"/>
    <child link="hip_mass"/>
    <origin xyz="0 0.45 0"/>
  </joint>
  <link name="hip_mass">
    <!-- point mass at H -->
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="10.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="hip"/>
    </visual>
  </link>
  <joint name="swing_hip" type="revolute">
    <parent link="torso"/>
    <child link="swing_thigh"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="1000"/>
  </joint>
  <link name="swing_thigh">
    <!-- uniform rod: centre of mass at mid-length, izz = m l^2 / 12 about it -->
    <inertial>
      <origin xyz="0 -0.225 0"/>
      <mass value="8.0"/>
      <inertia ixx="0.135" ixy="0" ixz="0" iyy="0" iyz="0" izz="0.135"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.225 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.03" length="0.45"/></geometry>
      <material name="swing"/>
    </visual>
    <visual>
      <origin xyz="0 -0.45 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="swing"/>
    </visual>
  </link>
  <joint name="swing_knee" type="revolute">
    <parent link="swing_thigh"/>
    <child link="swing_shank"/>
    <origin xyz="0 -0.45 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="1000"/>
  </joint>
  <link name="swing_shank">
    <!-- uniform rod: centre of mass at mid-length, izz = m l^2 / 12 about it -->
    <inertial>
      <origin xyz="0 -0.25 0"/>
      <mass value="7.0"/>
      <inertia ixx="0.146" ixy="0" ixz="0" iyy="0" iyz="0" izz="0.146"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.25 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.03" length="0.5"/></geometry>
      <material name="swing"/>
    </visual>
    <visual>
      <origin xyz="0 -0.5 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="swing"/>
    </visual>
  </link>
  <joint name="swing_ankle" type="fixed">
    <parent link="swing_shank"/>
    <child link="swing_foot"/>
    <origin xyz="0 -0.5 0"/>
  </joint>
  <link name="swing_foot"/>
  <transmission name="stance_hip_motor_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="stance_hip">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="stance_hip_motor">
      <mechanicalReduction>50</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="swing_hip_motor_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="swing_hip">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="swing_hip_motor">
      <mechanicalReduction>50</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="stance_knee_motor_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="stance_knee">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="stance_knee_motor">
      <mechanicalReduction>50</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="swing_knee_motor_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="swing_knee">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="swing_knee_motor">
      <mechanicalReduction>50</mechanicalReduction>
    </actuator>
  </transmission>
  <!-- springs: hips Kh = 0 Nm/rad each, thigh against torso, free where the thigh lies along the
       torso; knees K_st = 0, K_sw = 0 Nm/rad, free at q2 = q4 = -pi/4 (stance_knee's URDF angle is
       -q2, so its free angle is +pi/4), as the parallel variant's knees. -->
  <spring name="stance_hip_spring" joint="stance_hip" stiffness="0" free_angle="0"/>
  <spring name="swing_hip_spring" joint="swing_hip" stiffness="0" free_angle="0"/>
  <spring name="stance_knee_spring" joint="stance_knee" stiffness_stance="0" stiffness_swing="0" role="stance" free_angle="0.7853981633974483"/>
  <spring name="swing_knee_spring" joint="swing_knee" stiffness_stance="0" stiffness_swing="0" role="swing" free_angle="-0.7853981633974483"/>
  <!-- MuJoCo reads this element (other URDF parsers ignore it). MuJoCo refuses bodies without
       inertia about some axis (thin rods, the hip point mass, massless shafts): bound masses and
       principal inertias below by 1e-12. Only the inertia about z acts in the plane, so the planar
       dynamics change by at most 1e-12 kg m^2 (biped_slip.crosscheck). -->
  <mujoco>
    <compiler angle="radian" discardvisual="true" fusestatic="true" boundmass="1e-12" boundinertia="1e-12"/>
  </mujoco>
</robot>

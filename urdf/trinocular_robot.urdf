<?xml version="1.0"?>
<!-- A differential-drive base with a pan-tilt head carrying the active trinocular sensor: two cameras
     0.12 m apart and a stripe projector between them, 0.036 m from the left camera (off centre, so
     that the trinocular test has no exact ambiguities; see README). base_link lies on the floor.
     The simulator reads the head geometry from this file (robot_description). -->
<robot name="trinocular_robot">
  <material name="body"><color rgba="0.35 0.38 0.42 1"/></material>
  <material name="head"><color rgba="0.15 0.15 0.15 1"/></material>
  <material name="lens"><color rgba="0.1 0.3 0.8 1"/></material>
  <material name="laser"><color rgba="0.9 0.1 0.1 1"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.2"/>
      <geometry><cylinder radius="0.18" length="0.3"/></geometry>
      <material name="body"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.575"/>
      <geometry><cylinder radius="0.03" length="0.45"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.2"/>
      <geometry><cylinder radius="0.18" length="0.3"/></geometry>
    </collision>
  </link>

  <link name="pan_link">
    <visual>
      <origin xyz="0 0 0.03"/>
      <geometry><box size="0.06 0.06 0.06"/></geometry>
      <material name="head"/>
    </visual>
  </link>
  <joint name="pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="pan_link"/>
    <origin xyz="0 0 0.80" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.7" upper="2.7" velocity="1.5" effort="10"/>
  </joint>

  <link name="tilt_link">
    <visual>
      <origin xyz="0.04 0 0.04"/>
      <geometry><box size="0.05 0.18 0.04"/></geometry>
      <material name="head"/>
    </visual>
  </link>
  <joint name="tilt_joint" type="revolute">
    <parent link="pan_link"/>
    <child link="tilt_link"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.6" upper="0.6" velocity="1.0" effort="10"/>
  </joint>

  <link name="trinocular_link"/>
  <joint name="trinocular_joint" type="fixed">
    <parent link="tilt_link"/>
    <child link="trinocular_link"/>
    <origin xyz="0.07 0 0.04" rpy="0 0 0"/>
  </joint>

  <link name="left_camera_link">
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.012" length="0.02"/></geometry>
      <material name="lens"/>
    </visual>
  </link>
  <joint name="left_camera_joint" type="fixed">
    <parent link="trinocular_link"/>
    <child link="left_camera_link"/>
    <origin xyz="0 0.06 0" rpy="0 0 0"/>
  </joint>
  <link name="left_camera_optical_frame"/>
  <joint name="left_camera_optical_joint" type="fixed">
    <parent link="left_camera_link"/>
    <child link="left_camera_optical_frame"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>

  <link name="right_camera_link">
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.012" length="0.02"/></geometry>
      <material name="lens"/>
    </visual>
  </link>
  <joint name="right_camera_joint" type="fixed">
    <parent link="trinocular_link"/>
    <child link="right_camera_link"/>
    <origin xyz="0 -0.06 0" rpy="0 0 0"/>
  </joint>
  <link name="right_camera_optical_frame"/>
  <joint name="right_camera_optical_joint" type="fixed">
    <parent link="right_camera_link"/>
    <child link="right_camera_optical_frame"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>

  <link name="projector_link">
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.008" length="0.02"/></geometry>
      <material name="laser"/>
    </visual>
  </link>
  <joint name="projector_joint" type="fixed">
    <parent link="trinocular_link"/>
    <child link="projector_link"/>
    <origin xyz="0 0.024 0" rpy="0 0 0"/>
  </joint>
  <link name="projector_optical_frame"/>
  <joint name="projector_optical_joint" type="fixed">
    <parent link="projector_link"/>
    <child link="projector_optical_frame"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>
</robot>

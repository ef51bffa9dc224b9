<?xml version="1.0"?>
<!-- arm3.urdf.xacro written out by hand (with upper_length = 0.35): the expansion must equal it -->
<robot name="arm3">
  <link name="base"/>
  <link name="upper">
    <inertial>
      <origin xyz="0 0 0.175" rpy="0 0 0"/>
      <mass value="2.671924551878119"/>
      <inertia ixx="0.0278770794912617" ixy="0" ixz="0" iyy="0.0278770794912617" iyz="0" izz="0.0012023660483451535"/>
    </inertial>
  </link>
  <link name="fore">
    <inertial>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <mass value="1.3253594007331944"/>
      <inertia ixx="0.007110000951849949" ixy="0" ixz="0" iyy="0.007110000951849949" iyz="0" izz="0.0004141748127291233"/>
    </inertial>
  </link>
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="5e-5"/>
    </inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <origin xyz="0 0 0.1" rpy="1.5707963267948966 0 0"/>
    <parent link="base"/>
    <child link="upper"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="50" velocity="2"/>
  </joint>
  <joint name="elbow" type="revolute">
    <origin xyz="0 0 0.35" rpy="0 0 0"/>
    <parent link="upper"/>
    <child link="fore"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="50" velocity="2"/>
  </joint>
  <joint name="slide" type="prismatic">
    <origin xyz="0 0 0.25" rpy="0 -0.7853981633974483 0"/>
    <parent link="fore"/>
    <child link="tool"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.1" effort="10" velocity="1"/>
  </joint>
</robot>

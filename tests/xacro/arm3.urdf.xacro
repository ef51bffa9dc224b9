<?xml version="1.0"?>
<!-- A three-link arm written with xacro macros; arm3.urdf is the same arm written out by hand. -->
<robot name="arm3" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="upper_length" default="0.35"/>
  <xacro:property name="L1" value="$(arg upper_length)"/>
  <xacro:property name="L2" value="0.25"/>
  <xacro:property name="density" value="2700"/>
  <xacro:include filename="$(find arm3_description)/arm3_macros.xacro"/>

  <link name="base"/>
  <xacro:rod name="upper" length="${L1}" radius="0.03"/>
  <xacro:rod name="fore" length="${L2}" radius="0.025"/>
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="5e-5"/>
    </inertial>
  </link>
  <xacro:revolute name="shoulder" parent="base" child="upper" xyz="0 0 0.1" rpy="${pi/2} 0 0" axis="0 0 1"/>
  <xacro:revolute name="elbow" parent="upper" child="fore" xyz="0 0 ${L1}" rpy="0 0 0" axis="0 1 0"/>
  <joint name="slide" type="prismatic">
    <origin xyz="0 0 ${L2}" rpy="0 ${-pi/4} 0"/>
    <parent link="fore"/>
    <child link="tool"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.1" effort="10" velocity="1"/>
  </joint>
</robot>

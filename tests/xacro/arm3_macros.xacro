<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <!-- a solid cylinder of `length` along z, from its joint: m = ρ π r² L -->
  <xacro:macro name="rod" params="name length radius">
    <xacro:property name="m" value="${density * pi * radius**2 * length}"/>
    <link name="${name}">
      <inertial>
        <origin xyz="0 0 ${length/2}" rpy="0 0 0"/>
        <mass value="${m}"/>
        <inertia ixx="${m*(3*radius**2 + length**2)/12}" ixy="0" ixz="0"
                 iyy="${m*(3*radius**2 + length**2)/12}" iyz="0" izz="${m*radius**2/2}"/>
      </inertial>
    </link>
  </xacro:macro>
  <xacro:macro name="revolute" params="name parent child xyz rpy axis">
    <joint name="${name}" type="revolute">
      <origin xyz="${xyz}" rpy="${rpy}"/>
      <parent link="${parent}"/>
      <child link="${child}"/>
      <axis xyz="${axis}"/>
      <limit lower="-2.5" upper="2.5" effort="50" velocity="2"/>
    </joint>
  </xacro:macro>
</robot>

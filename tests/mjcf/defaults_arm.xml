<!-- Default classes (nested), childclass, class, include, several joints in one body,
     fullinertia, xyaxes, zaxis, axisangle. Angles in radians. -->
<mujoco model="defaults_arm">
  <compiler angle="radian"/>
  <include file="defaults_arm_classes.xml"/>
  <worldbody>
    <body name="base" pos="0 0 0.2" axisangle="0.1 0.2 0.9 0.37">
      <inertial pos="0 0 0" mass="5" diaginertia="0.1 0.1 0.1"/>
      <body name="link1" childclass="arm" pos="0 0 0.1">
        <joint name="j1"/>
        <inertial pos="0.01 -0.02 0.1" mass="2.345678901234" fullinertia="0.0213 0.0187 0.0093 0.00123 -0.000456 0.000789"/>
        <body name="link2" pos="0 0 0.2" xyaxes="0 0 1 0 1 0.2">
          <joint name="j2a" class="wrist"/>
          <joint name="j2b" axis="0 1 0" pos="0.02 0.01 0"/>
          <inertial pos="0.15 0 0.01" xyaxes="1 0.1 0 -0.1 1 0.3" mass="1.7654321" diaginertia="0.0045 0.0321 0.0301"/>
          <include file="defaults_arm_forearm.xml"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>

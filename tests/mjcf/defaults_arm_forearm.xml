<mujoco>
  <body name="forearm" pos="0.3 0 0" zaxis="0.1 -0.2 1">
    <joint name="j3" class="rail"/>
    <inertial pos="0 0 0.05" quat="0.9 0.1 0.2 -0.3" mass="0.9876543" diaginertia="0.0011 0.0014 0.0009"/>
    <body name="hand" pos="0 0 0.15" childclass="main">
      <joint name="j4"/>
      <inertial pos="0.02 0 0" mass="0.4321" diaginertia="0.0002 0.0003 0.00025"/>
    </body>
  </body>
</mujoco>

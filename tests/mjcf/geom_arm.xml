<!-- A four-joint arm whose bodies have no <inertial>: MuJoCo (and lagdyn) derive mass and
     inertia from the primitive geoms. Numbers at full precision; angles in radians. -->
<mujoco model="geom_arm">
  <compiler angle="radian" inertiagrouprange="0 2"/>
  <option gravity="0.3 -0.2 -9.80665"/>
  <worldbody>
    <geom type="plane" size="1 1 0.1"/>
    <body name="pedestal" pos="0.01 0.02 0.05">
      <geom type="cylinder" size="0.08 0.05"/>
      <body name="turret" pos="0 0 0.1">
        <joint name="yaw" type="hinge" axis="0 0 1" range="-2.9 2.9"/>
        <geom type="cylinder" size="0.061803398874989 0.0707106781186548" density="2712.5"/>
        <geom type="box" size="0.03 0.041 0.0225" pos="0.05 0 0.02" quat="0.9238795325112867 0 0.3826834323650898 0"/>
        <body name="upper" pos="0 0 0.12" quat="0.7071067811865476 0.7071067811865476 0 0">
          <joint name="shoulder" axis="0 0 1" range="-1.7 1.7"/>
          <geom type="capsule" fromto="0 0 0 0.31415926535 0.01 0.002" size="0.035"/>
          <geom type="sphere" size="0.045" pos="0.31415926535 0.01 0.002" mass="0.731"/>
          <geom type="box" size="0.2 0.2 0.2" group="3"/>
          <body name="upper_cover" pos="0.15 0.0 0.03" euler="0.1 0.2 0.3">
            <geom type="ellipsoid" size="0.06 0.025 0.012" density="950.25"/>
          </body>
          <body name="slider" pos="0.31415926535 0.01 0.002">
            <joint name="extend" type="slide" axis="1 0.1 0" range="-0.05 0.2"/>
            <geom type="cylinder" fromto="0 0 0 0.25 0 0" size="0.02" density="7850"/>
            <body name="wrist" pos="0.25 0 0">
              <joint name="roll" axis="1 0 0" pos="0.01 0 0"/>
              <geom type="box" size="0.015 0.0321 0.0111" fromto="0 0 0 0.05 0.01 0.03"/>
              <geom type="ellipsoid" size="0.02 0.03 0.01" pos="0.05 0 0" zaxis="0.2 0.3 0.9"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>

<!-- MuJoCo's default angle unit (degrees): euler with eulerseq="ZYX" (fixed axes), axisangle,
     joint range and ref in degrees; a frame; a slide joint with ref. -->
<mujoco model="degrees_arm">
  <compiler eulerseq="zXy"/>
  <worldbody>
    <body name="shoulder" pos="0 0 0.3" euler="10 20 30">
      <joint name="q1" axis="0 0 1" range="-170 170" ref="15"/>
      <inertial pos="0 0.01 0.05" euler="5 -7 12" mass="3.1415926535" diaginertia="0.031 0.027 0.012"/>
      <frame pos="0 0 0.1" euler="90 0 0">
        <body name="arm" pos="0.05 0 0" axisangle="1 1 0 -30">
          <joint name="q2" axis="0 0 1" range="-100 120"/>
          <inertial pos="0.2 0 0" mass="2.2360679775" diaginertia="0.004 0.045 0.046"/>
          <body name="rail" pos="0.4 0 0" euler="0 90 0">
            <joint name="q3" type="slide" axis="0 0 1" range="-0.1 0.25" ref="0.05"/>
            <inertial pos="0 0 0.1" mass="1.41421356237" diaginertia="0.012 0.012 0.001"/>
            <body name="tip" pos="0 0 0.2" euler="-45 30 60">
              <joint name="q4" axis="0.3 0.4 0.5" pos="0 0 0.03" range="-360 360"/>
              <inertial pos="0 0 0.04" mass="0.5772156649" diaginertia="0.0006 0.0005 0.0004"/>
            </body>
          </body>
        </body>
      </frame>
    </body>
  </worldbody>
</mujoco>

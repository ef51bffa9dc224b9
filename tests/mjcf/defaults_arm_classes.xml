<mujoco>
  <default>
    <joint type="hinge" axis="1 0 0" range="-3 3"/>
    <default class="arm">
      <joint axis="0 0 1" range="-2.5 2.5" damping="0.5" armature="0.01"/>
      <default class="wrist">
        <joint axis="0 1 0" range="-1.2 1.9"/>
      </default>
      <default class="rail">
        <joint type="slide" axis="0 0 1" range="-0.1 0.3"/>
      </default>
    </default>
  </default>
</mujoco>

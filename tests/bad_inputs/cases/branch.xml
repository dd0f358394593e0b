<mujoco><worldbody>
  <body name="a"><joint name="ja" type="hinge" axis="0 0 1" limited="true" range="-1 1"/><geom size="0.1"/>
    <body name="b" pos="1 0 0"><joint name="jb" type="hinge" axis="0 0 1" limited="true" range="-1 1"/><geom size="0.1"/><site name="tip"/></body>
    <body name="c" pos="0 1 0"><joint name="jc" type="hinge" axis="0 0 1" limited="true" range="-1 1"/><geom size="0.1"/></body>
  </body>
</worldbody></mujoco>

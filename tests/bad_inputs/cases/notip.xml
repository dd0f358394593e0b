<mujoco><worldbody><body name="a"><joint name="j1" limited="true" range="-1 1"/><geom size="0.1"/></body></worldbody></mujoco>

<mujoco><worldbody><body name="a"><joint name="js" type="slide" axis="1 0 0" limited="true" range="-1 1"/><geom size="0.1"/><site name="tip"/></body></worldbody></mujoco>

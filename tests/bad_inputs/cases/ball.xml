<mujoco><worldbody><body name="a"><joint name="ja" type="ball"/><geom size="0.1"/><site name="tip"/></body></worldbody></mujoco>

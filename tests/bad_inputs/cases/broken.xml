<mujoco><worldbody><body><geom type="nonsense"/></body></worldbody></mujoco>

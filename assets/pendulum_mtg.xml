<!-- MTG-driven pendulum (thesis Table 1, right column). The flexor and extensor are
     plain unit-gear motors whose control is the MTG torque (N m), computed by
     mtg_envs.actuation from the parameter table before every mj_step; their names
     (<joint>_flexor, <joint>_extensor) bind them to the table. The reserve motor
     tau_reserve in [-10, 10] N m is optional in the environments. -->
<mujoco model="pendulum_mtg">
  <include file="pendulum_body.xml"/>
  <actuator>
    <motor name="hinge_flexor" joint="hinge" gear="1" ctrllimited="false"/>
    <motor name="hinge_extensor" joint="hinge" gear="1" ctrllimited="false"/>
    <motor name="hinge_reserve" joint="hinge" gear="1" ctrlrange="-10 10"/>
  </actuator>
</mujoco>

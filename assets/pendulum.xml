<!-- Torque-driven pendulum (thesis Table 1, left column): one motor M_z in [-10, 10] N m. -->
<mujoco model="pendulum_torque">
  <include file="pendulum_body.xml"/>
  <actuator>
    <motor name="hinge_motor" joint="hinge" gear="1" ctrlrange="-10 10"/>
  </actuator>
</mujoco>

<!--
  Backpack frame carrying the two supernumerary limbs (SLs), mounted on H1's torso_link.
  Our own design (the thesis gives no drawing): an aluminium frame lumped to 1.0 kg,
  with one mount site per arm at shoulder height. The arm bases point outwards
  (base z axis along -y for the right arm, +y for the left), so with all joints at 0
  the arms stick out sideways; the named poses in husls_lib.constants bend them
  forward and down.
-->
<mujoco model="sl_backpack">
  <compiler angle="radian"/>
  <worldbody>
    <body name="backpack" pos="-0.13 0 0.30">
      <inertial pos="0 0 0" mass="1.0" diaginertia="0.012 0.010 0.006"/>
      <geom name="backpack" type="box" size="0.05 0.13 0.17" contype="0" conaffinity="0"
        group="2" rgba="0.2 0.35 0.6 1" mass="0"/>
      <site name="mount_right" pos="-0.02 -0.13 0.13" quat="0.70710678 0.70710678 0 0" size="0.01"/>
      <site name="mount_left" pos="-0.02 0.13 0.13" quat="0.70710678 -0.70710678 0 0" size="0.01"/>
    </body>
  </worldbody>
</mujoco>

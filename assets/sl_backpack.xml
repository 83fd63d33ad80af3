<!--
  Backpack frame carrying the supernumerary limbs (SLs), mounted on H1's torso_link.
  Our own design (the thesis gives no drawing): an aluminium frame lumped to 1.0 kg.
  The arms' mount sites are declared in husls_lib/backpack.py (the assembly adds one
  per arm): the thesis's two at shoulder height, arm bases pointing outwards (base z axis
  along -y for the right arm, +y for the left), so with all joints at 0 the arms stick
  out sideways; the named poses in husls_lib.constants bend them forward and down.
-->
<mujoco model="sl_backpack">
  <compiler angle="radian"/>
  <worldbody>
    <body name="backpack" pos="-0.13 0 0.30">
      <inertial pos="0 0 0" mass="1.0" diaginertia="0.012 0.010 0.006"/>
      <geom name="backpack" type="box" size="0.05 0.13 0.17" contype="0" conaffinity="0"
        group="2" rgba="0.2 0.35 0.6 1" mass="0"/>
    </body>
  </worldbody>
</mujoco>

<!-- A cylinder along the hinge axis (a knuckle); sites off the cylinder's mid-plane, so the
     wrapped path is a helix; the geom is on the moving link for t2. -->
<mujoco model="cylinder">
  <compiler angle="radian"/>
  <worldbody>
    <geom name="knuckle" type="cylinder" size="0.008 0.01" zaxis="0 1 0"/>
    <site name="a" pos="-0.01 0.004 0.03"/>
    <site name="a2" pos="0.009 -0.005 0.03"/>
    <body name="link" euler="0 0.2 0">
      <joint name="j" axis="0 1 0" range="-1.5 1.5"/>
      <geom name="pin" type="cylinder" size="0.006 0.008" pos="0 0 -0.035" zaxis="0.1 1 0"/>
      <site name="b" pos="-0.011 -0.006 -0.02"/>
      <site name="b2" pos="0.01 0.003 -0.022"/>
      <body name="tip" pos="0 0 -0.035">
        <joint name="k" axis="0 1 0.1" range="-0.5 1.6"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.02" size="0.004"/>
        <site name="c" pos="-0.009 0.002 -0.015"/>
      </body>
    </body>
  </worldbody>
  <tendon>
    <spatial name="t1"><site site="a"/><geom geom="knuckle"/><site site="b"/></spatial>
    <spatial name="t2"><site site="a2"/><geom geom="knuckle"/><site site="b2"/></spatial>
    <spatial name="t3"><site site="b"/><geom geom="pin"/><site site="c"/></spatial>
  </tendon>
</mujoco>

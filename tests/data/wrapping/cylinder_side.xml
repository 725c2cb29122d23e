<!-- Cylinders with side sites: t1's side site on the geom's body, t2's on another body at a
     fixed distance from the geom's centre (as in MuJoCo's arm26 elbow). -->
<mujoco model="cylinder_side">
  <compiler angle="radian"/>
  <worldbody>
    <geom name="knuckle" type="cylinder" size="0.008 0.01" zaxis="0 1 0"/>
    <site name="side" pos="0.02 0 0.003"/>
    <site name="a" pos="-0.004 0.003 0.03"/>
    <site name="a2" pos="0.003 -0.002 0.03"/>
    <body name="link">
      <joint name="j" axis="0 1 0" range="-1.5 1.5"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.02" size="0.004"/>
      <site name="b" pos="-0.003 -0.004 -0.03"/>
      <site name="b2" pos="0.004 0.002 -0.03"/>
      <site name="b3" pos="-0.004 0.002 -0.03"/>
      <site name="side2" pos="-0.012 0 -0.036"/>
      <body name="tip" pos="0 0 -0.036">
        <joint name="k" axis="0 1 0" range="-1.2 1.2"/>
        <geom name="pin" type="cylinder" size="0.005 0.006" zaxis="0 1 0"/>
        <site name="c" pos="-0.003 0.001 -0.02"/>
      </body>
    </body>
  </worldbody>
  <tendon>
    <spatial name="t1"><site site="a"/><geom geom="knuckle" sidesite="side"/><site site="b"/></spatial>
    <spatial name="t2"><site site="b3"/><geom geom="pin" sidesite="side2"/><site site="c"/></spatial>
    <spatial name="t3"><site site="a2"/><geom geom="knuckle" sidesite="side"/><site site="b2"/></spatial>
  </tendon>
</mujoco>

<!-- A sphere with side sites on either side: the path goes round the side site's side. -->
<mujoco model="sphere_side">
  <compiler angle="radian"/>
  <worldbody>
    <site name="a" pos="0.002 0.001 0.03"/>
    <body name="link">
      <joint name="j1" axis="0 1 0" range="-1.2 1.2"/>
      <joint name="j2" axis="1 0 0" range="-0.8 0.8"/>
      <geom name="ball" type="sphere" size="0.01"/>
      <site name="left" pos="-0.02 0 0"/>
      <site name="right" pos="0.018 0.004 0"/>
      <site name="b" pos="0.003 -0.002 -0.03"/>
    </body>
  </worldbody>
  <tendon>
    <spatial name="t1"><site site="a"/><geom geom="ball" sidesite="left"/><site site="b"/></spatial>
    <spatial name="t2"><site site="a"/><geom geom="ball" sidesite="right"/><site site="b"/></spatial>
  </tendon>
</mujoco>

<!-- One sphere at a two-axis joint; t1 and t2 pass on opposite sides, t3 starts on the link. -->
<mujoco model="sphere">
  <compiler angle="radian"/>
  <worldbody>
    <geom name="ball" type="sphere" size="0.01"/>
    <site name="a" pos="0.004 0.002 0.03"/>
    <site name="a2" pos="-0.006 -0.001 0.028"/>
    <body name="link">
      <joint name="j1" axis="0 1 0" range="-1.2 1.2"/>
      <joint name="j2" axis="1 0 0" range="-0.8 0.8"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.04" size="0.005"/>
      <site name="b" pos="0.012 -0.003 -0.03"/>
      <site name="b2" pos="-0.011 0.004 -0.032"/>
    </body>
  </worldbody>
  <tendon>
    <spatial name="t1"><site site="a"/><geom geom="ball"/><site site="b"/></spatial>
    <spatial name="t2"><site site="a2"/><geom geom="ball"/><site site="b2"/></spatial>
    <spatial name="t3"><site site="a"/><geom geom="ball"/><site site="b2"/></spatial>
  </tendon>
</mujoco>

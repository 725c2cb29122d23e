<!-- Several wraps in one tendon: a sphere, a cylinder with a side site, a cylinder without. -->
<mujoco model="multi">
  <compiler angle="radian"/>
  <worldbody>
    <geom name="ball" type="sphere" size="0.009"/>
    <site name="a" pos="0.003 0.002 0.03"/>
    <body name="l1">
      <joint name="j1" axis="0 1 0" range="-1 1.3"/>
      <joint name="j2" axis="1 0 0" range="-0.5 0.5"/>
      <site name="b" pos="0.008 0 -0.015"/>
      <site name="b2" pos="0.008 0.001 -0.03"/>
      <geom name="c1" type="cylinder" size="0.007 0.008" pos="0 0 -0.04" zaxis="0 1 0"/>
      <site name="c1side" pos="0.02 0 -0.04"/>
      <body name="l2" pos="0 0 -0.04">
        <joint name="j3" axis="0 1 0" range="-0.4 1.6"/>
        <site name="c" pos="0.007 -0.002 -0.01"/>
        <site name="c2" pos="0.006 0.001 -0.02"/>
        <geom name="c2g" type="cylinder" size="0.005 0.007" pos="0 0 -0.03" zaxis="0 1 0"/>
        <body name="l3" pos="0 0 -0.03">
          <joint name="j4" axis="0 1 0" range="-0.3 1.4"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.02" size="0.004"/>
          <site name="d" pos="0.005 0.001 -0.012"/>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <spatial name="long">
      <site site="a"/><geom geom="ball"/><site site="b"/><site site="b2"/>
      <geom geom="c1" sidesite="c1side"/><site site="c"/><site site="c2"/>
      <geom geom="c2g"/><site site="d"/>
    </spatial>
    <spatial name="short"><site site="b2"/><geom geom="c1"/><site site="c"/></spatial>
  </tendon>
</mujoco>

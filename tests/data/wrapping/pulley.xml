<!-- One tendon that splits at a pulley into two branches, each carrying half (divisor 2), one
     of them over a wrapping geom; a second with an unequal divisor. -->
<mujoco model="pulley">
  <compiler angle="radian"/>
  <worldbody>
    <site name="a" pos="0 0 0.05"/>
    <site name="m" pos="0 0 0.03"/>
    <geom name="knuckle" type="cylinder" size="0.007 0.01" zaxis="0 1 0"/>
    <body name="link">
      <joint name="j" axis="0 1 0" range="-1.4 1.4"/>
      <joint name="k" axis="1 0 0" range="-0.6 0.6"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.02" size="0.004"/>
      <site name="b" pos="-0.009 0.004 -0.03"/>
      <site name="c" pos="0.008 -0.005 -0.03"/>
    </body>
  </worldbody>
  <tendon>
    <spatial name="split">
      <site site="a"/><site site="m"/>
      <pulley divisor="2"/><site site="m"/><geom geom="knuckle"/><site site="b"/>
      <pulley divisor="2"/><site site="m"/><site site="c"/>
    </spatial>
    <spatial name="uneven">
      <site site="m"/><site site="c"/>
      <pulley divisor="3"/><site site="m"/><geom geom="knuckle"/><site site="b"/>
    </spatial>
  </tendon>
</mujoco>

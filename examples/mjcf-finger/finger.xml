<!-- A three-joint finger driven by five fixed tendons: each tendon's length is a constant
     combination of the joint angles (its moment arms in metres), so the coupling P is constant.
     Representative numbers, not measured data. -->
<mujoco model="mjcf-finger">
  <compiler angle="radian"/>
  <!-- the dynamics of the closed loop's MuJoCo plant (forcedist simulate with this model): each joint
       carries the reflected inertia of its drive train and a viscous friction -->
  <default><joint armature="5e-4" damping="0.05"/></default>
  <worldbody>
    <body name="proximal" pos="0 0 0">
      <joint name="mcp" type="hinge" axis="0 1 0" range="-0.3 1.5"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.045" size="0.008"/>
      <body name="middle" pos="0 0 -0.045">
        <joint name="pip" type="hinge" axis="0 1 0" range="0 1.8"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.028" size="0.007"/>
        <body name="distal" pos="0 0 -0.028">
          <joint name="dip" type="hinge" axis="0 1 0" range="0 1.2"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.02" size="0.006"/>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="fdp"><joint joint="mcp" coef="0.010"/><joint joint="pip" coef="0.007"/><joint joint="dip" coef="0.005"/></fixed>
    <fixed name="fds"><joint joint="mcp" coef="0.010"/><joint joint="pip" coef="0.007"/></fixed>
    <fixed name="interosseus"><joint joint="mcp" coef="0.010"/></fixed>
    <fixed name="extensor"><joint joint="mcp" coef="-0.008"/><joint joint="pip" coef="-0.011"/><joint joint="dip" coef="-0.005"/></fixed>
    <fixed name="mcp_extensor"><joint joint="mcp" coef="-0.008"/></fixed>
  </tendon>
</mujoco>

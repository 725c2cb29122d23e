<!-- The built-in awiwi-thumb as MJCF: a universal base (cmc_flex about y, then cmc_abd about x,
     in one body, so R = R_y(q1) R_x(q0)) driven by four straight spatial tendons from anchors
     b_i on the base to attachments a_i on the moving link (rho = 0.008 m at 45 + 90 i degrees,
     a_i at z = 0.02 m, b_i at z = -0.03 m), and a distal pair (mcp, ip) driven by fixed tendons
     over pulleys of radii 0.008 and 0.005 m. thumb.toml orders the joints as the built-in model.
     Representative numbers, not DLR data. -->
<mujoco model="mjcf-thumb">
  <compiler angle="radian"/>
  <!-- the dynamics of the closed loop's MuJoCo plant (forcedist simulate with this model): each joint
       carries the reflected inertia of its drive train and a viscous friction -->
  <default><joint armature="5e-4" damping="0.05"/></default>
  <worldbody>
    <site name="b1" pos="0.005656854249492381 0.0056568542494923801 -0.03"/>
    <site name="b2" pos="-0.0056568542494923801 0.005656854249492381 -0.03"/>
    <site name="b3" pos="-0.0056568542494923818 -0.0056568542494923801 -0.03"/>
    <site name="b4" pos="0.0056568542494923792 -0.0056568542494923818 -0.03"/>
    <body name="metacarpal">
      <joint name="cmc_flex" type="hinge" axis="0 1 0" range="-0.6 0.6"/>
      <joint name="cmc_abd" type="hinge" axis="1 0 0" range="-0.6 0.6"/>
      <geom type="capsule" fromto="0 0 0 0 0 0.04" size="0.009"/>
      <site name="a1" pos="0.005656854249492381 0.0056568542494923801 0.02"/>
      <site name="a2" pos="-0.0056568542494923801 0.005656854249492381 0.02"/>
      <site name="a3" pos="-0.0056568542494923818 -0.0056568542494923801 0.02"/>
      <site name="a4" pos="0.0056568542494923792 -0.0056568542494923818 0.02"/>
      <body name="proximal" pos="0 0 0.04">
        <joint name="mcp" type="hinge" axis="0 1 0" range="-0.2 1.2"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.03" size="0.008"/>
        <body name="distal" pos="0 0 0.03">
          <joint name="ip" type="hinge" axis="0 1 0" range="-0.2 1.4"/>
          <geom type="capsule" fromto="0 0 0 0 0 0.022" size="0.007"/>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <spatial name="t1"><site site="b1"/><site site="a1"/></spatial>
    <spatial name="t2"><site site="b2"/><site site="a2"/></spatial>
    <spatial name="t3"><site site="b3"/><site site="a3"/></spatial>
    <spatial name="t4"><site site="b4"/><site site="a4"/></spatial>
    <fixed name="t5"><joint joint="mcp" coef="0.008"/></fixed>
    <fixed name="t6"><joint joint="mcp" coef="-0.008"/></fixed>
    <fixed name="t7"><joint joint="mcp" coef="0.008"/><joint joint="ip" coef="0.005"/></fixed>
    <fixed name="t8"><joint joint="mcp" coef="-0.008"/><joint joint="ip" coef="-0.005"/></fixed>
  </tendon>
</mujoco>

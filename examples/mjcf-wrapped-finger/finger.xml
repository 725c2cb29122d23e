<!-- A three-joint finger whose tendons wrap at every joint: a sphere at the MCP (in the palm), a
     cylinder at the PIP and at the DIP (on the proximal and middle phalanx), each with a palmar
     and a dorsal side site so that flexors pass palmar and the extensor dorsal. The extensor
     splits at a pulley into a central band (to the middle phalanx) and a terminal band (to the
     distal phalanx), each carrying half of the tendon's excursion (divisor 2). Flexion is a
     positive rotation about y; the palmar side is -x. Representative numbers, not measured data. -->
<mujoco model="mjcf-wrapped-finger">
  <compiler angle="radian"/>
  <worldbody>
    <geom name="mcp_head" type="sphere" size="0.008"/>
    <site name="mcp_palmar" pos="-0.02 0 0"/>
    <site name="mcp_dorsal" pos="0.02 0 0"/>
    <site name="flexor_palm" pos="-0.009 0 0.03"/>
    <site name="extensor_palm" pos="0.009 0 0.03"/>
    <site name="interosseus_palm" pos="-0.004 0.009 0.025"/>
    <body name="proximal">
      <joint name="mcp" axis="0 1 0" range="-0.3 1.5"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.045" size="0.007"/>
      <geom name="pip_head" type="cylinder" size="0.006 0.008" pos="0 0 -0.045" zaxis="0 1 0"/>
      <site name="pip_palmar" pos="-0.015 0 -0.045"/>
      <site name="pip_dorsal" pos="0.015 0 -0.045"/>
      <site name="flexor_p1" pos="-0.009 0 -0.012"/>
      <site name="flexor_p2" pos="-0.008 0 -0.036"/>
      <site name="extensor_p1" pos="0.008 0 -0.012"/>
      <site name="extensor_p2" pos="0.007 0 -0.034"/>
      <site name="interosseus_p" pos="-0.004 0.007 -0.014"/>
      <body name="middle" pos="0 0 -0.045">
        <joint name="pip" axis="0 1 0" range="0 1.8"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.028" size="0.006"/>
        <geom name="dip_head" type="cylinder" size="0.005 0.007" pos="0 0 -0.028" zaxis="0 1 0"/>
        <site name="dip_palmar" pos="-0.012 0 -0.028"/>
        <site name="dip_dorsal" pos="0.012 0 -0.028"/>
        <site name="flexor_m1" pos="-0.008 0 -0.008"/>
        <site name="flexor_m2" pos="-0.007 0 -0.022"/>
        <site name="extensor_m1" pos="0.007 0.002 -0.008"/>
        <site name="extensor_m2" pos="0.006 0 -0.021"/>
        <body name="distal" pos="0 0 -0.028">
          <joint name="dip" axis="0 1 0" range="0 1.2"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.02" size="0.005"/>
          <site name="flexor_d" pos="-0.006 0 -0.008"/>
          <site name="extensor_d" pos="0.005 0 -0.007"/>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <spatial name="fdp">
      <site site="flexor_palm"/><geom geom="mcp_head" sidesite="mcp_palmar"/><site site="flexor_p1"/>
      <site site="flexor_p2"/><geom geom="pip_head" sidesite="pip_palmar"/><site site="flexor_m1"/>
      <site site="flexor_m2"/><geom geom="dip_head" sidesite="dip_palmar"/><site site="flexor_d"/>
    </spatial>
    <spatial name="fds">
      <site site="flexor_palm"/><geom geom="mcp_head" sidesite="mcp_palmar"/><site site="flexor_p1"/>
      <site site="flexor_p2"/><geom geom="pip_head" sidesite="pip_palmar"/><site site="flexor_m1"/>
    </spatial>
    <spatial name="interosseus">
      <site site="interosseus_palm"/><geom geom="mcp_head"/><site site="interosseus_p"/>
    </spatial>
    <spatial name="extensor">
      <site site="extensor_palm"/><geom geom="mcp_head" sidesite="mcp_dorsal"/><site site="extensor_p1"/>
      <site site="extensor_p2"/>
      <pulley divisor="2"/>
      <site site="extensor_p2"/><geom geom="pip_head" sidesite="pip_dorsal"/><site site="extensor_m1"/>
      <pulley divisor="2"/>
      <site site="extensor_p2"/><geom geom="pip_head" sidesite="pip_dorsal"/><site site="extensor_m2"/>
      <geom geom="dip_head" sidesite="dip_dorsal"/><site site="extensor_d"/>
    </spatial>
    <spatial name="mcp_extensor">
      <site site="extensor_palm"/><geom geom="mcp_head" sidesite="mcp_dorsal"/><site site="extensor_p1"/>
    </spatial>
  </tendon>
</mujoco>

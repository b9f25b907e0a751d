<mujoco model="table">
  <include file="arm7.xml"/>
  <!-- P = tool_site at home = (0.650008, 0, 1.000017); tip radius r = 0.01 -->
  <worldbody>
    <light pos="0.5 -1 2.5" dir="0 0.4 -1"/>
    <!-- table top, top face at P.z - 0.03 - r = 0.960017; x from P.x-0.13 to P.x+0.15
         (10 cm stroke both ways), ends before the wrist so the arm never overlaps it.
         mu 0.3; contact parameters as the wall (~25 kN/m) -->
    <body name="table" pos="0.660008 0 0.940017">
      <geom name="table" type="box" size="0.14 0.2 0.02" contype="0" conaffinity="1" priority="1"
            condim="3" friction="0.3 0.005 0.0001" solref="-1150 -19" solimp="0.5 0.5 0.001" rgba="0.55 0.4 0.3 1"/>
    </body>
  </worldbody>
  <keyframe>
    <key name="home" qpos="0 -0.9923 0 1.9629 0 -0.9706 0"/>
  </keyframe>
</mujoco>

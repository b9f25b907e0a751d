<mujoco model="wall">
  <include file="arm7.xml"/>
  <!-- P = tool_site at home = (0.650008, 0, 1.000017); tip radius r = 0.01 -->
  <worldbody>
    <light pos="0.5 -1 2.5" dir="0 0.4 -1"/>
    <!-- static wall, face at P.x + 0.03 + r = 0.690008 facing -x.
         priority: its contact parameters override the tool's.
         solref "-K -D": direct stiffness/damping; MuJoCo scales them by the contact's effective
         mass (~8 kg here), giving ~25 kN/m static. solimp d=0.5 (not ~0.95): keeps the impact
         dynamics closer to the static stiffness, at the cost of slightly soft friction.
         condim 1: frictionless, as the built-in plant's walls. -->
    <body name="wall" pos="0.710008 0 1.0">
      <geom name="wall" type="box" size="0.02 0.3 0.3" contype="0" conaffinity="1" priority="1"
            condim="1" solref="-1150 -19" solimp="0.5 0.5 0.001" rgba="0.7 0.7 0.6 0.6"/>
    </body>
  </worldbody>
  <keyframe>
    <key name="home" qpos="0 -0.9923 0 1.9629 0 -0.9706 0"/>
  </keyframe>
</mujoco>

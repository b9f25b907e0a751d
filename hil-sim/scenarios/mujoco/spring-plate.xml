<mujoco model="spring-plate">
  <include file="arm7.xml"/>
  <!-- P = tool_site at home = (0.650008, 0, 1.000017); tip radius r = 0.01 -->
  <worldbody>
    <light pos="0.5 -1 2.5" dir="0 0.4 -1"/>
    <!-- 0.2 kg plate on an x slide (the joint carries its weight), spring 600 N/m at rest
         (springref 0), face at P.x + 0.03 + r = 0.690008 facing -x.
         The contact's effective mass is ~0.2 kg (plate), so its solref K is larger than the
         wall's to give a similarly stiff contact in N/m. Frictionless (condim 1), as the built-in
         plant's springs. -->
    <body name="plate" pos="0.695008 0 1.0">
      <joint name="plate_slide" type="slide" axis="1 0 0" stiffness="600" springref="0" damping="5"
             range="-0.1 0.1" armature="0" frictionloss="0"/>
      <geom name="plate" type="box" size="0.005 0.1 0.1" mass="0.2" contype="0" conaffinity="1" priority="1"
            condim="1" solref="-63500 -142" solimp="0.5 0.5 0.001" rgba="0.3 0.5 0.8 1"/>
    </body>
  </worldbody>
  <keyframe>
    <key name="home" qpos="0 -0.9923 0 1.9629 0 -0.9706 0 0"/>
  </keyframe>
</mujoco>

<mujoco model="corner">
  <include file="arm7.xml"/>
  <!-- P = tool_site at home = (0.650008, 0, 1.000017); tip radius r = 0.01 -->
  <worldbody>
    <light pos="0.5 -1 2.5" dir="0 0.4 -1"/>
    <!-- table as in table.xml (top 0.960017) and wall as in wall.xml (face 0.690008);
         the table ends under the wall (static geoms, they do not collide with each other);
         both frictionless (condim 1), as the built-in plant's corner. -->
    <body name="table" pos="0.660008 0 0.940017">
      <geom name="table" type="box" size="0.14 0.2 0.02" contype="0" conaffinity="1" priority="1"
            condim="1" solref="-1150 -19" solimp="0.5 0.5 0.001" rgba="0.55 0.4 0.3 1"/>
    </body>
    <body name="wall" pos="0.710008 0 1.0">
      <geom name="wall" type="box" size="0.02 0.3 0.3" contype="0" conaffinity="1" priority="1"
            condim="1" solref="-1150 -19" solimp="0.5 0.5 0.001" rgba="0.7 0.7 0.6 0.6"/>
    </body>
  </worldbody>
  <keyframe>
    <key name="home" qpos="0 -0.9923 0 1.9629 0 -0.9706 0"/>
  </keyframe>
</mujoco>

<mujoco>
  <!-- 7-DOF PR2-like arm. Zero pose: arm straight along +x. Included by the scenes. -->
  <compiler angle="radian" autolimits="true"/>
  <!-- implicitfast: joint damping is integrated implicitly (stable with stiff contacts). -->
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" gravity="0 0 -9.81">
    <!-- one arm and a static scene: no constraint islands to split (faster) -->
    <flag island="disable"/>
  </option>

  <default>
    <!-- arm links never collide (with each other or the scene); only tool_tip does -->
    <geom contype="0" conaffinity="0" group="1" rgba="0.6 0.6 0.7 1"/>
    <!-- PR2-like joints: reflected motor inertia (armature), viscous damping, dry friction.
         Per-joint values below are tuned at home: Lambda eig ~6-9 kg, frictionloss ~2-4 N felt
         at the tool (3 N along y), joint damping gives part of the ~30 Ns/m. shoulder_lift range
         is wider than PR2's (-0.52) so the raised-elbow home pose fits.
         Stiff friction constraint (solreffriction/solimpfriction): without it the light joints
         creep below the friction threshold (~1 mm/s). -->
    <joint type="hinge" damping="1" armature="0.02" frictionloss="0.3"
           solreffriction="0.005 1" solimpfriction="0.99 0.99 0.001"/>
  </default>

  <worldbody>
    <body name="base" pos="0 0 1.0">
      <geom type="cylinder" size="0.08 0.05" pos="0 0 -0.12" rgba="0.3 0.3 0.3 1"/>
      <body name="shoulder_pan_link">
        <joint name="shoulder_pan" axis="0 0 1" range="-2.2 2.2" damping="11" armature="0.45" frictionloss="1.95"/>
        <inertial pos="-0.03 0 -0.1" mass="25.8" diaginertia="0.87 0.87 0.10"/>
        <geom type="capsule" fromto="0 0 -0.2 0 0 0.05" size="0.08"/>
        <body name="shoulder_lift_link" pos="0.1 0 0">
          <joint name="shoulder_lift" axis="0 1 0" range="-1.4 1.39" damping="2.6" armature="0.01" frictionloss="1.2"/>
          <inertial pos="0.02 0 0" mass="2.75" diaginertia="0.02 0.02 0.02"/>
          <geom type="sphere" size="0.07"/>
          <body name="upper_arm_roll_link">
            <joint name="upper_arm_roll" axis="1 0 0" range="-3.9 0.8" damping="6.7" armature="0.46" frictionloss="1.38"/>
            <inertial pos="0.21 0 0" mass="4.6" diaginertia="0.019 0.06 0.057"/>
            <geom type="capsule" fromto="0.05 0 0 0.36 0 0" size="0.05"/>
            <body name="elbow_flex_link" pos="0.4 0 0">
              <joint name="elbow_flex" axis="0 1 0" range="0 2.32" damping="1.9" armature="0.01" frictionloss="0.6"/>
              <inertial pos="0.01 0 0" mass="1.4" diaginertia="0.0037 0.0037 0.003"/>
              <geom type="sphere" size="0.055"/>
              <body name="forearm_roll_link">
                <joint name="forearm_roll" axis="1 0 0" range="-3.14 3.14" damping="0.95" armature="0.49" frictionloss="0.25"/>
                <inertial pos="0.18 0 0" mass="1.2" diaginertia="0.0045 0.011 0.011"/>
                <geom type="capsule" fromto="0.05 0 0 0.29 0 0" size="0.04"/>
                <body name="wrist_flex_link" pos="0.321 0 0">
                  <joint name="wrist_flex" axis="0 1 0" range="-2.09 2.09" damping="30" armature="0.01" frictionloss="0.3"/>
                  <inertial pos="0 0 0" mass="0.4" diaginertia="0.0005 0.0005 0.0005"/>
                  <geom type="sphere" size="0.03"/>
                  <!-- wrist roll link; carries the gripper/motor mass, lumped at the tip so that it adds
                       the same mass in every direction (sets the ~7 kg felt at the tool) -->
                  <body name="wrist_roll_link">
                    <joint name="wrist_roll" axis="1 0 0" range="-3.14 3.14" damping="0.85" armature="0.5" frictionloss="0.21"/>
                    <inertial pos="0.15 0 -0.07" mass="5.6" diaginertia="1e-4 1e-4 1e-4"/>
                    <geom type="cylinder" fromto="0 0 0 0.03 0 0" size="0.03"/>
                    <!-- wrist: massless mount welded to the roll link; wrist_force measures what crosses
                         it, i.e. the tool alone -->
                    <body name="wrist">
                      <site name="wrist_site" pos="0.03 0 0" size="0.012" rgba="1 0.5 0 1"/>
                      <!-- tool, 0.3 kg: a stylus slanting 35 deg down to the tip, 0.07 below the wrist
                           axis, so the wrist and forearm stay clear of the table and the tip sphere stays
                           the lowest/foremost point for tool pitch within about -35..+55 deg -->
                      <body name="tool" pos="0.03 0 0">
                        <inertial pos="0.06 0 -0.03" mass="0.3" diaginertia="0.0006 0.0008 0.0004"/>
                        <geom type="cylinder" fromto="0 0 0 0.02 0 0" size="0.02" rgba="0.8 0.4 0.1 1"/>
                        <geom type="capsule" fromto="0.02 0 0 0.12 0 -0.07" size="0.005" rgba="0.8 0.4 0.1 1"/>
                        <!-- the only colliding geom of the arm -->
                        <geom name="tool_tip" type="sphere" pos="0.12 0 -0.07" size="0.01"
                              contype="1" conaffinity="0" condim="3" rgba="0.9 0.1 0.1 1"/>
                        <site name="tool_site" pos="0.12 0 -0.07" size="0.004"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- The wrist force/torque sensor, as on the PR2's gripper mount: the board reads the
       force (the host commands a 3-D force); the torque is there for the user's own use. -->
  <sensor>
    <force name="wrist_force" site="wrist_site"/>
    <torque name="wrist_torque" site="wrist_site"/>
  </sensor>
</mujoco>

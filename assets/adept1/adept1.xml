<mujoco model="adept1">
  <!-- ADEPT One SCARA arm with a wrist camera and a parallel-jaw gripper.
       Every modelling decision and its source is recorded in README.md beside this file.
       Masses are per geom; the compiler computes each body's inertia from the box and
       cylinder shapes (exact solid formulas), so no inertia tensor is guessed. -->
  <compiler angle="radian" autolimits="true"/>

  <!-- Contact settings (measured in README.md, "Contact settings"; tests/test_friction.py):
       elliptic friction cones with impratio 10, and the no-slip post-solver, which re-solves
       the friction forces without the soft solver's regularisation: below the friction
       limit (at 90 % of it) a held object creeps 0.01 mm/s at most instead of 0.2 to
       3 mm/s. 5 iterations reach that (3 leave 0.03 mm/s); tolerance 1e-8 lets all 5 run. -->
  <option integrator="implicitfast" timestep="0.002" cone="elliptic" impratio="10"
      noslip_iterations="5" noslip_tolerance="1e-8"/>

  <default>
    <default class="adept1">
      <joint axis="0 0 1"/>
      <geom type="box"/>

      <!-- Joint classes: one per drive size. Position servos are critically damped for the
           link inertia seen by the joint (including armature): kv = 2 sqrt(kp I).
           Step responses are measured in README.md. -->
      <default class="shoulder">
        <!-- I = 3.8 (folded) .. 4.8 (extended) kg m^2 incl. armature (mj_fullM): w = 50 rad/s.
             0.2 rad step: overshoot 0.3 %, 2 % settling 0.13 s; lag 0.038 rad at 1 rad/s. -->
        <joint range="-2.61799 2.61799" armature="0.2" damping="5"/>
        <position kp="12000" kv="470" inheritrange="1" forcerange="-300 300"/>
      </default>
      <default class="elbow">
        <!-- I = 0.74 kg m^2 incl. armature: w = 52 rad/s. 0.2 rad step: overshoot 0.2 %,
             settling 0.13 s; lag 0.042 rad at 1 rad/s. -->
        <joint range="-2.56563 2.56563" armature="0.1" damping="2"/>
        <position kp="2000" kv="85" inheritrange="1" forcerange="-150 150"/>
      </default>
      <default class="quill">
        <!-- Moving mass 2.05 kg + armature 0.5 kg, gravity compensated (counterbalance):
             w = 89 rad/s. 0.05 m step: no overshoot, settling 0.07 s; lag 4.5 mm at 0.2 m/s. -->
        <joint type="slide" axis="0 0 -1" range="0 0.2" armature="0.5" damping="10"/>
        <position kp="20000" kv="480" inheritrange="1" forcerange="-300 300"/>
      </default>
      <default class="wrist">
        <!-- I = 0.0026 kg m^2 + armature 0.02: w = 52 rad/s. 0.5 rad step: overshoot 0.02 %,
             settling 0.11 s; lag 0.073 rad at 2 rad/s. -->
        <joint range="-4.83456 4.83456" armature="0.02" damping="0.1"/>
        <position kp="60" kv="2.2" inheritrange="1" forcerange="-10 10"/>
      </default>
      <default class="jaw">
        <!-- The damping stands for the gripper's speed-limited drive: under the 30 N force
             limit each jaw closes at 30 / 600 = 0.05 m/s (opening rate 0.1 m/s, measured). -->
        <joint type="slide" range="0 0.05" armature="0.05" damping="600"/>
      </default>

      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="collision">
        <geom group="3"/>
        <!-- Pads: flat rubber faces. priority 1 makes the pad's friction, condim and solver
             parameters decide every pad contact; sim/scene.py sets the sliding friction to
             the episode's mu and the torsional one to mu x 5 mm, the (2/3) a mu of a
             uniformly pressed contact disc of radius a = 7.5 mm (condim 4: sliding and
             torsion; no rolling friction for a flat face). The finger boxes behind the
             pads are of this class too: their outer faces push on a hole's boundary in an
             internal grasp, so their friction is the episode's mu as well
             (robot.JAW_CONTACT_GEOMS). -->
        <!-- solimp width 5 mm: a slightly soft rubber face. With the stiffer default
             impedance (0.95 0.99 0.001) the damped jaws chatter against a held box at
             this timestep (pad force 30 +- 11 N); with this one it is 30.00 +- 0.00 N. -->
        <default class="pad">
          <geom condim="4" priority="1" friction="1 0.005 0.0001" solref="0.004 1"
              solimp="0.9 0.95 0.005" rgba="0.15 0.15 0.15 1"/>
        </default>
      </default>
    </default>
  </default>

  <asset>
    <material name="cream" rgba="0.86 0.84 0.78 1"/>
    <material name="dark" rgba="0.22 0.22 0.24 1"/>
    <material name="steel" rgba="0.7 0.72 0.75 1"/>
    <material name="rubber" rgba="0.12 0.12 0.12 1"/>
  </asset>

  <worldbody>
    <body name="base" childclass="adept1">
      <!-- Pedestal column, bolted to the floor. -->
      <geom name="base_col" class="collision" type="cylinder" size="0.12 0.475" pos="0 0 0.475"
          mass="60"/>
      <geom class="visual" type="cylinder" size="0.12 0.475" pos="0 0 0.475" material="cream"/>
      <geom class="visual" type="cylinder" size="0.2 0.02" pos="0 0 0.02" material="dark"/>

      <body name="link1" pos="0 0 1.0">
        <joint name="joint1" class="shoulder"/>
        <!-- Inner link: shoulder hub to elbow, 0.425 m between the joint axes. -->
        <geom name="link1_col" class="collision" size="0.2825 0.07 0.04" pos="0.2125 0 0"
            mass="12"/>
        <geom class="visual" size="0.2825 0.07 0.04" pos="0.2125 0 0" material="cream"/>
        <geom class="visual" type="cylinder" size="0.1 0.045" material="dark"/>

        <body name="link2" pos="0.425 0 -0.1">
          <joint name="joint2" class="elbow"/>
          <!-- Outer link: elbow to the quill axis, 0.375 m. -->
          <geom name="link2_col" class="collision" size="0.2475 0.06 0.04" pos="0.1875 0 0"
              mass="6"/>
          <geom class="visual" size="0.2475 0.06 0.04" pos="0.1875 0 0" material="cream"/>
          <geom class="visual" type="cylinder" size="0.075 0.045" material="dark"/>

          <!-- Quill: vertical spline shaft through the end of link 2. Its frame is at the tool
               flange (the quill's lower end); with joint 3 at 0 the quill is fully raised. -->
          <body name="quill" pos="0.375 0 -0.1" gravcomp="1">
            <joint name="joint3" class="quill"/>
            <geom name="quill_col" class="collision" type="cylinder" size="0.02 0.175"
                pos="0 0 0.175" mass="1.2"/>
            <geom class="visual" type="cylinder" size="0.02 0.175" pos="0 0 0.175"
                material="steel"/>

            <!-- Wrist (joint 4) carries the palm, the jaws and the camera. Frame at the
                 flange; x points from the quill axis towards the camera, the jaws close
                 along y. -->
            <body name="wrist" gravcomp="1">
              <joint name="joint4" class="wrist"/>
              <geom name="palm_col" class="collision" size="0.03 0.08 0.02" pos="0 0 -0.02"
                  mass="0.6"/>
              <geom class="visual" size="0.03 0.08 0.02" pos="0 0 -0.02" material="dark"/>
              <!-- Camera bracket and housing (visual, with mass). -->
              <geom class="visual" size="0.035 0.01 0.005" pos="0.055 0 0.005" material="dark"
                  mass="0.05"/>
              <geom class="visual" size="0.015 0.015 0.015" pos="0.08 0 0.015" material="dark"
                  mass="0.1"/>
              <!-- Wrist camera: looks straight down (its -z is world -z); image x (columns)
                   runs along the jaw closing axis y, image up is towards the gripper.
                   fovy 40 deg frames 0.22 m x 0.29 m at 0.30 m: a fist-sized object with
                   margin from the inspection height. -->
              <camera name="wrist_cam" mode="fixed" pos="0.08 0 0" xyaxes="0 1 0 -1 0 0"
                  fovy="40" resolution="640 480"/>
              <!-- Tool centre point: midway between the pad centres (the jaws move
                   symmetrically about the quill axis). -->
              <site name="tcp" pos="0 0 -0.11" size="0.004" rgba="1 0 0 1" group="4"/>

              <body name="left_jaw" gravcomp="1">
                <joint name="left_jaw_joint" class="jaw" axis="0 1 0"/>
                <geom name="left_finger_col" class="pad"
                    size="0.0125 0.005 0.045" pos="0 0.01 -0.085" mass="0.04"/>
                <geom name="left_finger_visual" class="visual" size="0.0125 0.005 0.045"
                    pos="0 0.01 -0.085" material="steel"/>
                <geom name="left_pad" class="pad" size="0.0125 0.0025 0.02" pos="0 0.0025 -0.11"
                    mass="0.01"/>
                <geom name="left_pad_visual" class="visual" size="0.0125 0.0025 0.02"
                    pos="0 0.0025 -0.11" material="rubber"/>
              </body>
              <body name="right_jaw" gravcomp="1">
                <joint name="right_jaw_joint" class="jaw" axis="0 -1 0"/>
                <geom name="right_finger_col" class="pad"
                    size="0.0125 0.005 0.045" pos="0 -0.01 -0.085" mass="0.04"/>
                <geom name="right_finger_visual" class="visual" size="0.0125 0.005 0.045"
                    pos="0 -0.01 -0.085" material="steel"/>
                <geom name="right_pad" class="pad" size="0.0125 0.0025 0.02"
                    pos="0 -0.0025 -0.11" mass="0.01"/>
                <geom name="right_pad_visual" class="visual" size="0.0125 0.0025 0.02"
                    pos="0 -0.0025 -0.11" material="rubber"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="left_jaw" body2="right_jaw"/>
  </contact>

  <!-- Jaw coupling as in Menagerie's parallel grippers: a fixed tendon and a stiff joint
       equality. With coefficients 1 the tendon length is the opening between the pad faces
       [m] and the actuator force is the squeeze force of each pad on the object [N]. -->
  <tendon>
    <fixed name="jaws">
      <joint joint="left_jaw_joint" coef="1"/>
      <joint joint="right_jaw_joint" coef="1"/>
    </fixed>
  </tendon>

  <equality>
    <joint joint1="left_jaw_joint" joint2="right_jaw_joint" solimp="0.95 0.99 0.001"
        solref="0.005 1"/>
  </equality>

  <actuator>
    <position name="actuator1" class="shoulder" joint="joint1"/>
    <position name="actuator2" class="elbow" joint="joint2"/>
    <position name="actuator3" class="quill" joint="joint3"/>
    <position name="actuator4" class="wrist" joint="joint4"/>
    <!-- Gripper: ctrl is the commanded opening [m]; the grip force limit is forcerange:
         30 N squeeze per pad. kp = 3000 N/m saturates the force once the commanded opening
         is 10 mm inside the object (command 0 to grip at the limit). -->
    <position name="gripper" class="adept1" tendon="jaws" ctrlrange="0 0.1" kp="3000"
        forcerange="-30 30"/>
  </actuator>

  <keyframe>
    <!-- Home: arm folded over the table, quill raised, jaws fully open. -->
    <key name="home" qpos="0 1.2 0 0 0.05 0.05" ctrl="0 1.2 0 0 0.1"/>
  </keyframe>
</mujoco>

<mujoco model="adept1 scene">
  <!-- The ADEPT One beside a work table. Table top at z = 0.5 m (TABLE_HEIGHT in
       sim/scene.py); objects are placed in sim/scene.py's WORKSPACE rectangle. -->
  <include file="adept1.xml"/>

  <statistic center="0.45 0 0.7" extent="1.2"/>

  <visual>
    <!-- Soft, mostly ambient light and a blue-grey table: rendered silhouettes of every
         built-in object agree with the segmentation at IoU >= 0.99 (tests/test_render.py);
         with a light green table and a stronger headlight, the shaded rims of light
         solids (egg_solid) blended into the table (IoU 0.95). -->
    <headlight diffuse="0.3 0.3 0.3" ambient="0.6 0.6 0.6" specular="0 0 0"/>
    <global azimuth="150" elevation="-25" offwidth="1280" offheight="960"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.6 0.7 0.8" rgb2="0.1 0.1 0.12" width="512"
        height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.3 0.32 0.35"
        rgb2="0.25 0.27 0.3" markrgb="0.6 0.6 0.6" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5"
        reflectance="0.1"/>
    <material name="tabletop" rgba="0.45 0.5 0.6 1"/>
    <material name="tableleg" rgba="0.3 0.3 0.3 1"/>
  </asset>

  <worldbody>
    <light name="key" pos="0.6 -0.4 2.2" dir="0 0.2 -1" directional="false" diffuse="0.6 0.6 0.6"
        castshadow="false"/>
    <light name="fill" pos="-0.5 0.8 2.0" dir="0.4 -0.3 -1" diffuse="0.3 0.3 0.3"
        castshadow="false"/>
    <!-- group 1: the floor alone, not drawn for the wrist camera, which never sees it
         (symgrasp.sim.render.FLOOR_GROUP) -->
    <geom name="floor" size="0 0 0.05" type="plane" material="groundplane" group="1"/>

    <!-- Work table: top face at z = 0.5 m, spanning x 0.175..0.975 m, y -0.6..0.6 m.
         condim 6 with rolling friction 1 mm (a soft table mat): without rolling
         resistance a resting object with a curved or finely faceted bottom (superquadrics,
         the banana) rocks on the table for seconds and never comes to rest (novel tuning
         objects 100, 102, 158: rocking 0.1 to 2 rad per half second); torsion 5 mm. The
         pads' contacts are the pads' (priority 1). -->
    <body name="table">
      <geom name="table_top" type="box" size="0.4 0.6 0.025" pos="0.575 0 0.475"
          material="tabletop" friction="0.5 0.005 0.001" condim="6"/>
      <geom type="box" size="0.025 0.025 0.225" pos="0.22 -0.55 0.225" material="tableleg"
          contype="0" conaffinity="0" group="2"/>
      <geom type="box" size="0.025 0.025 0.225" pos="0.22 0.55 0.225" material="tableleg"
          contype="0" conaffinity="0" group="2"/>
      <geom type="box" size="0.025 0.025 0.225" pos="0.93 -0.55 0.225" material="tableleg"
          contype="0" conaffinity="0" group="2"/>
      <geom type="box" size="0.025 0.025 0.225" pos="0.93 0.55 0.225" material="tableleg"
          contype="0" conaffinity="0" group="2"/>
    </body>

    <!-- Scene camera for videos: from the front right, framing the arm and the workspace. -->
    <camera name="scene_cam" mode="fixed" pos="1.30 -0.85 1.25"
        xyaxes="0.6993 0.7148 0 -0.2895 0.2832 0.9143" fovy="45"/>
  </worldbody>
</mujoco>

<!-- Stand-alone scene: the robot on a flat floor (Menagerie style). quadgsl builds its worlds in code
     (quadgsl/robot/world.py, dm_control PyMJCF); this file is for viewing and for the model test. -->
<mujoco model="quadgsl_servo scene">
  <include file="robot.xml"/>

  <statistic center="0 0 0.15" extent="0.6"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <quality offsamples="0" shadowsize="0"/>
    <global azimuth="-130" elevation="-20" offwidth="1280" offheight="720"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
      rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5"
      reflectance="0"/>
  </asset>

  <worldbody>
    <light pos="0 0 1.5" dir="0 0 -1" directional="true" castshadow="false"/>
    <geom name="floor" size="0 0 0.05" type="plane" material="groundplane" contype="1"
      conaffinity="0"/>
  </worldbody>

  <!-- the `home` keyframe (standing) is in robot.xml -->
</mujoco>

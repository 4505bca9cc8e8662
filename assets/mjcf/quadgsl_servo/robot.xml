<!-- quadgsl_servo: a small 3D-printed hobby-servo quadruped (12 position servos, ~2.3 kg, body 0.30 m).
     Every number here is also in quadgsl/robot/params.py (RobotParams); tests/robot/test_model.py checks that
     the compiled model agrees with it. Sources and reasons: README.md in this folder. -->
<mujoco model="quadgsl_servo">
  <compiler angle="radian" autolimits="true"/>

  <!-- Euler integrates the joint damping implicitly; with no actuator velocity gain it equals implicitfast. -->
  <option timestep="0.002" integrator="Euler">
    <flag island="disable"/>
  </option>

  <default>
    <default class="quadgsl_servo">
      <!-- Servo model (30 kg·cm class): back-EMF damping, reflected rotor inertia, gear friction. -->
      <joint type="hinge" damping="0.45" armature="0.0099" frictionloss="0.08"/>
      <!-- Position servo: kp and the stall-torque limit; ctrlrange = the joint range. -->
      <position kp="25" forcerange="-2.94 2.94" inheritrange="1"/>
      <default class="abduction">
        <joint axis="1 0 0" range="-0.6 0.6"/>
      </default>
      <default class="hip">
        <joint axis="0 1 0" range="-1.2 2.4"/>
      </default>
      <default class="knee">
        <joint axis="0 1 0" range="-2.7 0"/>
      </default>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <!-- Collision geoms touch only the world (contype 0: no robot self-collision). -->
      <default class="collision">
        <geom contype="0" conaffinity="1" group="3" density="0"/>
        <default class="foot">
          <geom type="sphere" size="0.015" condim="3" priority="1" friction="0.9 0.02 0.01"/>
        </default>
        <!-- Leg capsules (thigh, shank): printed plastic against the world, so a shin meets a block
             instead of passing through it. The shank capsule stops above the foot sphere, which
             alone touches the ground in stance. -->
        <default class="leg">
          <geom type="capsule" condim="3" friction="0.4 0.005 0.0001"/>
        </default>
      </default>
      <default class="foot_site">
        <site type="sphere" size="0.02" group="4" rgba="1 0.3 0.3 0.3"/>
      </default>
      <default class="sensor_site">
        <site type="sphere" size="0.008" group="4"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="printed" rgba="0.95 0.55 0.15 1"/>
    <material name="shell" rgba="0.25 0.28 0.32 1"/>
    <material name="servo" rgba="0.1 0.1 0.1 1"/>
    <material name="sensor" rgba="0.2 0.6 0.9 1"/>
  </asset>

  <worldbody>
    <body name="trunk" pos="0 0 0.2" childclass="quadgsl_servo">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="1.3" diaginertia="0.0020908 0.0102808 0.01131"/>
      <geom class="visual" type="box" size="0.15 0.06 0.035" material="shell"/>
      <geom name="trunk" class="collision" type="box" size="0.15 0.06 0.035"/>
      <geom class="visual" type="box" size="0.02 0.015 0.006" pos="0.13 0 0.039" material="sensor"/>
      <geom class="visual" type="cylinder" size="0.004" fromto="-0.06 0 0.035 -0.06 0 0.145" material="servo"/>
      <geom class="visual" type="cylinder" size="0.018 0.006" pos="-0.06 0 0.15" material="sensor"/>
      <site name="imu" class="sensor_site" pos="0 0 0"/>
      <site name="enose" class="sensor_site" pos="0.13 0 0.045"/>
      <site name="anemometer" class="sensor_site" pos="-0.06 0 0.155"/>
      <camera name="track" mode="trackcom" pos="-0.9 -0.9 0.6" xyaxes="0.707 -0.707 0 0.3 0.3 0.9"/>
      <body name="FL_hip_link" pos="0.12 0.06 0">
        <inertial pos="0 0.025 0" mass="0.1" diaginertia="4e-05 4e-05 4e-05"/>
        <joint name="FL_abduction" class="abduction"/>
        <geom class="visual" type="cylinder" size="0.022" fromto="0 0 0 0 0.04 0" material="servo"/>
        <body name="FL_thigh" pos="0 0.05 0">
          <inertial pos="0 0 -0.03" mass="0.1" diaginertia="0.00012 0.00012 3e-05"/>
          <joint name="FL_hip" class="hip"/>
          <geom class="visual" type="box" size="0.02 0.012 0.02" pos="0 0 0" material="servo"/>
          <geom class="visual" type="capsule" size="0.012" fromto="0 0 0 0 0 -0.11" material="printed"/>
          <geom name="FL_thigh_capsule" class="leg" size="0.012" fromto="0 0 -0.01 0 0 -0.1"/>
          <body name="FL_calf" pos="0 0 -0.11">
            <inertial pos="0 0 -0.07" mass="0.05" diaginertia="8e-05 8e-05 1e-05"/>
            <joint name="FL_knee" class="knee"/>
            <geom class="visual" type="capsule" size="0.009" fromto="0 0 0 0 0 -0.13" material="printed"/>
            <geom name="FL_shank_capsule" class="leg" size="0.009" fromto="0 0 -0.01 0 0 -0.1"/>
            <geom name="FL_foot" class="foot" pos="0 0 -0.13"/>
            <site name="FL_foot" class="foot_site" pos="0 0 -0.13"/>
          </body>
        </body>
      </body>
      <body name="FR_hip_link" pos="0.12 -0.06 0">
        <inertial pos="0 -0.025 0" mass="0.1" diaginertia="4e-05 4e-05 4e-05"/>
        <joint name="FR_abduction" class="abduction"/>
        <geom class="visual" type="cylinder" size="0.022" fromto="0 0 0 0 -0.04 0" material="servo"/>
        <body name="FR_thigh" pos="0 -0.05 0">
          <inertial pos="0 0 -0.03" mass="0.1" diaginertia="0.00012 0.00012 3e-05"/>
          <joint name="FR_hip" class="hip"/>
          <geom class="visual" type="box" size="0.02 0.012 0.02" pos="0 -0 0" material="servo"/>
          <geom class="visual" type="capsule" size="0.012" fromto="0 0 0 0 0 -0.11" material="printed"/>
          <geom name="FR_thigh_capsule" class="leg" size="0.012" fromto="0 0 -0.01 0 0 -0.1"/>
          <body name="FR_calf" pos="0 0 -0.11">
            <inertial pos="0 0 -0.07" mass="0.05" diaginertia="8e-05 8e-05 1e-05"/>
            <joint name="FR_knee" class="knee"/>
            <geom class="visual" type="capsule" size="0.009" fromto="0 0 0 0 0 -0.13" material="printed"/>
            <geom name="FR_shank_capsule" class="leg" size="0.009" fromto="0 0 -0.01 0 0 -0.1"/>
            <geom name="FR_foot" class="foot" pos="0 0 -0.13"/>
            <site name="FR_foot" class="foot_site" pos="0 0 -0.13"/>
          </body>
        </body>
      </body>
      <body name="RL_hip_link" pos="-0.12 0.06 0">
        <inertial pos="0 0.025 0" mass="0.1" diaginertia="4e-05 4e-05 4e-05"/>
        <joint name="RL_abduction" class="abduction"/>
        <geom class="visual" type="cylinder" size="0.022" fromto="0 0 0 0 0.04 0" material="servo"/>
        <body name="RL_thigh" pos="0 0.05 0">
          <inertial pos="0 0 -0.03" mass="0.1" diaginertia="0.00012 0.00012 3e-05"/>
          <joint name="RL_hip" class="hip"/>
          <geom class="visual" type="box" size="0.02 0.012 0.02" pos="0 0 0" material="servo"/>
          <geom class="visual" type="capsule" size="0.012" fromto="0 0 0 0 0 -0.11" material="printed"/>
          <geom name="RL_thigh_capsule" class="leg" size="0.012" fromto="0 0 -0.01 0 0 -0.1"/>
          <body name="RL_calf" pos="0 0 -0.11">
            <inertial pos="0 0 -0.07" mass="0.05" diaginertia="8e-05 8e-05 1e-05"/>
            <joint name="RL_knee" class="knee"/>
            <geom class="visual" type="capsule" size="0.009" fromto="0 0 0 0 0 -0.13" material="printed"/>
            <geom name="RL_shank_capsule" class="leg" size="0.009" fromto="0 0 -0.01 0 0 -0.1"/>
            <geom name="RL_foot" class="foot" pos="0 0 -0.13"/>
            <site name="RL_foot" class="foot_site" pos="0 0 -0.13"/>
          </body>
        </body>
      </body>
      <body name="RR_hip_link" pos="-0.12 -0.06 0">
        <inertial pos="0 -0.025 0" mass="0.1" diaginertia="4e-05 4e-05 4e-05"/>
        <joint name="RR_abduction" class="abduction"/>
        <geom class="visual" type="cylinder" size="0.022" fromto="0 0 0 0 -0.04 0" material="servo"/>
        <body name="RR_thigh" pos="0 -0.05 0">
          <inertial pos="0 0 -0.03" mass="0.1" diaginertia="0.00012 0.00012 3e-05"/>
          <joint name="RR_hip" class="hip"/>
          <geom class="visual" type="box" size="0.02 0.012 0.02" pos="0 -0 0" material="servo"/>
          <geom class="visual" type="capsule" size="0.012" fromto="0 0 0 0 0 -0.11" material="printed"/>
          <geom name="RR_thigh_capsule" class="leg" size="0.012" fromto="0 0 -0.01 0 0 -0.1"/>
          <body name="RR_calf" pos="0 0 -0.11">
            <inertial pos="0 0 -0.07" mass="0.05" diaginertia="8e-05 8e-05 1e-05"/>
            <joint name="RR_knee" class="knee"/>
            <geom class="visual" type="capsule" size="0.009" fromto="0 0 0 0 0 -0.13" material="printed"/>
            <geom name="RR_shank_capsule" class="leg" size="0.009" fromto="0 0 -0.01 0 0 -0.1"/>
            <geom name="RR_foot" class="foot" pos="0 0 -0.13"/>
            <site name="RR_foot" class="foot_site" pos="0 0 -0.13"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="FL_abduction" joint="FL_abduction" class="abduction"/>
    <position name="FL_hip" joint="FL_hip" class="hip"/>
    <position name="FL_knee" joint="FL_knee" class="knee"/>
    <position name="FR_abduction" joint="FR_abduction" class="abduction"/>
    <position name="FR_hip" joint="FR_hip" class="hip"/>
    <position name="FR_knee" joint="FR_knee" class="knee"/>
    <position name="RL_abduction" joint="RL_abduction" class="abduction"/>
    <position name="RL_hip" joint="RL_hip" class="hip"/>
    <position name="RL_knee" joint="RL_knee" class="knee"/>
    <position name="RR_abduction" joint="RR_abduction" class="abduction"/>
    <position name="RR_hip" joint="RR_hip" class="hip"/>
    <position name="RR_knee" joint="RR_knee" class="knee"/>
  </actuator>

  <sensor>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_accel" site="imu"/>
    <framepos name="trunk_pos" objtype="site" objname="imu"/>
    <velocimeter name="trunk_vel" site="imu"/>
    <touch name="FL_contact" site="FL_foot"/>
    <touch name="FR_contact" site="FR_foot"/>
    <touch name="RL_contact" site="RL_foot"/>
    <touch name="RR_contact" site="RR_foot"/>
    <jointpos name="FL_abduction_pos" joint="FL_abduction"/>
    <jointpos name="FL_hip_pos" joint="FL_hip"/>
    <jointpos name="FL_knee_pos" joint="FL_knee"/>
    <jointpos name="FR_abduction_pos" joint="FR_abduction"/>
    <jointpos name="FR_hip_pos" joint="FR_hip"/>
    <jointpos name="FR_knee_pos" joint="FR_knee"/>
    <jointpos name="RL_abduction_pos" joint="RL_abduction"/>
    <jointpos name="RL_hip_pos" joint="RL_hip"/>
    <jointpos name="RL_knee_pos" joint="RL_knee"/>
    <jointpos name="RR_abduction_pos" joint="RR_abduction"/>
    <jointpos name="RR_hip_pos" joint="RR_hip"/>
    <jointpos name="RR_knee_pos" joint="RR_knee"/>
    <jointvel name="FL_abduction_vel" joint="FL_abduction"/>
    <jointvel name="FL_hip_vel" joint="FL_hip"/>
    <jointvel name="FL_knee_vel" joint="FL_knee"/>
    <jointvel name="FR_abduction_vel" joint="FR_abduction"/>
    <jointvel name="FR_hip_vel" joint="FR_hip"/>
    <jointvel name="FR_knee_vel" joint="FR_knee"/>
    <jointvel name="RL_abduction_vel" joint="RL_abduction"/>
    <jointvel name="RL_hip_vel" joint="RL_hip"/>
    <jointvel name="RL_knee_vel" joint="RL_knee"/>
    <jointvel name="RR_abduction_vel" joint="RR_abduction"/>
    <jointvel name="RR_hip_vel" joint="RR_hip"/>
    <jointvel name="RR_knee_vel" joint="RR_knee"/>
  </sensor>
  <!-- Standing: the nominal stance (abduction, hip, knee) = (0, 0.8, -1.5) rad, trunk centre 0.19 m up,
       servo targets at the stance. Load with mj_resetDataKeyframe(model, data, 0). -->
  <keyframe>
    <key name="home" qpos="0 0 0.19 1 0 0 0 0 0.8 -1.5 0 0.8 -1.5 0 0.8 -1.5 0 0.8 -1.5"
      ctrl="0 0.8 -1.5 0 0.8 -1.5 0 0.8 -1.5 0 0.8 -1.5"/>
  </keyframe>
</mujoco>

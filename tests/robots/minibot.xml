<!-- minibot: a small floating humanoid written for floatsim's tests (not COMAN). It has what
     COMAN's model does not: masses from geoms (inertiafromgeom), several geoms per body, joint
     armature, stiffness and damping, a joint axis that is not a unit vector, a fixed tendon,
     a camera on the head (a child of the torso, not of the base), motors instead of servos,
     a floor plane and a light of its own, and no free joint (floatsim adds it). -->
<mujoco model="minibot">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option gravity="0 0 -9.81" timestep="0.002"/>
  <default>
    <joint type="hinge" limited="true" damping="0.05"/>
    <geom contype="1" conaffinity="1" density="600" rgba="0.7 0.7 0.75 1"/>
  </default>
  <worldbody>
    <light name="sun" pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="5 5 0.1" pos="0 0 -0.6"/>
    <body name="pelvis" pos="0 0 0">
      <geom name="pelvis_box" type="box" size="0.06 0.09 0.04"/>
      <geom name="pelvis_belt" type="capsule" fromto="0 -0.1 0 0 0.1 0" size="0.03"/>
      <body name="torso" pos="0 0 0.06">
        <joint name="waist_yaw" axis="0 0 2" range="-45 45" armature="0.002"/>
        <geom name="torso_box" type="box" pos="0 0 0.12" size="0.06 0.1 0.1"/>
        <geom name="chest" type="sphere" pos="0.03 0 0.16" size="0.05"/>
        <body name="head" pos="0 0 0.26">
          <joint name="neck_pitch" axis="0 1 0" range="-20 20" stiffness="0.5"/>
          <geom name="skull" type="sphere" pos="0 0 0.06" size="0.06"/>
          <geom name="visor" type="box" pos="0.05 0 0.06" size="0.01 0.04 0.015" contype="0" conaffinity="0"/>
          <camera name="head_cam" pos="0.065 0 0.06" xyaxes="0 -1 0 0 0 1" fovy="50"/>
        </body>
        <body name="arm_l" pos="0 0.13 0.19">
          <joint name="shoulder_l" axis="0 1 0" range="-90 90" armature="0.001"/>
          <joint name="shoulder_roll_l" axis="1 0 0" range="0 90"/>
          <geom name="upper_arm_l" type="capsule" fromto="0 0.02 0 0 0.02 -0.14" size="0.025"/>
          <body name="forearm_l" pos="0 0.02 -0.16">
            <joint name="elbow_l" axis="0 1 0" range="-120 0"/>
            <geom name="forearm_l" type="capsule" fromto="0 0 0 0 0 -0.12" size="0.02"/>
            <geom name="hand_l" type="sphere" pos="0 0 -0.14" size="0.025"/>
          </body>
        </body>
        <body name="arm_r" pos="0 -0.13 0.19">
          <joint name="shoulder_r" axis="0 1 0" range="-90 90" armature="0.001"/>
          <joint name="shoulder_roll_r" axis="1 0 0" range="-90 0"/>
          <geom name="upper_arm_r" type="capsule" fromto="0 -0.02 0 0 -0.02 -0.14" size="0.025"/>
          <body name="forearm_r" pos="0 -0.02 -0.16">
            <joint name="elbow_r" axis="0 1 0" range="-120 0"/>
            <geom name="forearm_r" type="capsule" fromto="0 0 0 0 0 -0.12" size="0.02"/>
            <geom name="hand_r" type="sphere" pos="0 0 -0.14" size="0.025"/>
          </body>
        </body>
      </body>
      <body name="thigh_l" pos="0 0.06 -0.05">
        <joint name="hip_l" axis="0 1 0" range="-90 45"/>
        <joint name="hip_roll_l" axis="1 0 0" range="-10 30"/>
        <geom name="thigh_l" type="capsule" fromto="0 0 0 0 0 -0.18" size="0.03"/>
        <body name="shin_l" pos="0 0 -0.2">
          <joint name="knee_l" axis="0 1 0" range="0 120"/>
          <geom name="shin_l" type="capsule" fromto="0 0 0 0 0 -0.18" size="0.025"/>
          <body name="foot_l" pos="0 0 -0.2">
            <joint name="ankle_l" axis="0 1 0" range="-40 40"/>
            <geom name="sole_l" type="box" pos="0.03 0 -0.01" size="0.06 0.03 0.012"/>
          </body>
        </body>
      </body>
      <body name="thigh_r" pos="0 -0.06 -0.05">
        <joint name="hip_r" axis="0 1 0" range="-90 45"/>
        <joint name="hip_roll_r" axis="1 0 0" range="-30 10"/>
        <geom name="thigh_r" type="capsule" fromto="0 0 0 0 0 -0.18" size="0.03"/>
        <body name="shin_r" pos="0 0 -0.2">
          <joint name="knee_r" axis="0 1 0" range="0 120"/>
          <geom name="shin_r" type="capsule" fromto="0 0 0 0 0 -0.18" size="0.025"/>
          <body name="foot_r" pos="0 0 -0.2">
            <joint name="ankle_r" axis="0 1 0" range="-40 40"/>
            <geom name="sole_r" type="box" pos="0.03 0 -0.01" size="0.06 0.03 0.012"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <!-- couples the elbows softly: a passive, internal force -->
    <fixed name="elbows" stiffness="0.05">
      <joint joint="elbow_l" coef="1"/>
      <joint joint="elbow_r" coef="-1"/>
    </fixed>
  </tendon>
  <actuator>
    <motor name="m_waist" joint="waist_yaw" gear="10"/>
    <motor name="m_hip_l" joint="hip_l" gear="10"/>
  </actuator>
  <keyframe>
    <key name="home" qpos="0 0  0.5 0.2 -0.9  0.5 -0.2 -0.9  -0.5 0.05 0.9 -0.4  -0.5 -0.05 0.9 -0.4"/>
  </keyframe>
</mujoco>

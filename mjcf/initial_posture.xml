<!-- The initial posture of the experiments, shared by both scenes. -->
<mujoco model="initial_posture">
  <keyframe>
    <!-- "neutral body posture" of the experiments, at rest, CoM at the cabin centre (within
         1 um), facing +x. Hip lat and shoulder lat are outwards: negative on the right,
         positive on the left. ctrl = posture (actuator i drives qpos[7+i]).
         qpos: Waist free joint (pos, quat w x y z), then
               RHipSag RHipLat RHipYaw RKneeSag RAnkLat RAnkSag,
               LHipSag LHipLat LHipYaw LKneeSag LAnkLat LAnkSag,
               WaistLat WaistSag WaistYaw,
               RShSag RShLat RShYaw RElbj RForearmPlate RWrj1 RWrj2,
               LShSag LShLat LShYaw LElbj LForearmPlate LWrj1 LWrj2 -->
    <key name="initial"
         qpos="-0.082489 0.000119 -0.087205  1 0 0 0
               -0.9 -0.12 0 0.9 0 -0.2
               -0.9  0.12 0 0.9 0 -0.2
                0 0 0
               -0.6 -0.35 0 -1.4 0 0 0
               -0.6  0.35 0 -1.4 0 0 0"
         ctrl="-0.9 -0.12 0 0.9 0 -0.2
               -0.9  0.12 0 0.9 0 -0.2
                0 0 0
               -0.6 -0.35 0 -1.4 0 0 0
               -0.6  0.35 0 -1.4 0 0 0"/>
  </keyframe>
</mujoco>

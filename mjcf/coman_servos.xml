<!-- COMAN's position servos for free flight (included by space_vehicle.xml after coman.xml). -->
<mujoco model="coman_servos">
  <actuator>
    <!-- one position servo per hinge, named as the joint, ctrlrange = joint range
         (actuator i drives qpos[7+i] / qvel[6+i]: same order as the joints in the tree).
         PD gains, kp [N m/rad] and kv [N m s/rad]: kp = I_eff w^2 and kv = 2 zeta I_eff w with
         w ~ 50 rad/s and zeta ~ 0.5, where I_eff = 1/(M^-1)_jj is the joint's apparent inertia in
         free flight at the initial posture: ~0.03 kg m^2 for hips, knees, waist and shoulders,
         0.011-0.014 for hip yaw, shoulder yaw and elbows, 0.0016-0.002 for the ankles (only the
         foot moves), forearms and wrists. The fastest coupled servo mode is 92 rad/s (w dt 0.09).
           servo_heavy  kp 75   kv 1.5   HipSag HipLat KneeSag WaistLat WaistSag WaistYaw ShSag ShLat
           servo_mid    kp 30   kv 0.6   HipYaw ShYaw Elbj
           servo_light  kp 4.5  kv 0.09  AnkLat AnkSag ForearmPlate Wrj1 Wrj2
         Why not stiffer: RK4's momentum error grows ~ (w dt)^4; with w ~ 150 rad/s the test
         below drifts by 1e-3 N s instead of 8e-6. (Halving the timestep allows kp x4, kv x2
         for the same accuracy and half the tracking error.)
         Test (RK4, 1 ms): from "initial", every joint driven with q_init + 0.3 sin(pi t + phi_j),
         ramped in with (1 - cos) over the first second, 5 s; phi_j = 2.4 k for joint kind k,
         shared by left/right twins (the limbs move in parallel, so the legs do not collide). Max |q - q_ref|: legs 0.032,
         waist 0.056, shoulders/elbows 0.036, forearms/wrists 0.024 rad (peak reference speed
         0.94 rad/s; the lag is ~ qdot/w). Total momentum stays below 8.1e-6 N s and
         3.0e-6 N m s (one arm carries up to 1.9 N s and 0.5 N m s), CoM drift 0.6 um, base
         turned by up to 35 deg. -->
    <!-- right leg -->
    <general name="RHipSag" joint="RHipSag" class="servo_heavy" ctrlrange="-1.9199 0.7854"/>
    <general name="RHipLat" joint="RHipLat" class="servo_heavy" ctrlrange="-1.0472 0.4363"/>
    <general name="RHipYaw" joint="RHipYaw" class="servo_mid" ctrlrange="-0.8727 0.8727"/>
    <general name="RKneeSag" joint="RKneeSag" class="servo_heavy" ctrlrange="-0.1745 1.9199"/>
    <general name="RAnkLat" joint="RAnkLat" class="servo_light" ctrlrange="-0.6109 0.6109"/>
    <general name="RAnkSag" joint="RAnkSag" class="servo_light" ctrlrange="-1.2217 1.2217"/>
    <!-- left leg -->
    <general name="LHipSag" joint="LHipSag" class="servo_heavy" ctrlrange="-1.9199 0.7854"/>
    <general name="LHipLat" joint="LHipLat" class="servo_heavy" ctrlrange="-0.4363 1.0472"/>
    <general name="LHipYaw" joint="LHipYaw" class="servo_mid" ctrlrange="-0.8727 0.8727"/>
    <general name="LKneeSag" joint="LKneeSag" class="servo_heavy" ctrlrange="-0.1745 1.9199"/>
    <general name="LAnkLat" joint="LAnkLat" class="servo_light" ctrlrange="-0.6109 0.6109"/>
    <general name="LAnkSag" joint="LAnkSag" class="servo_light" ctrlrange="-1.2217 1.2217"/>
    <!-- waist -->
    <general name="WaistLat" joint="WaistLat" class="servo_heavy" ctrlrange="-0.5236 0.5235"/>
    <general name="WaistSag" joint="WaistSag" class="servo_heavy" ctrlrange="-0.3491 0.8727"/>
    <general name="WaistYaw" joint="WaistYaw" class="servo_heavy" ctrlrange="-0.78 0.78"/>
    <!-- right arm -->
    <general name="RShSag" joint="RShSag" class="servo_heavy" ctrlrange="-3.4034 1.6581"/>
    <general name="RShLat" joint="RShLat" class="servo_heavy" ctrlrange="-2.094 0.31415"/>
    <general name="RShYaw" joint="RShYaw" class="servo_mid" ctrlrange="-1.5708 1.5708"/>
    <general name="RElbj" joint="RElbj" class="servo_mid" ctrlrange="-2.3562 0.0"/>
    <general name="RForearmPlate" joint="RForearmPlate" class="servo_light" ctrlrange="-1.5708 1.5708"/>
    <general name="RWrj1" joint="RWrj1" class="servo_light" ctrlrange="-0.524 0.524"/>
    <general name="RWrj2" joint="RWrj2" class="servo_light" ctrlrange="-1.395 0.785375"/>
    <!-- left arm -->
    <general name="LShSag" joint="LShSag" class="servo_heavy" ctrlrange="-3.4034 1.6581"/>
    <general name="LShLat" joint="LShLat" class="servo_heavy" ctrlrange="-0.31415 2.094"/>
    <general name="LShYaw" joint="LShYaw" class="servo_mid" ctrlrange="-1.5708 1.5708"/>
    <general name="LElbj" joint="LElbj" class="servo_mid" ctrlrange="-2.3562 0.0"/>
    <general name="LForearmPlate" joint="LForearmPlate" class="servo_light" ctrlrange="-1.5708 1.5708"/>
    <general name="LWrj1" joint="LWrj1" class="servo_light" ctrlrange="-0.524 0.524"/>
    <general name="LWrj2" joint="LWrj2" class="servo_light" ctrlrange="-0.785375 1.395"/>
  </actuator>
</mujoco>

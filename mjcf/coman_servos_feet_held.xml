<!-- COMAN's position servos with the feet held (included by space_vehicle_feet_held.xml). -->
<mujoco model="coman_servos_feet_held">
  <actuator>
    <!-- As coman_servos.xml, but with the feet welded to the cabin the legs and waist carry the
         whole upper body: with the free-flight gains the ankles (kp 4.5) let the robot sway about
         its feet with a period of a few seconds. Legs kp 1000 / kv 10, waist kp 1000 / kv 20
         (stable with RK4 at 1 ms only when the feet are held: in free flight their apparent
         inertia is too small); arms unchanged. With the 0.3 rad sine test on waist and arms,
         leg errors stay below 0.012 rad and waist errors below 0.024 rad. -->
    <!-- right leg -->
    <general name="RHipSag" joint="RHipSag" class="servo_heavy" gainprm="1000" biasprm="0 -1000 -10" ctrlrange="-1.9199 0.7854"/>
    <general name="RHipLat" joint="RHipLat" class="servo_heavy" gainprm="1000" biasprm="0 -1000 -10" ctrlrange="-1.0472 0.4363"/>
    <general name="RHipYaw" joint="RHipYaw" class="servo_heavy" gainprm="1000" biasprm="0 -1000 -10" ctrlrange="-0.8727 0.8727"/>
    <general name="RKneeSag" joint="RKneeSag" class="servo_heavy" gainprm="1000" biasprm="0 -1000 -10" ctrlrange="-0.1745 1.9199"/>
    <general name="RAnkLat" joint="RAnkLat" class="servo_heavy" gainprm="1000" biasprm="0 -1000 -10" ctrlrange="-0.6109 0.6109"/>
    <general name="RAnkSag" joint="RAnkSag" class="servo_heavy" gainprm="1000" biasprm="0 -1000 -10" ctrlrange="-1.2217 1.2217"/>
    <!-- left leg -->
    <general name="LHipSag" joint="LHipSag" class="servo_heavy" gainprm="1000" biasprm="0 -1000 -10" ctrlrange="-1.9199 0.7854"/>
    <general name="LHipLat" joint="LHipLat" class="servo_heavy" gainprm="1000" biasprm="0 -1000 -10" ctrlrange="-0.4363 1.0472"/>
    <general name="LHipYaw" joint="LHipYaw" class="servo_heavy" gainprm="1000" biasprm="0 -1000 -10" ctrlrange="-0.8727 0.8727"/>
    <general name="LKneeSag" joint="LKneeSag" class="servo_heavy" gainprm="1000" biasprm="0 -1000 -10" ctrlrange="-0.1745 1.9199"/>
    <general name="LAnkLat" joint="LAnkLat" class="servo_heavy" gainprm="1000" biasprm="0 -1000 -10" ctrlrange="-0.6109 0.6109"/>
    <general name="LAnkSag" joint="LAnkSag" class="servo_heavy" gainprm="1000" biasprm="0 -1000 -10" ctrlrange="-1.2217 1.2217"/>
    <!-- waist -->
    <general name="WaistLat" joint="WaistLat" class="servo_heavy" gainprm="1000" biasprm="0 -1000 -20" ctrlrange="-0.5236 0.5235"/>
    <general name="WaistSag" joint="WaistSag" class="servo_heavy" gainprm="1000" biasprm="0 -1000 -20" ctrlrange="-0.3491 0.8727"/>
    <general name="WaistYaw" joint="WaistYaw" class="servo_heavy" gainprm="1000" biasprm="0 -1000 -20" ctrlrange="-0.78 0.78"/>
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

<!-- The space_vehicle.xml scene with both feet held by a foot restraint: each foot is welded
     to the cabin (world) at its pose in the keyframe "initial". Start with
     mj_resetDataKeyframe(model, data, key "initial"); the welds are then satisfied exactly
     (residual ~1e-10), so nothing jumps at start.

     relpose is given explicitly (pos, quat w x y z of the foot in the world), because without
     it MuJoCo 2.2 takes the weld's reference pose from qpos0 (all joints 0), not from the
     keyframe. If the keyframe changes, recompute these poses (data.xpos/xquat of LFoot and
     RFoot after mj_resetDataKeyframe + mj_forward).

     Servo gains: coman_servos_feet_held.xml (stiffer legs and waist; see there). -->
<mujoco model="space_vehicle_feet_held">
  <compiler angle="radian" inertiafromgeom="false"/>

  <!-- RK4 at 1 ms: in free flight the only check on the physics is momentum conservation,
       and MuJoCo's Euler step lets total momentum drift by ~1e-2 N s in the 0.3 rad / 0.5 Hz
       all-joint sine test (CoM 0.5 mm in 5 s), while RK4 keeps it below 1e-5 N s (CoM < 1 um).
       RK4 error grows ~ (omega dt)^4 with the servo frequency omega, hence the soft servos in
       coman_servos.xml (fastest coupled mode ~90 rad/s, omega dt ~ 0.09). Figures there. -->
  <option gravity="0 0 0" integrator="RK4" timestep="0.001"/>

  <visual>
    <!-- offscreen buffer for the 640x480 camera images (and 2x for external views) -->
    <global offwidth="1280" offheight="960"/>
    <!-- no multisampling: ~2x cheaper frames; --render-quality high supersamples instead -->
    <quality offsamples="0"/>
  </visual>

  <!-- robot first, so that Waist is body 1 and its free joint is qpos[0..7) -->
  <include file="coman.xml"/>
  <include file="coman_servos_feet_held.xml"/>
  <include file="cabin.xml"/>

  <include file="initial_posture.xml"/>
  <equality>
    <weld name="foot_restraint_left" body1="world" body2="LFoot"
          relpose="0.092410411 0.114707291 -0.426996628  0.993213695 0.041777326 -0.099653770 0.043015545"/>
    <weld name="foot_restraint_right" body1="world" body2="RFoot"
          relpose="0.092410411 -0.114469291 -0.426996628  0.993213695 -0.041777326 -0.099653770 -0.043015545"/>
  </equality>
</mujoco>

<!-- COMAN floating in a space-vehicle cabin: zero gravity, no contact with the cabin,
     on-board Xtion camera ("xtion") looking at a four-dot pattern ("pattern", sites dot0..dot3).
     Start with mj_resetDataKeyframe(model, data, key "initial"). -->
<mujoco model="space_vehicle">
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
  <include file="coman_servos.xml"/>
  <include file="cabin.xml"/>

  <include file="initial_posture.xml"/>
</mujoco>

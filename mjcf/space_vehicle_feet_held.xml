<!-- The space_vehicle.xml scene with both feet held by a foot restraint: each foot is welded
     to the cabin (world) at its pose in the keyframe "initial". Start with
     mj_resetDataKeyframe(model, data, key "initial"); the welds are then satisfied exactly
     (residual ~1e-10), so nothing jumps at start.

     relpose is given explicitly (pos, quat w x y z of the foot in the world), because without
     it MuJoCo 2.2 takes the weld's reference pose from qpos0 (all joints 0), not from the
     keyframe. If the keyframe changes, recompute these poses (data.xpos/xquat of LFoot and
     RFoot after mj_resetDataKeyframe + mj_forward).

     Servo caveat: the gains in coman.xml are tuned for free flight. With the feet held, the legs
     and waist carry the upper body and are too soft: driving only waist and arms with the
     0.3 rad / 0.5 Hz sine test bends the ankles by up to 0.17 rad, with waist errors up to
     0.14 rad. Stable here (RK4, 1 ms) and much tighter (legs 0.012, waist 0.024 rad):
     kp 1000 / kv 10 on all 12 leg joints and kp 1000 / kv 20 on the 3 waist joints, arms
     unchanged. Those gains are unstable in free flight, and MJCF cannot override the included
     classes, so set them at load time (actuator_gainprm[0] = kp, actuator_biasprm[1] = -kp,
     actuator_biasprm[2] = -kv). -->
<mujoco model="space_vehicle_feet_held">
  <include file="space_vehicle.xml"/>

  <equality>
    <weld name="foot_restraint_left" body1="world" body2="LFoot"
          relpose="0.092410411 0.114707291 -0.426996628  0.993213695 0.041777326 -0.099653770 0.043015545"/>
    <weld name="foot_restraint_right" body1="world" body2="RFoot"
          relpose="0.092410411 -0.114469291 -0.426996628  0.993213695 -0.041777326 -0.099653770 -0.043015545"/>
  </equality>
</mujoco>

<!-- COMAN humanoid (IIT), 29 DoF, for floating-base simulation (no gravity, no ground).

     Kinematics and inertia are the public COMAN figures (iit-coman-ros-pkg, coman.urdf with
     forearms, SoftHands and the Xtion camera staff): body names = URDF link names, joint names,
     axes, origins and ranges as in the URDF, except WaistYaw limited to +-0.78 rad (as in the
     paper). All URDF joint origins have rpy = 0, so every body frame is parallel to its parent's
     at zero joint angles (x forward, y left, z up).

     Fixed links that carry mass are merged into their parents (mass, CoM, and inertia via the
     parallel-axis theorem): Xtion_body + Xtion_cam_body -> DWYTorso, RSoftHand -> RWrMot3,
     LSoftHand -> LWrMot3, imu_link -> Waist. Total mass 32.053860196 kg. Merged, the torso inertia
     is valid (principal 0.0269 0.1177 0.1226 kg m^2), so no correction of the Xtion_body figures is
     needed. The forearm/wrist inertias are the source's placeholders, used as given.

     Geometry (capsules/boxes) is only for looks and self-collision; inertiafromgeom="false" keeps
     it out of the dynamics. No armature: MuJoCo's subtree momentum (the ground truth) ignores it.
     No joint damping: servo damping is in the actuators, which the scene includes with the
     gains that suit it: coman_servos.xml (free flight) or coman_servos_feet_held.xml.

     Joint order in qpos/qvel (after the Waist free joint): right leg, left leg, waist, right arm,
     left arm (see initial_posture.xml); the actuators follow the same order.
     Include from a scene that sets gravity 0; the keyframe "initial" (posture + start pose) is in
     initial_posture.xml, included by the scenes, because the start pose is a scene choice. -->
<mujoco model="coman">
  <compiler angle="radian" inertiafromgeom="false"/>

  <default>
    <default class="coman">
      <joint type="hinge" limited="true" damping="0" armature="0" frictionloss="0"/>
      <!-- robot geoms collide with each other (contype/conaffinity 1); cabin geoms use 0/0.
           Geom mass is irrelevant (inertiafromgeom="false").
           Self-collisions are detected and reported (MuJoCo lists every interpenetrating pair)
           but exert no force: margin 0 and gap 10 m make each contact "in the gap", never
           active. This is the paper's setting: Gazebo does not collide a model's links with
           each other unless self_collide is set, and the paper saw its collisions in the
           images. floatsim's `self_collision = "physical"` sets the gap to 0 at load time so
           that the links push each other. -->
      <geom contype="1" conaffinity="1" condim="3" margin="0" gap="10" material="coman_white"/>
      <site size="0.005" rgba="1 0 0 0.5" group="3"/>
      <!-- decorative motor housings, hidden inside their neighbours: no collision -->
      <default class="coman_visual">
        <geom contype="0" conaffinity="0"/>
      </default>
    </default>
    <!-- Position servos (PD): force = kp (ctrl - q) - kv qdot, via an affine bias.
         Gains and their test: coman_servos.xml. -->
    <default class="servo_heavy">
      <general ctrllimited="true" biastype="affine" gainprm="75" biasprm="0 -75 -1.5"/>
    </default>
    <default class="servo_mid">
      <general ctrllimited="true" biastype="affine" gainprm="30" biasprm="0 -30 -0.6"/>
    </default>
    <default class="servo_light">
      <general ctrllimited="true" biastype="affine" gainprm="4.5" biasprm="0 -4.5 -0.09"/>
    </default>
  </default>

  <asset>
    <!-- never green: green is reserved for the visual pattern's dots -->
    <material name="coman_white" rgba="0.88 0.88 0.86 1" specular="0.3"/>
    <material name="coman_dark" rgba="0.22 0.22 0.25 1" specular="0.2"/>
    <material name="coman_orange" rgba="0.95 0.45 0.1 1" specular="0.3"/>
    <material name="coman_black" rgba="0.05 0.05 0.06 1" specular="0.5"/>
  </asset>

  <worldbody>
    <!-- Waist = pelvis (URDF base_link is identity-fixed to it); free-floating root -->
    <body name="Waist" childclass="coman">
      <freejoint name="Waist"/>
      <!-- merged fixed links: Waist + imu_link -->
      <inertial pos="-0.0266430066 -0.000616499832 0.0525846426" mass="1.8108695" fullinertia="0.00510542373 0.00626406386 0.00247384749 -5.99912046e-05 0.00168813894 1.669217e-05"/>
      <!-- pelvis -->
      <geom name="pelvis" type="box" pos="-0.025 0 0.045" size="0.07 0.1 0.045" material="coman_dark"/>
      <body name="RHipMot" pos="0 -0.023 0">
        <joint name="RHipSag" axis="0 1 0" range="-1.9199 0.7854"/>
        <inertial pos="-0.0003269678 -0.023587321 -0.00026496509" mass="0.89258227" fullinertia="0.00047672294 0.0005458038 0.0005126859 -3.9936567e-06 -2.4802574e-06 -3.3389575e-06"/>
        <geom class="coman_visual" type="cylinder" fromto="0 0 0 0 -0.045 0" size="0.04" material="coman_orange"/>
        <body name="RThighUpLeg" pos="0 -0.0496 0">
          <joint name="RHipLat" axis="1 0 0" range="-1.0472 0.4363"/>
          <inertial pos="0.0012591632 -0.016896372 -0.058903336" mass="1.0246101" fullinertia="0.0009165719 0.00104849584 0.00068637197 -1.4449904e-06 -1.6685011e-05 2.5492874e-05"/>
          <geom type="capsule" fromto="0 0 -0.01 0 0 -0.1024" size="0.045" material="coman_white"/>
          <body name="RThighLowLeg" pos="0 0 -0.1024">
            <joint name="RHipYaw" axis="0 0 1" range="-0.8727 0.8727"/>
            <inertial pos="0.00098720058 0.00067037262 -0.075716843" mass="1.7001134" fullinertia="0.0038979546 0.0039360845 0.00090218711 1.7802399e-06 2.6403262e-05 4.522711e-05"/>
            <geom type="capsule" fromto="0 0 0 0 0 -0.1134" size="0.045" material="coman_white"/>
            <body name="RLowLeg" pos="0 0 -0.1234">
              <joint name="RKneeSag" axis="0 1 0" range="-0.1745 1.9199"/>
              <inertial pos="0.0024612666 -0.0053099614 -0.08598948" mass="1.4098179" fullinertia="0.0040604004 0.00400565285 0.0012414054 1.1227206e-05 1.2260973e-05 0.00051899176"/>
              <geom type="capsule" fromto="0 0 -0.02 0 0 -0.175" size="0.04" material="coman_white"/>
              <body name="RFootmot" pos="0 0 -0.201">
                <joint name="RAnkLat" axis="1 0 0" range="-0.6109 0.6109"/>
                <inertial pos="0.00088067281 -0.00092224881 0.00023038476" mass="0.72992131" fullinertia="0.00032034425 0.00036584358 0.00036065156 7.6346303e-06 2.5430158e-07 -3.6889276e-06"/>
                <geom class="coman_visual" type="cylinder" fromto="-0.035 0 0 0.035 0 0" size="0.03" material="coman_orange"/>
                <body name="RFoot" pos="0 0 0">
                  <joint name="RAnkSag" axis="0 1 0" range="-1.2217 1.2217"/>
                  <inertial pos="0.00969210464 -0.0090460227 -0.043062308" mass="0.66646684" fullinertia="0.0012944808 0.0015851846 0.0013326766 -9.2387693e-05 0.00020080105 0.00027599327"/>
                  <geom type="box" pos="0 0 -0.035" size="0.035 0.035 0.03" material="coman_dark"/>
                  <!-- sole: heel at x = -0.07, toe at 0.13, sole plane 0.09 below the ankle (URDF sole/toe frames) -->
                  <geom type="box" pos="0.03 0 -0.0775" size="0.1 0.05 0.0125" material="coman_dark"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="LHipMot" pos="0 0.023 0">
        <joint name="LHipSag" axis="0 1 0" range="-1.9199 0.7854"/>
        <inertial pos="-0.0003269678 0.023587321 -0.00026496509" mass="0.89258227" fullinertia="0.00047672294 0.0005458038 0.0005126859 3.9936567e-06 -2.4802574e-06 3.3389575e-06"/>
        <geom class="coman_visual" type="cylinder" fromto="0 0 0 0 0.045 0" size="0.04" material="coman_orange"/>
        <body name="LThighUpLeg" pos="0 0.0496 0">
          <joint name="LHipLat" axis="1 0 0" range="-0.4363 1.0472"/>
          <inertial pos="0.0012591632 0.016896372 -0.058903336" mass="1.0246101" fullinertia="0.0009165719 0.00104849584 0.00068637197 1.4449904e-06 -1.6685011e-05 -2.5492874e-05"/>
          <geom type="capsule" fromto="0 0 -0.01 0 0 -0.1024" size="0.045" material="coman_white"/>
          <body name="LThighLowLeg" pos="0 0 -0.1024">
            <joint name="LHipYaw" axis="0 0 1" range="-0.8727 0.8727"/>
            <inertial pos="0.00098720058 -0.00067037262 -0.075716843" mass="1.7001134" fullinertia="0.0038979546 0.0039360845 0.00090218711 -1.7802399e-06 2.6403262e-05 -4.522711e-05"/>
            <geom type="capsule" fromto="0 0 0 0 0 -0.1134" size="0.045" material="coman_white"/>
            <body name="LLowLeg" pos="0 0 -0.1234">
              <joint name="LKneeSag" axis="0 1 0" range="-0.1745 1.9199"/>
              <inertial pos="0.0024612666 0.0053099614 -0.085989484" mass="1.4098179" fullinertia="0.0040604004 0.00400565285 0.0012414054 -1.1227206e-05 1.2260973e-05 -0.00051899176"/>
              <geom type="capsule" fromto="0 0 -0.02 0 0 -0.175" size="0.04" material="coman_white"/>
              <body name="LFootmot" pos="0 0 -0.201">
                <joint name="LAnkLat" axis="1 0 0" range="-0.6109 0.6109"/>
                <inertial pos="0.00088067281 0.00092224881 0.00023038476" mass="0.72992131" fullinertia="0.00032034425 0.00036584358 0.00036065156 -7.6346303e-06 2.5430158e-07 3.6889276e-06"/>
                <geom class="coman_visual" type="cylinder" fromto="-0.035 0 0 0.035 0 0" size="0.03" material="coman_orange"/>
                <body name="LFoot" pos="0 0 0">
                  <joint name="LAnkSag" axis="0 1 0" range="-1.2217 1.2217"/>
                  <inertial pos="0.0096921046 0.0090460227 -0.043062308" mass="0.66646684" fullinertia="0.0012944808 0.0015851846 0.0013326766 9.2387693e-05 0.00020080105 -0.00027599327"/>
                  <geom type="box" pos="0 0 -0.035" size="0.035 0.035 0.03" material="coman_dark"/>
                  <!-- sole: heel at x = -0.07, toe at 0.13, sole plane 0.09 below the ankle (URDF sole/toe frames) -->
                  <geom type="box" pos="0.03 0 -0.0775" size="0.1 0.05 0.0125" material="coman_dark"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="DWL" pos="0.020281504 0 0.11912053">
        <joint name="WaistLat" axis="0.93969262078 0 0.34202014332" range="-0.5236 0.5235"/>
        <inertial pos="0.00042999707 -0.0097650317 0.033011157" mass="0.54588774" fullinertia="0.00097126578 0.00074686706 0.00062196235 -7.2101244e-07 1.1440119e-06 -0.00017450917"/>
        <geom class="coman_visual" type="cylinder" fromto="-0.03 0 0 0.03 0 0" size="0.035" material="coman_orange"/>
        <body name="DWS" pos="0 0 0">
          <joint name="WaistSag" axis="0 1 0" range="-0.3491 0.8727"/>
          <inertial pos="-0.0021273416 0.0033575235 -0.0010076896" mass="0.75398402" fullinertia="0.00034093348 0.00039581916 0.00037449753 -6.2120042e-06 -1.3863473e-06 1.443019e-06"/>
          <geom class="coman_visual" type="cylinder" fromto="0 -0.04 0 0 0.04 0" size="0.03" material="coman_dark"/>
          <body name="DWYTorso" pos="0 0 0.04749999">
            <joint name="WaistYaw" axis="0 0 1" range="-0.78 0.78"/>
            <!-- merged fixed links: DWYTorso + Xtion_body + Xtion_cam_body -->
            <inertial pos="-0.028128043 1.67340862e-05 0.147670754" mass="6.9517175" fullinertia="0.11861903 0.117742916 0.0308824531 -8.59854537e-06 -0.0191304195 1.17175122e-05"/>
            <!-- chest -->
            <geom name="chest" type="box" pos="-0.03 0 0.135" size="0.075 0.095 0.115" material="coman_white"/>
            <!-- head (COMAN has a short neck block; the Xtion sits on a staff above it) -->
            <geom name="head" type="box" pos="-0.02 0 0.285" size="0.045 0.06 0.035" material="coman_dark"/>
            <geom name="xtion_staff" type="capsule" fromto="0.03 0 0.32 0.04 0 0.565" size="0.012" material="coman_dark"/>
            <!-- Xtion housing: its front face (x = 0.0695) is just behind the lens (x = 0.071) -->
            <geom name="xtion_box" type="box" pos="0.052 0 0.591" size="0.0175 0.09 0.02" material="coman_black"/>
            <!-- Xtion RGB camera, rigid in the torso at the URDF camera_link pose:
                 DWYTorso -> Xtion_body (identity) -> Xtion_cam_body (xyz 0.071 0 0.591)
                 -> camera_link (rpy -1.57 0 -1.57, an optical frame: z = line of sight, x right, y down),
                 then turned by pi about its x axis because a MuJoCo camera looks along -z with y up.
                 Looks along the torso's +x; the URDF's -1.57 (not -pi/2) tilts it by 0.8 mrad, kept as given. -->
            <camera name="xtion" pos="0.071 0 0.591" quat="0.499999841 0.500398163 -0.499999841 -0.499601837" fovy="45"/>
            <site name="xtion_optical" pos="0.071 0 0.591" quat="0.499999841 0.500398163 -0.499999841 -0.499601837"/>
            <body name="RShp" pos="-0.014976504 -0.0825 0.15770847">
              <joint name="RShSag" axis="0 1 0" range="-3.4034 1.6581"/>
              <inertial pos="0.0099500565 -0.038682024 0.00016446924" mass="0.56782202" fullinertia="0.00078337456 0.00063399921 0.001008054 0.00019035768 -3.0037676e-06 4.3840774e-06"/>
              <geom type="capsule" fromto="0 -0.005 0 0 -0.03 0" size="0.035" material="coman_dark"/>
              <body name="RShr" pos="0 -0.0733 0">
                <joint name="RShLat" axis="1 0 0" range="-2.094 0.31415"/>
                <inertial pos="-0.0038936743 2.2022151e-06 -0.0048616005" mass="0.77683752" fullinertia="0.00045812904 0.00043089204 0.00034174855 -2.4111086e-07 9.2521185e-06 -4.721695e-07"/>
                <geom type="sphere" size="0.045" material="coman_orange"/>
                <body name="RShy" pos="0 0 -0.04480847">
                  <joint name="RShYaw" axis="0 0 1" range="-1.5708 1.5708"/>
                  <inertial pos="0.0022714213 -0.0071091517 -0.057455221" mass="1.0462304" fullinertia="0.0030934574 0.0029181573 0.00080830389 6.6702837e-05 0.00030222291 -0.00052663661"/>
                  <geom type="capsule" fromto="0 0 0 0.015 0 -0.12" size="0.038" material="coman_white"/>
                  <body name="RElb" pos="0.015 0 -0.13519153">
                    <joint name="RElbj" axis="0 1 0" range="-2.3562 0.0"/>
                    <inertial pos="-0.00065553403 -0.00093464748 -0.00093101289" mass="0.63306933" fullinertia="0.00022599075 0.00027781302 0.00021878992 -2.637647e-07 -9.8007285e-06 -2.0435288e-06"/>
                    <geom type="capsule" fromto="0 0 0 -0.015 0 -0.1" size="0.035" material="coman_orange"/>
                    <body name="RForearm" pos="-0.015 0 -0.1078">
                      <joint name="RForearmPlate" axis="0 0 1" range="-1.5708 1.5708"/>
                      <inertial pos="0 0 -0.0282" mass="0.93351655" fullinertia="0.001 0.001 0.001 0 0 0"/>
                      <geom type="capsule" fromto="0 0 0 0 0 -0.075" size="0.03" material="coman_white"/>
                      <body name="RWrMot2" pos="0 0 -0.08688">
                        <joint name="RWrj1" axis="0 1 0" range="-0.524 0.524"/>
                        <inertial pos="0 0 0" mass="0.26070556" fullinertia="0.000132 0.000132 5.213e-05 0 0 0"/>
                        <geom class="coman_visual" type="sphere" size="0.025" material="coman_dark"/>
                        <body name="RWrMot3" pos="0 0 0">
                          <joint name="RWrj2" axis="1 0 0" range="-1.395 0.785375"/>
                          <!-- merged fixed links: RWrMot3 + RSoftHand -->
                          <inertial pos="0 0 -0.0593207741" mass="0.354007518" fullinertia="0.00124586374 0.00124586374 0.0010216 0 0 0"/>
                          <!-- SoftHand: palm in the x-z plane, centred 0.07 below the wrist (URDF hand frames) -->
                          <geom type="box" pos="0 0 -0.07" size="0.045 0.016 0.05" material="coman_orange"/>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
            <body name="LShp" pos="-0.014976504 0.0825 0.15770847">
              <joint name="LShSag" axis="0 1 0" range="-3.4034 1.6581"/>
              <inertial pos="0.0099500565 0.038682024 0.00016446924" mass="0.56782202" fullinertia="0.00078337456 0.00063399921 0.001008054 -0.00019035768 -3.0037676e-06 -4.3840774e-06"/>
              <geom type="capsule" fromto="0 0.005 0 0 0.03 0" size="0.035" material="coman_dark"/>
              <body name="LShr" pos="0 0.0733 0">
                <joint name="LShLat" axis="1 0 0" range="-0.31415 2.094"/>
                <inertial pos="-0.0038936743 -2.2022151e-06 -0.0048616005" mass="0.77683752" fullinertia="0.00045812904 0.00043089204 0.00034174855 2.4111086e-07 9.2521185e-06 4.721695e-07"/>
                <geom type="sphere" size="0.045" material="coman_orange"/>
                <body name="LShy" pos="0 0 -0.04480847">
                  <joint name="LShYaw" axis="0 0 1" range="-1.5708 1.5708"/>
                  <inertial pos="0.0022714213 0.0071091517 -0.057455221" mass="1.0462304" fullinertia="0.0030934574 0.0029181573 0.00080830389 -6.6702837e-05 0.00030222291 0.00052663661"/>
                  <geom type="capsule" fromto="0 0 0 0.015 0 -0.12" size="0.038" material="coman_white"/>
                  <body name="LElb" pos="0.015 0 -0.13519153">
                    <joint name="LElbj" axis="0 1 0" range="-2.3562 0.0"/>
                    <inertial pos="-0.00065553403 0.00093464748 -0.00093101289" mass="0.63306933" fullinertia="0.00022599075 0.00027781302 0.00021878992 2.637647e-07 -9.8007285e-06 2.0435288e-06"/>
                    <geom type="capsule" fromto="0 0 0 -0.015 0 -0.1" size="0.035" material="coman_orange"/>
                    <body name="LForearm" pos="-0.015 0 -0.1078">
                      <joint name="LForearmPlate" axis="0 0 1" range="-1.5708 1.5708"/>
                      <inertial pos="0 0 -0.0282" mass="0.93351655" fullinertia="0.001 0.001 0.001 0 0 0"/>
                      <geom type="capsule" fromto="0 0 0 0 0 -0.075" size="0.03" material="coman_white"/>
                      <body name="LWrMot2" pos="0 0 -0.08688">
                        <joint name="LWrj1" axis="0 1 0" range="-0.524 0.524"/>
                        <inertial pos="0 0 0" mass="0.26070556" fullinertia="0.000132 0.000132 5.213e-05 0 0 0"/>
                        <geom class="coman_visual" type="sphere" size="0.025" material="coman_dark"/>
                        <body name="LWrMot3" pos="0 0 0">
                          <joint name="LWrj2" axis="1 0 0" range="-0.785375 1.395"/>
                          <!-- merged fixed links: LWrMot3 + LSoftHand -->
                          <inertial pos="0 0 -0.0593207741" mass="0.354007518" fullinertia="0.00124586374 0.00124586374 0.0010216 0 0 0"/>
                          <!-- SoftHand: palm in the x-z plane, centred 0.07 below the wrist (URDF hand frames) -->
                          <geom type="box" pos="0 0 -0.07" size="0.045 0.016 0.05" material="coman_orange"/>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <!-- Robot geoms collide with each other (self-collision is detected); parent-child pairs are
         excluded by MuJoCo. Also excluded: bodies two joints apart around a compact joint
         cluster (hip, ankle, shoulder, wrist), whose geoms overlap in almost any posture.
         No contacts at zero angles or in the initial posture. Check: from the initial posture,
         RShSag -0.6, RShLat 0.3, RShYaw 1.2, RElbj -2.0 folds the right arm into the chest and
         gives contacts RShy-DWYTorso and RWrMot3-DWYTorso (hand into chest). -->
    <exclude body1="Waist" body2="RThighUpLeg"/>
    <exclude body1="Waist" body2="LThighUpLeg"/>
    <exclude body1="RLowLeg" body2="RFoot"/>
    <exclude body1="LLowLeg" body2="LFoot"/>
    <exclude body1="RShp" body2="RShy"/>
    <exclude body1="LShp" body2="LShy"/>
    <exclude body1="RForearm" body2="RWrMot3"/>
    <exclude body1="LForearm" body2="LWrMot3"/>
  </contact>

</mujoco>

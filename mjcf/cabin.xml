<!-- Space-vehicle cabin and the visual pattern, shared by space_vehicle.xml and
     space_vehicle_feet_held.xml (included from space_vehicle.xml).

     World frame: origin at the cabin centre, z up. The robot floats with its CoM at the
     origin, facing +x. Interior 4 m (x) x 4 m (y) x 3 m (z). No cabin or pattern geom
     collides with anything (contype = conaffinity = 0): the robot never touches the cabin. -->
<mujoco model="cabin">
  <default>
    <default class="cabin">
      <geom type="box" contype="0" conaffinity="0" material="cabin_wall"/>
    </default>
    <default class="pattern">
      <geom contype="0" conaffinity="0"/>
      <site size="0.005" rgba="1 0 0 0.5" group="3"/>
    </default>
  </default>

  <asset>
    <texture name="cabin_floor" type="2d" builtin="checker" rgb1="0.62 0.62 0.64" rgb2="0.72 0.72 0.74"
             width="256" height="256"/>
    <material name="cabin_floor" texture="cabin_floor" texrepeat="8 8" specular="0.1"/>
    <material name="cabin_wall" rgba="0.86 0.86 0.88 1" specular="0.1"/>
    <material name="pattern_panel" rgba="0.97 0.97 0.97 1" specular="0"/>
    <!-- the only green in the scene: the four dots the camera tracks -->
    <material name="pattern_dot" rgba="0.1 0.8 0.1 1" specular="0" shininess="0"/>
  </asset>

  <worldbody>
    <!-- lights without shadows (shadows cost ~5x per offscreen frame) -->
    <light name="ceiling_fwd" pos="1 0 1.4" dir="0 0 -1" diffuse="0.45 0.45 0.45" castshadow="false"/>
    <light name="ceiling_aft" pos="-1 0 1.4" dir="0 0 -1" diffuse="0.45 0.45 0.45" castshadow="false"/>

    <!-- closed cabin: 5 cm thick boxes around the interior [-2,2] x [-2,2] x [-1.5,1.5] -->
    <geom name="floor" class="cabin" pos="0 0 -1.525" size="2.05 2.05 0.025" material="cabin_floor"/>
    <geom name="ceiling" class="cabin" pos="0 0 1.525" size="2.05 2.05 0.025"/>
    <geom name="wall_front" class="cabin" pos="2.025 0 0" size="0.025 2.05 1.5"/>
    <geom name="wall_back" class="cabin" pos="-2.025 0 0" size="0.025 2.05 1.5"/>
    <geom name="wall_left" class="cabin" pos="0 2.025 0" size="2 0.025 1.5"/>
    <geom name="wall_right" class="cabin" pos="0 -2.025 0" size="2 0.025 1.5"/>

    <!-- external views, aimed at the robot's CoM -->
    <camera name="cabin_side" pos="0.3 -1.9 0.4" mode="targetbodycom" target="Waist" fovy="60"/>
    <camera name="cabin_rear" pos="-1.9 -0.6 1.0" mode="targetbodycom" target="Waist" fovy="60"/>

    <!-- Visual pattern: four green dots at the corners of a 0.3 m square on a white panel,
         just in front of the front wall (panel corners >= 4 cm from it).
         Placement: the task turns the camera by 0.8 rad about the world vertical through the
         initial CoM (positive = counter-clockwise seen from above, towards +y). The pattern is
         centred on the half-way line of sight, i.e. the initial xtion view turned by 0.4 rad
         about that axis: 2 m in front of the half-way camera, at camera height
         (z = 0.670416), facing the camera (panel normal = local z, pointing back along that
         line of sight). Seen from the initial pose the dots lie at u = 20-123 px, v = 191-289
         (left side of a 640x480 image, fovy 45, f = 579.4 px); after the 0.8 rad turn at the
         mirror position u = 516-619.
         Local frame: x = right as seen by the camera, y = up, z = towards the camera.
         Sites: dot0 top-left, dot1 top-right, dot2 bottom-right, dot3 bottom-left (as seen). -->
    <body name="pattern" childclass="pattern" pos="1.849554 0.783837 0.670416" xyaxes="0.390151 -0.920751 0 0 0 1">
      <geom name="pattern_panel" type="box" pos="0 0 -0.005" size="0.25 0.25 0.005" material="pattern_panel"/>
      <!-- dots: 4.5 cm diameter discs (about 13 px at 2 m), 4 mm thick, on the panel face -->
      <geom name="dot0" type="cylinder" pos="-0.15 0.15 0.002" size="0.0225 0.002" material="pattern_dot"/>
      <geom name="dot1" type="cylinder" pos="0.15 0.15 0.002" size="0.0225 0.002" material="pattern_dot"/>
      <geom name="dot2" type="cylinder" pos="0.15 -0.15 0.002" size="0.0225 0.002" material="pattern_dot"/>
      <geom name="dot3" type="cylinder" pos="-0.15 -0.15 0.002" size="0.0225 0.002" material="pattern_dot"/>
      <site name="dot0" pos="-0.15 0.15 0.002"/>
      <site name="dot1" pos="0.15 0.15 0.002"/>
      <site name="dot2" pos="0.15 -0.15 0.002"/>
      <site name="dot3" pos="-0.15 -0.15 0.002"/>
    </body>
  </worldbody>
</mujoco>

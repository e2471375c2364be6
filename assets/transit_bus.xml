<!-- Seven-DOF transit bus of thesis Sec. 5.2.1 (Fig 5.1, Eq 5.1-5.6): sprung body (bounce,
     pitch, roll at its centre of gravity) and front and rear solid axles (bounce, roll).
     x forward, y left, z up; pitch is rotation about +y (nose down), roll about +x.
     Masses, inertias and geometry are set in code from roadsim.assets.vehicles
     (Table E-2); the suspension, tires and auxiliary torques are added there too. Sites:
     body_<corner> at the suspension attachment on the body (x = l_f or -l_r, y = d),
     axle_<corner> at the suspension on the axle (y = b), wheel_<corner> at the wheel
     centre, where the tire acts. Corners: fl, fr, rr, rl. Sensors acc_*: world-frame
     proper accelerations of the sprung mass, the axles and the spindles. -->
<mujoco model="transit_bus">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <body name="body" pos="0 0 1.2">
      <joint name="bounce" type="slide" axis="0 0 1"/>
      <joint name="pitch" type="hinge" axis="0 1 0"/>
      <joint name="roll" type="hinge" axis="1 0 0"/>
      <inertial pos="0 0 0" mass="15003" diaginertia="1498 599400 600000"/>
      <!-- visual only (contype 0, density 0; the inertia is the <inertial>): body above the wheels, windows -->
      <geom name="shell" type="box" size="6 1.25 1.1" pos="1.4 0 1.1" density="0" rgba="0.92 0.78 0.15 1"/>
      <geom name="windows_left" type="box" size="5.2 0.01 0.35" pos="1.8 1.255 1.55" density="0" rgba="0.2 0.3 0.4 1"/>
      <geom name="windows_right" type="box" size="5.2 0.01 0.35" pos="1.8 -1.255 1.55" density="0" rgba="0.2 0.3 0.4 1"/>
      <site name="cg" pos="0 0 0"/>
      <site name="body_fl" pos="4.525 1.0 -0.3"/>
      <site name="body_fr" pos="4.525 -1.186 -0.3"/>
      <site name="body_rr" pos="-1.675 -1.0 -0.3"/>
      <site name="body_rl" pos="-1.675 0.942 -0.3"/>
    </body>
    <body name="axle_front" pos="4.525 0 0.5">
      <joint name="front_bounce" type="slide" axis="0 0 1"/>
      <joint name="front_roll" type="hinge" axis="1 0 0"/>
      <inertial pos="0 0 0" mass="758" diaginertia="1033 100 1033"/>
      <geom type="capsule" fromto="0 -1.093 0 0 1.093 0" size="0.08" rgba="0.2 0.2 0.2 1"/>
      <geom name="tire_fl" type="cylinder" size="0.5 0.15" pos="0 1.193 0" euler="1.5708 0 0" density="0" rgba="0.08 0.08 0.08 1"/>
      <geom name="rim_fl" type="cylinder" size="0.28 0.152" pos="0 1.193 0" euler="1.5708 0 0" density="0" rgba="0.75 0.75 0.78 1"/>
      <geom name="tire_fr" type="cylinder" size="0.5 0.15" pos="0 -1.193 0" euler="1.5708 0 0" density="0" rgba="0.08 0.08 0.08 1"/>
      <geom name="rim_fr" type="cylinder" size="0.28 0.152" pos="0 -1.193 0" euler="1.5708 0 0" density="0" rgba="0.75 0.75 0.78 1"/>
      <site name="axle_front_center" pos="0 0 0"/>
      <site name="axle_fl" pos="0 1.093 0"/>
      <site name="axle_fr" pos="0 -1.093 0"/>
      <site name="wheel_fl" pos="0 1.093 0"/>
      <site name="wheel_fr" pos="0 -1.093 0"/>
    </body>
    <body name="axle_rear" pos="-1.675 0 0.5">
      <joint name="rear_bounce" type="slide" axis="0 0 1"/>
      <joint name="rear_roll" type="hinge" axis="1 0 0"/>
      <inertial pos="0 0 0" mass="1571" diaginertia="1070 100 1070"/>
      <geom type="capsule" fromto="0 -0.971 0 0 0.971 0" size="0.1" rgba="0.2 0.2 0.2 1"/>
      <geom name="tire_rr" type="cylinder" size="0.5 0.15" pos="0 -1.071 0" euler="1.5708 0 0" density="0" rgba="0.08 0.08 0.08 1"/>
      <geom name="rim_rr" type="cylinder" size="0.28 0.152" pos="0 -1.071 0" euler="1.5708 0 0" density="0" rgba="0.75 0.75 0.78 1"/>
      <geom name="tire_rl" type="cylinder" size="0.5 0.15" pos="0 1.071 0" euler="1.5708 0 0" density="0" rgba="0.08 0.08 0.08 1"/>
      <geom name="rim_rl" type="cylinder" size="0.28 0.152" pos="0 1.071 0" euler="1.5708 0 0" density="0" rgba="0.75 0.75 0.78 1"/>
      <site name="axle_rear_center" pos="0 0 0"/>
      <site name="axle_rr" pos="0 -0.971 0"/>
      <site name="axle_rl" pos="0 0.971 0"/>
      <site name="wheel_rr" pos="0 -0.971 0"/>
      <site name="wheel_rl" pos="0 0.971 0"/>
    </body>
  </worldbody>
  <sensor>
    <!-- world-frame proper accelerations a - g [m/s^2] (+g upward at rest, like an
         accelerometer): sprung mass, axles, spindles (Sec. 5.4.3) -->
    <framelinacc name="acc_body" objtype="site" objname="cg"/>
    <framepos name="pos_body" objtype="site" objname="cg"/>
    <framelinacc name="acc_axle_front" objtype="site" objname="axle_front_center"/>
    <framelinacc name="acc_axle_rear" objtype="site" objname="axle_rear_center"/>
    <framelinacc name="acc_spindle_fl" objtype="site" objname="wheel_fl"/>
    <framelinacc name="acc_spindle_fr" objtype="site" objname="wheel_fr"/>
    <framelinacc name="acc_spindle_rr" objtype="site" objname="wheel_rr"/>
    <framelinacc name="acc_spindle_rl" objtype="site" objname="wheel_rl"/>
    <!-- world-frame angular acceleration of the sprung mass [rad/s^2]: x roll, y pitch -->
    <frameangacc name="angacc_body" objtype="site" objname="cg"/>
  </sensor>
</mujoco>

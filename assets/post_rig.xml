<!-- Multi-post road simulator (thesis Ch. 5): the hall. roadsim.assets.four_poster adds one
     post per wheel of the vehicle (a vertical actuator whose piston carries a load plate),
     under the wheel, with its servo-actuator plugin (Table E-1) and the tires. Each
     post's joint post_<wheel> is its piston position x_p [m], 0 at mid-stroke; the site
     plate_<wheel> is the top of its load plate, where a tire stands (wheel names in lower
     case: fl, fr, ml, mr, rl, rr). -->
<mujoco model="four_poster">
  <compiler angle="radian" autolimits="true"/>
  <!-- solver PGS: the constraints are the pistons' stiction rows (joint frictionloss,
       roadsim.hydraulics.friction), one per decoupled joint, so the Delassus matrix is
       diagonal and one projected Gauss-Seidel sweep is the exact solution; MuJoCo's default
       Newton solver reaches the same forces at ~0.3 us more per step (roadsim bench) -->
  <option timestep="2e-4" integrator="Euler" gravity="0 0 -9.81" solver="PGS"/>
  <visual>
    <global offwidth="1920" offheight="1080"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5"/>
  </visual>
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <!-- no shadow: 4x the frame rate of software (llvmpipe) EGL rendering -->
    <light pos="0 -12 8" dir="0 1 -0.6" castshadow="false"/>
    <geom name="floor" type="plane" size="12 6 0.1" pos="1.4 0 -0.6" rgba="0.5 0.5 0.55 1"/>
  </worldbody>
</mujoco>

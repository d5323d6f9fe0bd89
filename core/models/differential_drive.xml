<!--
  The real robot of engine `mujoco` (docs/spec/PLANT.md, "Engine mujoco"), an MJCF template for
  MuJoCo 2.2.2. The build embeds this file into the core library (core/CMakeLists.txt) and
  MujocoEngine (core/src/plant/mujoco_engine.cpp) fills each placeholder (a name in braces) with the real robot's
  values and plant.mujoco's settings, then loads it once from memory. Nothing reads it at run time.

  Frames: x forward, y to the left, z up. The chassis body's origin is the centre of the wheel
  axle, which is also its centre of mass, resting at height wheel_radius above the floor.

  Placeholders (SI units):
    timestep, integrator          plant.mujoco.timestep, "Euler" or "RK4"
    friction                      plant.mujoco.friction, tyre-floor sliding friction mu
    x, y, z, qw, qz               the initial pose: axle centre at (x, y, wheel_radius), yaw as a quaternion
    chassis_mass                  mass - 2 wheel_mass
    chassis_inertia               inertia - 2 (wheel_mass wheel_radius^2 / 4 + wheel_mass (track_width/2)^2):
                                  the yaw inertia that, with the wheels', makes the robot's `inertia`
    wheel_mass, wheel_radius      each wheel: a thin disc about the axle (spin m r^2/2, diametral m r^2/4)
    wheel_spin, wheel_diametral   its principal inertias
    half_track                    track_width / 2
    caster_x, caster_z, caster_radius
                                  the casters: spheres of wheel_radius/2 at x = +-track_width/2, their
                                  lowest point on the floor when the chassis is level at axle height
-->
<mujoco model="cdnc differential drive">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="{timestep}" integrator="{integrator}" gravity="0 0 -9.81"/>

  <worldbody>
    <!-- Only the robot's geoms (contype 1) meet the floor (conaffinity 1); the robot's own geoms
         never collide with each other. -->
    <geom name="floor" type="plane" size="0 0 1" contype="0" conaffinity="1" condim="3"
          friction="{friction} 0.005 0.0001"/>

    <body name="chassis" pos="{x} {y} {z}" quat="{qw} 0 0 {qz}">
      <freejoint name="chassis"/>
      <!-- The chassis's share of the robot: centre of mass on the axle. Its roll and pitch
           inertias only matter for pitching, which the casters prevent. -->
      <inertial pos="0 0 0" mass="{chassis_mass}"
                diaginertia="{chassis_inertia} {chassis_inertia} {chassis_inertia}"/>
      <!-- A plate to look at; it touches nothing. -->
      <geom name="plate" type="box" size="{caster_x} {half_track} 0.005" contype="0" conaffinity="0"/>

      <!-- Frictionless casters: a contact takes the larger condim of its two geoms unless a
           priority decides, so condim="1" alone would still skid; the higher priority makes
           the caster's condim 1 and zero friction win against the floor. -->
      <geom name="caster_front" type="sphere" pos="{caster_x} 0 {caster_z}" size="{caster_radius}"
            contype="1" conaffinity="0" condim="1" priority="1" friction="0 0 0"/>
      <geom name="caster_back" type="sphere" pos="-{caster_x} 0 {caster_z}" size="{caster_radius}"
            contype="1" conaffinity="0" condim="1" priority="1" friction="0 0 0"/>

      <!-- Wheels: a sphere of the wheel's radius as the collision shape touches the floor at one
           point (a cylinder's two rim contacts scrub when the robot turns). -->
      <body name="right_wheel" pos="0 -{half_track} 0">
        <joint name="right" type="hinge" axis="0 1 0"/>
        <inertial pos="0 0 0" mass="{wheel_mass}"
                  diaginertia="{wheel_diametral} {wheel_spin} {wheel_diametral}"/>
        <geom name="right_tyre" type="sphere" size="{wheel_radius}" contype="1" conaffinity="0"
              condim="3" friction="{friction} 0.005 0.0001"/>
      </body>
      <body name="left_wheel" pos="0 {half_track} 0">
        <joint name="left" type="hinge" axis="0 1 0"/>
        <inertial pos="0 0 0" mass="{wheel_mass}"
                  diaginertia="{wheel_diametral} {wheel_spin} {wheel_diametral}"/>
        <geom name="left_tyre" type="sphere" size="{wheel_radius}" contype="1" conaffinity="0"
              condim="3" friction="{friction} 0.005 0.0001"/>
      </body>
    </body>
  </worldbody>

  <!-- The motors: ctrl is the applied torque [N m] about each axle, positive forward. -->
  <actuator>
    <motor name="right" joint="right" gear="1"/>
    <motor name="left" joint="left" gear="1"/>
  </actuator>
</mujoco>

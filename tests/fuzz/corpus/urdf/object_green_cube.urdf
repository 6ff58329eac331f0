<?xml version="1.0"?>
<!-- Green cube (paper, shown, not in Table II; size not given): 40 mm [EST].
     Object frame: origin at the centre, z pointing away from the palm when held; the AprilTag is
     on the face toward the palm. Mass and friction [EST]: 3D-printed plastic. -->
<robot name="green_cube" xmlns:ijpf="https://github.com/ijpf/ijpf/hand-description">
  <!-- Colour for rendering (URDF material; [EST] from the paper's photographs). -->
  <material name="green"><color rgba="0.15 0.65 0.25 1"/></material>
  <link name="green_cube">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="1.0667e-05" ixy="0" ixz="0" iyy="1.0667e-05" iyz="0" izz="1.0667e-05"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.04"/></geometry>
    </collision>
  </link>
  <!-- Pads on the upper fifth of the sides (5 mm below the top): the cube moves 12 mm per actuator
       rad there, 10 at the default quarter, 7 at mid-height (twin sweep). -->
  <ijpf:grasp contact_height="0.015"/>
  <!-- Torsional friction [EST] 0.3 mm: a hard plastic patch of about 0.4 mm radius (2/3 mu a).
       Higher values (2 mm) made the grasp stick and slip: Jacobians from +-0.01 and +-0.02 rad
       moves differed by 25 to 60% (twin sweep 2026-12-13). -->
  <!-- Friction [EST] 2.2 against the pads (Bullet multiplies it with the pads' 1.0): the Model
       O's fingertip pads are soft cast rubber on printed plastic. At 1.2 the grasps held still
       but broke after 2 to 5 mm of travel under Algorithm 2 (a 5.4 mm heart: 31 of 121 waypoints);
       at 2.2 the heart completes (twin sweep 2026-12-14). -->
  <ijpf:contact friction="2.2" spinning_friction="0.0003"/>
  <!-- Tag frame as the AprilTag library reports it: x right, y down, z into the tag (here the
       object's own axes); the POM is the tag centre unless pom_xyz says otherwise. -->
  <ijpf:pom tag_family="tag36h11" tag_id="7" tag_size="0.02" tag_xyz="0 0 -0.02" tag_rpy="0 0 0"/>
</robot>

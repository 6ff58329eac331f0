<?xml version="1.0"?>
<!-- Yellow pear, 60 x 38 mm (paper, star): 60 mm along x, a 38 mm body and a 28 mm neck. The tag centre (the POM) is 17 mm off the centre along the long axis (paper).
     Object frame: origin at the centre, z pointing away from the palm when held; the AprilTag is
     on the face toward the palm. Mass and friction [EST]: 3D-printed plastic. -->
<robot name="yellow_pear" xmlns:ijpf="https://github.com/ijpf/ijpf/hand-description">
  <!-- Colour for rendering (URDF material; [EST] from the paper's photographs). -->
  <material name="yellow"><color rgba="0.95 0.80 0.10 1"/></material>
  <link name="yellow_pear">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="9.6267e-06" ixy="0" ixz="0" iyy="1.6813e-05" iyz="0" izz="1.6813e-05"/>
    </inertial>
    <collision>
      <origin xyz="-0.011 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.019"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.016 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.014"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.0025 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.014" length="0.027"/></geometry>
    </collision>
  </link>
  <ijpf:grasp yaw="1.5707963267948966"/>  <!-- long axis toward the thumb -->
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
  <ijpf:pom tag_family="tag36h11" tag_id="5" tag_size="0.015" tag_xyz="0.017 0 -0.014" tag_rpy="0 0 0"/>
</robot>

<?xml version="1.0"?>
<!-- Brush (paper, brushing pattern; size not given): a 22 x 18 x 70 mm handle with a 30 x 30 x 25 mm head [EST]; held by the handle, tag on its end toward the palm.
     Object frame: origin at the centre, z pointing away from the palm when held; the AprilTag is
     on the face toward the palm. Mass and friction [EST]: 3D-printed plastic. -->
<robot name="brush" xmlns:ijpf="https://github.com/ijpf/ijpf/hand-description">
  <!-- Colour for rendering (URDF material; [EST] from the paper's photographs). -->
  <material name="brown"><color rgba="0.55 0.35 0.20 1"/></material>
  <link name="brush">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="3.2003e-05" ixy="0" ixz="0" iyy="3.2337e-05" iyz="0" izz="4.1733e-06"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.022 0.018 0.07"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.0475" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.025"/></geometry>
    </collision>
  </link>
  <ijpf:grasp yaw="1.5707963267948966" contact_height="0.015"/>  <!-- on the handle, below the head -->
  <!-- Torsional friction [EST] 1 mm: a contact patch of about 1.3 mm radius (2/3 mu a), the
       rubber-gripped handle. With the plastic objects' 0.3 mm the brush, held turned over, spins
       out of the grasp within 500 random moves (twin sweep 2026-12-13). -->
  <!-- Friction [EST] 2.2 against the pads (Bullet multiplies it with the pads' 1.0): the Model
       O's fingertip pads are soft cast rubber on printed plastic. At 1.2 the grasps held still
       but broke after 2 to 5 mm of travel under Algorithm 2 (a 5.4 mm heart: 31 of 121 waypoints);
       at 2.2 the heart completes (twin sweep 2026-12-14). -->
  <ijpf:contact friction="2.2" spinning_friction="0.001"/>
  <!-- Tag frame as the AprilTag library reports it: x right, y down, z into the tag (here the
       object's own axes); the POM is the tag centre unless pom_xyz says otherwise. -->
  <ijpf:pom tag_family="tag36h11" tag_id="6" tag_size="0.015" tag_xyz="0 0 -0.035" tag_rpy="0 0 0"/>
</robot>

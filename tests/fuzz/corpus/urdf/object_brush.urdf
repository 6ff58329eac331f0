<?xml version="1.0"?>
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
  <!-- On the handle, 25 mm below the head [EST]. -->
  <ijpf:grasp yaw="1.5707963267948966" contact_height="0.010"/>
  <!-- Torsional friction [EST] 0.5 mm: a contact patch of about 0.7 mm radius (2/3 mu a), the
       rubber-gripped handle. With the fingers' distal spring at 0.22 N m/rad (twin sweep
       2026-12-14, grasped 20 mm below the head): at 1 mm the grasp stuck and slipped, +-0.01 and
       +-0.02 rad moves answered 37% apart (the issue allows 25%); at 0.3 mm, 10% apart, but the
       brush came back 2.1 deg turned after 500 random moves (allowed: 2); at 0.5 mm, 25 mm below
       the head, 10 to 13% apart and back within 1.0 deg, palm up or turned over. -->
  <!-- Friction [EST] 2.2 against the pads (Bullet multiplies it with the pads' 1.0): the Model
       O's fingertip pads are soft cast rubber on printed plastic. At 1.2 the grasps held still
       but broke after 2 to 5 mm of travel under Algorithm 2 (a 5.4 mm heart: 31 of 121 waypoints);
       at 2.2 the heart completes (twin sweep 2026-12-14). -->
  <ijpf:contact friction="2.2" spinning_friction="0.0005"/>
  <!-- Tag frame as the AprilTag library reports it: x right, y down, z into the tag (here the
       object's own axes); the POM is the tag centre unless pom_xyz says otherwise. -->
  <ijpf:pom tag_family="tag36h11" tag_id="6" tag_size="0.015" tag_xyz="0 0 -0.035" tag_rpy="0 0 0"/>
</robot>

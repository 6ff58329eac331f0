<?xml version="1.0"?>
<!-- Yellow pear, 60 x 38 mm (paper, star): a pear outline 60 mm long and 38 mm wide in the palm
     plane, extruded 40 mm away from the palm [EST: the paper gives the outline only; 40 mm as
     its blue oval and red hexagon, which are also outlines, 32 x 45 x 40 and 37 x 42 x 40]. A
     38 mm body and a 28 mm neck, centres 27 mm apart along x. The tag centre (the POM) is 17 mm off the
     centre along the long axis (paper), on the flat face toward the palm under the neck.
     Object frame: origin at the centre of the 60 mm length, z pointing away from the palm when
     held; the AprilTag is on the face toward the palm. Mass and friction [EST]: 3D-printed
     plastic (40 g in 69 cm3). Inertia about the centre of mass (1.6 mm toward the body),
     integrated over the outline. -->
<robot name="yellow_pear" xmlns:ijpf="https://github.com/ijpf/ijpf/hand-description">
  <!-- Colour for rendering (URDF material; [EST] from the paper's photographs). -->
  <material name="yellow"><color rgba="0.95 0.80 0.10 1"/></material>
  <link name="yellow_pear">
    <inertial>
      <origin xyz="-0.00157 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="8.5554e-06" ixy="0" ixz="0" iyy="1.5183e-05" iyz="0" izz="1.3072e-05"/>
    </inertial>
    <collision name="body">
      <origin xyz="-0.011 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.019" length="0.04"/></geometry>
    </collision>
    <collision name="neck">
      <origin xyz="0.016 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.014" length="0.04"/></geometry>
    </collision>
    <collision name="waist">
      <origin xyz="0.0025 0 0" rpy="0 0 0"/>
      <geometry><box size="0.027 0.028 0.04"/></geometry>
    </collision>
  </link>
  <!-- The waist box and the neck cylinder meet tangentially along the box's flat sides (|y| = 14
       mm at x = 16 mm), and the neck's inner half lies inside the box: their union is convex, a
       box with a round end. Simulated as one convex shape, a pad on the waist meets one surface
       and makes one contact manifold; as two shapes it made one with each, a third more contact
       rows than any other object's grasp (BENCHMARKS.md, "The pear's waist and neck as one
       convex shape"). The body cylinder is wider than the box (19 against 14 mm), so its union
       with the box is not convex and stays a shape of its own. -->
  <ijpf:convex_union collisions="waist neck"/>
  <!-- Placement [EST]: the long axis turned 0.6 rad (34 deg) from the palm's x axis, the neck
       between the right finger and the thumb. Twin sweep 2026-12-14 (`ijpf bench reach` with
       its 16-try search, and the 500-move hold test): along the thumb (1.57 rad) and at 1.0 or
       1.25 rad the pear tipped out of the 15 x 15 mm square in every try (at most 79, 129 and
       104 of 165 waypoints); across the fingers (0 rad) it crossed it but came back 6 mm and
       10 deg off after the 500 moves; 0.3 and 2.5 rad came back 2.0 deg turned; 0.6 rad holds,
       returns and crosses the square. -->
  <ijpf:grasp yaw="0.6"/>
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
  <ijpf:pom tag_family="tag36h11" tag_id="5" tag_size="0.015" tag_xyz="0.017 0 -0.020" tag_rpy="0 0 0"/>
</robot>

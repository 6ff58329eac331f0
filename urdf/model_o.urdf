<?xml version="1.0"?>
<!-- Yale OpenHand Model O, for the ijpf digital twin. Dimensions from ../shared/model-o.md:
     [CAD] measured from the published CAD files, [EST] estimates (parameters to tune against the
     real hand, not measurements). Units SI.

     Palm frame (the base link "palm"): origin at the centre of the palm's top face, z along the
     palm normal toward the grasped object, x toward the right finger's swivel, y toward the thumb.
     Each finger's frame: z along the straight finger, x the direction it curls toward.

     Tendon data is in ijpf:tendon elements (namespace below), which URDF tools ignore and ijpf's
     loader reads; see docs/hand-description.md. -->
<robot name="model_o" xmlns:ijpf="https://github.com/ijpf/ijpf/hand-description">
  <link name="palm">
    <inertial>
      <origin xyz="0 0 -0.02"/>
      <mass value="0.35"/>
      <inertia ixx="6.0e-4" ixy="0" ixz="0" iyy="4.0e-4" iyz="0" izz="8.0e-4"/>
    </inertial>
    <!-- Top plate 99.0 x 129.1 x 8.55 mm [CAD]; its top face is z = 0. -->
    <collision>
      <origin xyz="0 0 -0.004275"/>
      <geometry><box size="0.099 0.1291 0.00855"/></geometry>
    </collision>
  </link>

  <!-- In-palm camera (the paper's Logitech C920), looking along the palm normal. Its frame is the
       OpenCV camera frame: z forward (palm normal), x along palm x, y along palm y. Lens 5 mm
       below the palm face [EST]. -->
  <joint name="camera_mount" type="fixed">
    <parent link="palm"/>
    <child link="camera"/>
    <origin xyz="0 0 -0.005"/>
  </joint>
  <link name="camera"/>

  <!-- thumb finger -->
  <joint name="thumb_mount" type="fixed">
    <parent link="palm"/>
    <child link="thumb_base"/>
    <!-- Thumb mount at (0, +40) mm [CAD], curling toward -y (toward the two fingers). -->
    <origin xyz="0 0.040 0" rpy="0 0 -1.5707963267948966"/>
  </joint>
  <link name="thumb_base">
    <inertial>
      <origin xyz="0 0 0.0097"/>
      <mass value="0.01"/>
      <inertia ixx="5.8363e-07" ixy="0" ixz="0" iyy="5.2697e-07" iyz="0" izz="4.8333e-07"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.0097"/>
      <geometry><box size="0.016 0.018 0.0194"/></geometry>
    </collision>
  </link>
  <joint name="thumb_proximal" type="revolute">
    <parent link="thumb_base"/>
    <child link="thumb_proximal"/>
    <!-- Proximal pivot 19.4 mm above the mount flange [CAD]; positive angles curl the finger
         toward the palm centre (the finger frame's +x). -->
    <origin xyz="0 0 0.0194"/>
    <axis xyz="0 1 0"/>
    <!-- Proximal range [EST]: the stop that keeps the finger from leaning outward is not
         published (the gazebo model's -0.1 rad is a tuned value). At -0.1 the fingers holding a
         35 to 50 mm object stand nearly straight against it, and a finger the object tilts
         toward cannot give way: the POM went 2 to 8 mm from the grasp. At -0.35 (20 deg) with the
         softer distal spring below, every object crosses a 15 x 15 mm square (BENCHMARKS.md,
         twin sweep 2026-12-14). The same range on all three fingers. -->
    <limit lower="-0.35" upper="3.0" effort="10" velocity="10"/>
  </joint>
  <link name="thumb_proximal">
    <inertial>
      <!-- Mass [EST]: a 16 x 18 x 62.5 mm printed link, partly hollow. -->
      <origin xyz="0 0 0.03125"/>
      <mass value="0.015"/>
      <inertia ixx="5.2878e-06" ixy="0" ixz="0" iyy="5.2028e-06" iyz="0" izz="7.2500e-07"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.03125"/>
      <geometry><box size="0.016 0.018 0.0625"/></geometry>
    </collision>
  </link>
  <joint name="thumb_distal" type="revolute">
    <parent link="thumb_proximal"/>
    <child link="thumb_distal"/>
    <!-- Proximal link 62.5 mm pivot to pivot [CAD]. -->
    <origin xyz="0 0 0.0625"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="1.27" effort="10" velocity="10"/>
  </joint>
  <link name="thumb_distal">
    <inertial>
      <!-- Mass [EST]. -->
      <origin xyz="0 0 0.024"/>
      <mass value="0.01"/>
      <inertia ixx="2.0800e-06" ixy="0" ixz="0" iyy="2.0800e-06" iyz="0" izz="3.2000e-07"/>
    </inertial>
    <!-- A rounded pad: cylinder plus a sphere at the tip (48 mm pivot to fingertip [CAD],
         knuckle radius 9 mm [CAD]; 8 mm pad radius [EST]). -->
    <collision>
      <origin xyz="0 0 0.020"/>
      <geometry><cylinder radius="0.008" length="0.040"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.040"/>
      <geometry><sphere radius="0.008"/></geometry>
    </collision>
  </link>

  <!-- right finger -->
  <joint name="right_swivel" type="revolute">
    <parent link="palm"/>
    <child link="right_base"/>
    <!-- Swivel axis at (+26.0, -30.4) mm [CAD]. Angle psi = abduction: 0 lateral pinch (curling
         toward -x, at the other finger), pi/2 facing the thumb (curling toward +y). -->
    <origin xyz="0.026 -0.0304 0" rpy="0 0 3.141592653589793"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0" upper="1.5707963267948966" effort="5" velocity="5"/>
  </joint>
  <link name="right_base">
    <inertial>
      <origin xyz="0 0 0.0097"/>
      <mass value="0.01"/>
      <inertia ixx="5.8363e-07" ixy="0" ixz="0" iyy="5.2697e-07" iyz="0" izz="4.8333e-07"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.0097"/>
      <geometry><box size="0.016 0.018 0.0194"/></geometry>
    </collision>
  </link>
  <joint name="right_proximal" type="revolute">
    <parent link="right_base"/>
    <child link="right_proximal"/>
    <!-- Proximal pivot 19.4 mm above the mount flange [CAD]; positive angles curl the finger
         toward the palm centre (the finger frame's +x). -->
    <origin xyz="0 0 0.0194"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.35" upper="3.0" effort="10" velocity="10"/>  <!-- [EST], as the thumb's -->
  </joint>
  <link name="right_proximal">
    <inertial>
      <!-- Mass [EST]: a 16 x 18 x 62.5 mm printed link, partly hollow. -->
      <origin xyz="0 0 0.03125"/>
      <mass value="0.015"/>
      <inertia ixx="5.2878e-06" ixy="0" ixz="0" iyy="5.2028e-06" iyz="0" izz="7.2500e-07"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.03125"/>
      <geometry><box size="0.016 0.018 0.0625"/></geometry>
    </collision>
  </link>
  <joint name="right_distal" type="revolute">
    <parent link="right_proximal"/>
    <child link="right_distal"/>
    <!-- Proximal link 62.5 mm pivot to pivot [CAD]. -->
    <origin xyz="0 0 0.0625"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="1.27" effort="10" velocity="10"/>
  </joint>
  <link name="right_distal">
    <inertial>
      <!-- Mass [EST]. -->
      <origin xyz="0 0 0.024"/>
      <mass value="0.01"/>
      <inertia ixx="2.0800e-06" ixy="0" ixz="0" iyy="2.0800e-06" iyz="0" izz="3.2000e-07"/>
    </inertial>
    <!-- A rounded pad: cylinder plus a sphere at the tip (48 mm pivot to fingertip [CAD],
         knuckle radius 9 mm [CAD]; 8 mm pad radius [EST]). -->
    <collision>
      <origin xyz="0 0 0.020"/>
      <geometry><cylinder radius="0.008" length="0.040"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.040"/>
      <geometry><sphere radius="0.008"/></geometry>
    </collision>
  </link>

  <!-- left finger -->
  <joint name="left_swivel" type="revolute">
    <parent link="palm"/>
    <child link="left_base"/>
    <!-- Swivel axis at (-26.0, -30.4) mm [CAD], mirrored: one actuator drives both swivels. -->
    <origin xyz="-0.026 -0.0304 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="1.5707963267948966" effort="5" velocity="5"/>
    <mimic joint="right_swivel" multiplier="1" offset="0"/>
  </joint>
  <link name="left_base">
    <inertial>
      <origin xyz="0 0 0.0097"/>
      <mass value="0.01"/>
      <inertia ixx="5.8363e-07" ixy="0" ixz="0" iyy="5.2697e-07" iyz="0" izz="4.8333e-07"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.0097"/>
      <geometry><box size="0.016 0.018 0.0194"/></geometry>
    </collision>
  </link>
  <joint name="left_proximal" type="revolute">
    <parent link="left_base"/>
    <child link="left_proximal"/>
    <!-- Proximal pivot 19.4 mm above the mount flange [CAD]; positive angles curl the finger
         toward the palm centre (the finger frame's +x). -->
    <origin xyz="0 0 0.0194"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.35" upper="3.0" effort="10" velocity="10"/>  <!-- [EST], as the thumb's -->
  </joint>
  <link name="left_proximal">
    <inertial>
      <!-- Mass [EST]: a 16 x 18 x 62.5 mm printed link, partly hollow. -->
      <origin xyz="0 0 0.03125"/>
      <mass value="0.015"/>
      <inertia ixx="5.2878e-06" ixy="0" ixz="0" iyy="5.2028e-06" iyz="0" izz="7.2500e-07"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.03125"/>
      <geometry><box size="0.016 0.018 0.0625"/></geometry>
    </collision>
  </link>
  <joint name="left_distal" type="revolute">
    <parent link="left_proximal"/>
    <child link="left_distal"/>
    <!-- Proximal link 62.5 mm pivot to pivot [CAD]. -->
    <origin xyz="0 0 0.0625"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="1.27" effort="10" velocity="10"/>
  </joint>
  <link name="left_distal">
    <inertial>
      <!-- Mass [EST]. -->
      <origin xyz="0 0 0.024"/>
      <mass value="0.01"/>
      <inertia ixx="2.0800e-06" ixy="0" ixz="0" iyy="2.0800e-06" iyz="0" izz="3.2000e-07"/>
    </inertial>
    <!-- A rounded pad: cylinder plus a sphere at the tip (48 mm pivot to fingertip [CAD],
         knuckle radius 9 mm [CAD]; 8 mm pad radius [EST]). -->
    <collision>
      <origin xyz="0 0 0.020"/>
      <geometry><cylinder radius="0.008" length="0.040"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.040"/>
      <geometry><sphere radius="0.008"/></geometry>
    </collision>
  </link>

  <!-- Tendons: one per finger, from a spool of radius 10.5 mm [CAD] over the proximal and distal
       joints, moment arms 3.5 and 4.1 mm [EST from CAD]. Tendon stiffness 20000 N/m, joint springs
       0.003 and 0.22 N m/rad, rest angles 0 and damping: all [EST]. The distal spring is much
       stiffer than the proximal one so that in a fingertip grasp the distal joint does not fold
       the pad in and push the proximal joint onto its limit (with 0.1 it did, on a 50 mm
       cylinder). With a pad at the fingertip the proximal torque balance sets the grip,
       F = r_p T / (lever), and the distal one the curl, q_d ~ T (r_d - r_p l_d / l_p) / k_d: at
       40 N, 0.4 N m/rad left the distal at 0.27 rad and the fingers straight, at their full
       height, so the finger on the side of the object that a tilt lifts could not follow it;
       0.22 curls them to about 0.46 rad (the proximal joints leaning out by up to 0.14 rad), the
       pads about 4 mm below where straight fingers hold them, and every object crosses a
       15 x 15 mm square (0.12 to 0.18 and 0.25 gave 6 or 7 of 8 objects, twin sweep
       2026-12-14). A stiffer tendon turns a servo move into a larger change of tension,
       so the object moves more per actuator rad (5000 N/m gave 4 to 6 mm/rad, 20000 N/m with a
       40 N holding tension 10 to 33 mm/rad). Tension
       T = stiffness * max(0, spool_radius * (theta - slack_angle) - sum moment_arm * angle). -->
  <ijpf:tendon name="thumb" actuator="thumb" spool_radius="0.0105" stiffness="20000" slack_angle="0">
    <ijpf:pulley joint="thumb_proximal" moment_arm="0.0035" spring_stiffness="0.003" rest_angle="0" damping="0.0002"/>
    <ijpf:pulley joint="thumb_distal" moment_arm="0.0041" spring_stiffness="0.22" rest_angle="0" damping="0.0002"/>
  </ijpf:tendon>
  <ijpf:tendon name="right" actuator="right" spool_radius="0.0105" stiffness="20000" slack_angle="0">
    <ijpf:pulley joint="right_proximal" moment_arm="0.0035" spring_stiffness="0.003" rest_angle="0" damping="0.0002"/>
    <ijpf:pulley joint="right_distal" moment_arm="0.0041" spring_stiffness="0.22" rest_angle="0" damping="0.0002"/>
  </ijpf:tendon>
  <ijpf:tendon name="left" actuator="left" spool_radius="0.0105" stiffness="20000" slack_angle="0">
    <ijpf:pulley joint="left_proximal" moment_arm="0.0035" spring_stiffness="0.003" rest_angle="0" damping="0.0002"/>
    <ijpf:pulley joint="left_distal" moment_arm="0.0041" spring_stiffness="0.22" rest_angle="0" damping="0.0002"/>
  </ijpf:tendon>
  <!-- The abduction actuator turns both swivels; held at 45 degrees in the paper's experiments. -->
  <ijpf:abduction actuator="abduction" joint="right_swivel" hold_angle="0.7853981633974483"/>
</robot>

// A grasped object read from URDF (urdf/objects/*.urdf): one link with its inertia and collision
// shapes, plus ijpf's elements for contact properties and the POM's AprilTag.
#pragma once

#include <Eigen/Geometry>
#include <limits>
#include <string>

#include "ijpf/sim/hand_model.h"

namespace ijpf::sim {

struct ObjectModel {
  std::string source;
  std::string name;
  LinkModel link;                 // the object's frame: origin at its centre, z away from the palm
  double friction = 1.0;          // Coulomb coefficient against the fingertip pads
  double spinning_friction = 0.0; // m (Bullet's torsional friction)
  // Colour for rendering (reflectance 0 to 1): the URDF's material (robot-level <material> or
  // the link's <visual>), grey if none.
  Eigen::Vector3f rgb = Eigen::Vector3f(0.6f, 0.6f, 0.6f);
  // The AprilTag (tag36h11) on the face toward the palm, and the point of manipulation.
  int tag_id = 0;
  double tag_size = 0.0;          // m, the black square's edge
  Eigen::Isometry3d X_OT = Eigen::Isometry3d::Identity();  // tag frame in the object frame
  Eigen::Isometry3d X_TP = Eigen::Isometry3d::Identity();  // POM frame in the tag frame
  // How the object is put between the fingers (<ijpf:grasp>, all optional): yaw about the palm
  // normal (rad), offset in the palm plane (m), and the object-frame height the fingertip pads
  // close on (m; NaN: a quarter of the object's height below its top).
  double grasp_yaw = 0.0;
  Eigen::Vector2d grasp_xy = Eigen::Vector2d::Zero();
  double grasp_contact_height = std::numeric_limits<double>::quiet_NaN();
};

// Throws HandModelError naming the file and element: not one link, no mass, no collision shape,
// a missing <ijpf:pom>, a bad number, a bad <ijpf:convex_union> (unknown names, a union not convex).
ObjectModel load_object_model(const std::string& path);

}  // namespace ijpf::sim

// A grasped object read from URDF (urdf/objects/*.urdf): one link with its inertia and collision
// shapes, plus ijpf's elements for contact properties and the POM's AprilTag.
#pragma once

#include <Eigen/Geometry>
#include <string>

#include "ijpf/sim/hand_model.h"

namespace ijpf::sim {

struct ObjectModel {
  std::string source;
  std::string name;
  LinkModel link;                 // the object's frame: origin at its centre, z away from the palm
  double friction = 1.0;          // Coulomb coefficient against the fingertip pads
  double spinning_friction = 0.0; // m (Bullet's torsional friction)
  // The AprilTag (tag36h11) on the face toward the palm, and the point of manipulation.
  int tag_id = 0;
  double tag_size = 0.0;          // m, the black square's edge
  Eigen::Isometry3d X_OT = Eigen::Isometry3d::Identity();  // tag frame in the object frame
  Eigen::Isometry3d X_TP = Eigen::Isometry3d::Identity();  // POM frame in the tag frame
};

// Throws HandModelError naming the file and element: not one link, no mass, no collision shape,
// a missing <ijpf:pom>, a bad number.
ObjectModel load_object_model(const std::string& path);

}  // namespace ijpf::sim

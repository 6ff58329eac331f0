#include "ijpf/sim/hand_model.h"

#include "ijpf/filter/io.h"
#include "ijpf/sim/object_model.h"

#include <console_bridge/console.h>
#include <tinyxml.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>
#include <urdf_parser/urdf_parser.h>

namespace ijpf::sim {

HandModelError::HandModelError(const std::string& message) : std::runtime_error(filter::one_line(message)) {}

double distance_outside(const CollisionShape& s, const Eigen::Vector3d& p_L) {
  const Eigen::Vector3d p = s.X_LS.inverse() * p_L;  // in the shape's frame
  switch (s.kind) {
    case CollisionShape::Kind::kBox:
      return (p.cwiseAbs() - s.size / 2).cwiseMax(0.0).norm();
    case CollisionShape::Kind::kCylinder:  // axis z
      return Eigen::Vector2d(std::max(0.0, std::hypot(p.x(), p.y()) - s.size.x()),
                             std::max(0.0, std::abs(p.z()) - s.size.z() / 2))
          .norm();
    case CollisionShape::Kind::kSphere: return std::max(0.0, p.norm() - s.size.x());
  }
  return 0.0;
}

namespace {
// Points on a shape's surface, link frame: a grid of each face.
std::vector<Eigen::Vector3d> surface_points(const CollisionShape& s) {
  std::vector<Eigen::Vector3d> out;
  constexpr int kGrid = 8;     // intervals along a box face's edge, a cylinder's length
  constexpr int kAround = 32;  // points around a cylinder or sphere
  switch (s.kind) {
    case CollisionShape::Kind::kBox: {
      const Eigen::Vector3d h = s.size / 2;
      for (int axis = 0; axis < 3; ++axis)
        for (double side : {-1.0, 1.0})
          for (int i = 0; i <= kGrid; ++i)
            for (int j = 0; j <= kGrid; ++j) {
              const int a = (axis + 1) % 3, b = (axis + 2) % 3;
              Eigen::Vector3d p;
              p[axis] = side * h[axis];
              p[a] = h[a] * (2.0 * i / kGrid - 1.0);
              p[b] = h[b] * (2.0 * j / kGrid - 1.0);
              out.push_back(p);
            }
      break;
    }
    case CollisionShape::Kind::kCylinder: {
      const double r = s.size.x(), half = s.size.z() / 2;
      for (int k = 0; k < kAround; ++k) {
        const double c = std::cos(2 * M_PI * k / kAround), sn = std::sin(2 * M_PI * k / kAround);
        for (int i = 0; i <= kGrid; ++i) out.emplace_back(r * c, r * sn, half * (2.0 * i / kGrid - 1.0));
        for (int i = 1; i < 4; ++i)  // the caps' rings
          for (double z : {-half, half}) out.emplace_back(r * i / 4 * c, r * i / 4 * sn, z);
      }
      out.emplace_back(0, 0, -half);
      out.emplace_back(0, 0, half);
      break;
    }
    case CollisionShape::Kind::kSphere: {
      const double r = s.size.x();
      for (int i = 0; i <= kAround / 2; ++i) {
        const double lat = M_PI * i / (kAround / 2) - M_PI / 2;
        for (int k = 0; k < kAround; ++k) {
          const double lon = 2 * M_PI * k / kAround;
          out.emplace_back(r * std::cos(lat) * std::cos(lon), r * std::cos(lat) * std::sin(lon), r * std::sin(lat));
        }
      }
      break;
    }
  }
  for (Eigen::Vector3d& p : out) p = s.X_LS * p;
  return out;
}
}  // namespace

ConvexityGap convexity_gap(const std::vector<CollisionShape>& shapes) {
  ConvexityGap worst;
  std::vector<std::vector<Eigen::Vector3d>> points;
  for (const CollisionShape& s : shapes) points.push_back(surface_points(s));
  for (std::size_t i = 0; i < shapes.size(); ++i)
    for (std::size_t j = i + 1; j < shapes.size(); ++j)
      for (const Eigen::Vector3d& a : points[i])
        for (const Eigen::Vector3d& b : points[j])
          for (int k = 1; k < 8; ++k) {
            const Eigen::Vector3d x = a + (b - a) * (k / 8.0);
            double d = std::numeric_limits<double>::infinity();
            for (const CollisionShape& s : shapes) {
              d = std::min(d, distance_outside(s, x));
              if (d == 0.0) break;
            }
            if (d > worst.distance) worst.distance = d, worst.point = x;
          }
  return worst;
}

namespace {

[[noreturn]] void fail(const std::string& file, const std::string& element,
                       const std::string& what) {
  std::string line = file + ": " + element + ": " + what;
  for (char& c : line)
    if (c == '\n' || c == '\r') c = ' ';
  throw HandModelError(line);
}

// Collects urdfdom's error messages (it reports through console_bridge, not exceptions).
class CaptureErrors : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR && first_.empty()) first_ = text;
  }
  const std::string& first() const { return first_; }

 private:
  std::string first_;
};

Eigen::Isometry3d to_isometry(const urdf::Pose& p) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  X.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  return X;
}

double number_attribute(const TiXmlElement* e, const char* attr, const std::string& file,
                        const std::string& where) {
  double v = 0.0;
  const int rc = e->QueryDoubleAttribute(attr, &v);
  if (rc == TIXML_NO_ATTRIBUTE) fail(file, where, std::string("missing attribute ") + attr);
  if (rc != TIXML_SUCCESS || !std::isfinite(v))
    fail(file, where, std::string(attr) + " must be a number; got '" +
                          (e->Attribute(attr) ? e->Attribute(attr) : "") + "'");
  return v;
}

double positive_attribute(const TiXmlElement* e, const char* attr, const std::string& file,
                          const std::string& where, bool allow_zero = false) {
  const double v = number_attribute(e, attr, file, where);
  if (allow_zero ? v < 0.0 : v <= 0.0)
    fail(file, where, std::string(attr) + (allow_zero ? " must be >= 0" : " must be > 0") +
                          "; got " + std::to_string(v));
  return v;
}

// One URDF link: inertia (mass > 0, positive definite) and collision shapes.
LinkModel parse_link(const urdf::Link& link, const std::string& path) {
  LinkModel l;
  l.name = link.name;
  const std::string where = "link '" + link.name + "'";
  if (link.inertial) {
    l.mass = link.inertial->mass;
    if (!(l.mass > 0.0) || !std::isfinite(l.mass))
      fail(path, where + " <inertial><mass>", "value must be > 0; got " +
                                                   std::to_string(l.mass));
    l.X_LI = to_isometry(link.inertial->origin);
    const auto& I = *link.inertial;
    l.inertia << I.ixx, I.ixy, I.ixz, I.ixy, I.iyy, I.iyz, I.ixz, I.iyz, I.izz;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(l.inertia);
    if (!l.inertia.allFinite() || eig.eigenvalues().minCoeff() <= 0.0)
      fail(path, where + " <inertial><inertia>", "must be positive definite");
  }
  for (const auto& c : link.collision_array) {
    CollisionShape s;
    s.X_LS = to_isometry(c->origin);
    if (!c->geometry) fail(path, where + " <collision>", "has no geometry");
    switch (c->geometry->type) {
      case urdf::Geometry::BOX: {
        auto b = std::static_pointer_cast<urdf::Box>(c->geometry);
        s.kind = CollisionShape::Kind::kBox;
        s.size = Eigen::Vector3d(b->dim.x, b->dim.y, b->dim.z);
        break;
      }
      case urdf::Geometry::CYLINDER: {
        auto cy = std::static_pointer_cast<urdf::Cylinder>(c->geometry);
        s.kind = CollisionShape::Kind::kCylinder;
        s.size = Eigen::Vector3d(cy->radius, cy->radius, cy->length);
        break;
      }
      case urdf::Geometry::SPHERE: {
        auto sp = std::static_pointer_cast<urdf::Sphere>(c->geometry);
        s.kind = CollisionShape::Kind::kSphere;
        s.size = Eigen::Vector3d::Constant(sp->radius);
        break;
      }
      default:
        fail(path, where + " <collision>",
             "only box, cylinder and sphere collision shapes are supported");
    }
    if (!(s.size.minCoeff() > 0.0))
      fail(path, where + " <collision>", "sizes must be > 0");
    s.name = c->name;
    l.shapes.push_back(s);
  }
  return l;
}

// The file read twice: TinyXML first (a syntax error with its line; the extension elements),
// then urdfdom, whose error messages are captured into one line.
struct ParsedUrdf {
  TiXmlDocument doc;
  urdf::ModelInterfaceSharedPtr urdf;
};
void parse_urdf_file(const std::string& path, ParsedUrdf* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "(file)", "cannot open for reading");
  std::ostringstream text;
  text << in.rdbuf();
  const std::string xml = text.str();
  out->doc.Parse(xml.c_str());
  if (out->doc.Error())
    fail(path, "line " + std::to_string(out->doc.ErrorRow()),
         std::string("not valid XML: ") + out->doc.ErrorDesc());
  const TiXmlElement* robot = out->doc.RootElement();
  if (robot == nullptr || std::string(robot->Value()) != "robot")
    fail(path, "(root)", "expected a <robot> element");
  CaptureErrors capture;
  {
    static std::mutex console_mutex;  // console_bridge's handler is global
    std::lock_guard<std::mutex> lock(console_mutex);
    console_bridge::useOutputHandler(&capture);
    out->urdf = urdf::parseURDF(xml);
    console_bridge::restorePreviousOutputHandler();
  }
  if (!out->urdf) fail(path, "<robot>", "urdfdom rejected it: " + capture.first());
}

}  // namespace

int HandModel::link_index(const std::string& n) const {
  for (std::size_t i = 0; i < links.size(); ++i)
    if (links[i].name == n) return static_cast<int>(i);
  return -1;
}

int HandModel::joint_index(const std::string& n) const {
  for (std::size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == n) return static_cast<int>(i);
  return -1;
}

Eigen::Isometry3d HandModel::link_pose(int link, const std::vector<double>& q) const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int l = link; links[l].parent_joint >= 0;) {
    const JointModel& j = joints[links[l].parent_joint];
    Eigen::Isometry3d X_PC = j.X_PJ;
    if (j.kind == JointModel::Kind::kRevolute)
      X_PC = X_PC * Eigen::AngleAxisd(q[links[l].parent_joint], j.axis);
    X = X_PC * X;
    l = j.parent_link;
  }
  return X;
}

HandModel load_hand_model(const std::string& path) {
  ParsedUrdf parsed;
  parse_urdf_file(path, &parsed);
  const urdf::ModelInterfaceSharedPtr& urdf = parsed.urdf;
  const TiXmlElement* robot = parsed.doc.RootElement();

  HandModel m;
  m.source = path;
  m.name = urdf->getName();

  // Links parents-first, from the root.
  std::function<void(const urdf::LinkConstSharedPtr&, int)> add =
      [&](const urdf::LinkConstSharedPtr& link, int parent_joint) {
        LinkModel l = parse_link(*link, path);
        l.parent_joint = parent_joint;
        const int index = static_cast<int>(m.links.size());
        m.links.push_back(l);
        for (const auto& joint : link->child_joints) {
          JointModel j;
          j.name = joint->name;
          j.parent_link = index;
          j.X_PJ = to_isometry(joint->parent_to_joint_origin_transform);
          const std::string jwhere = "joint '" + joint->name + "'";
          if (joint->type == urdf::Joint::FIXED) {
            j.kind = JointModel::Kind::kFixed;
          } else if (joint->type == urdf::Joint::REVOLUTE) {
            j.kind = JointModel::Kind::kRevolute;
            j.axis = Eigen::Vector3d(joint->axis.x, joint->axis.y, joint->axis.z);
            if (!(j.axis.norm() > 0.0)) fail(path, jwhere + " <axis>", "must not be zero");
            j.axis.normalize();
            if (!joint->limits) fail(path, jwhere + " <limit>", "missing");
            j.lower = joint->limits->lower;
            j.upper = joint->limits->upper;
            if (!(j.lower < j.upper))
              fail(path, jwhere + " <limit>", "lower must be below upper");
          } else {
            fail(path, jwhere, "only fixed and revolute joints are supported");
          }
          const int jindex = static_cast<int>(m.joints.size());
          m.joints.push_back(j);
          const urdf::LinkConstSharedPtr child = urdf->getLink(joint->child_link_name);
          m.joints[jindex].child_link = static_cast<int>(m.links.size());
          add(child, jindex);
        }
      };
  add(urdf->getRoot(), -1);
  m.camera_link = m.link_index("camera");

  // Tendons.
  for (const TiXmlElement* t = robot->FirstChildElement("ijpf:tendon"); t != nullptr;
       t = t->NextSiblingElement("ijpf:tendon")) {
    Tendon tendon;
    const char* name = t->Attribute("name");
    const std::string where = std::string("<ijpf:tendon") + (name ? std::string(" name=\"") + name + "\"" : "") +
                              "> (line " + std::to_string(t->Row()) + ")";
    if (name == nullptr) fail(path, where, "missing attribute name");
    tendon.name = name;
    const char* actuator = t->Attribute("actuator");
    if (actuator == nullptr) fail(path, where, "missing attribute actuator");
    tendon.actuator = actuator;
    tendon.spool_radius = positive_attribute(t, "spool_radius", path, where);
    tendon.stiffness = positive_attribute(t, "stiffness", path, where);
    tendon.slack_angle = number_attribute(t, "slack_angle", path, where);
    for (const TiXmlElement* p = t->FirstChildElement("ijpf:pulley"); p != nullptr;
         p = p->NextSiblingElement("ijpf:pulley")) {
      const std::string pwhere = where + " <ijpf:pulley> (line " + std::to_string(p->Row()) + ")";
      const char* joint = p->Attribute("joint");
      if (joint == nullptr) fail(path, pwhere, "missing attribute joint");
      Pulley pulley;
      pulley.joint = m.joint_index(joint);
      if (pulley.joint < 0)
        fail(path, pwhere, std::string("unknown joint '") + joint + "'");
      if (m.joints[pulley.joint].kind != JointModel::Kind::kRevolute)
        fail(path, pwhere, std::string("joint '") + joint + "' is not revolute");
      pulley.moment_arm = positive_attribute(p, "moment_arm", path, pwhere);
      pulley.spring_stiffness = positive_attribute(p, "spring_stiffness", path, pwhere);
      pulley.rest_angle = number_attribute(p, "rest_angle", path, pwhere);
      pulley.damping = positive_attribute(p, "damping", path, pwhere, true);
      tendon.pulleys.push_back(pulley);
    }
    if (tendon.pulleys.empty()) fail(path, where, "needs at least one <ijpf:pulley>");
    m.tendons.push_back(tendon);
  }
  if (m.tendons.empty())
    fail(path, "<robot>",
         "no <ijpf:tendon> elements: the hand needs tendon data (docs/hand-description.md)");

  // Abduction.
  if (const TiXmlElement* a = robot->FirstChildElement("ijpf:abduction")) {
    const std::string where = "<ijpf:abduction> (line " + std::to_string(a->Row()) + ")";
    const char* actuator = a->Attribute("actuator");
    const char* joint = a->Attribute("joint");
    if (actuator == nullptr || joint == nullptr)
      fail(path, where, "needs attributes actuator and joint");
    m.abduction_actuator = actuator;
    const int j = m.joint_index(joint);
    if (j < 0) fail(path, where, std::string("unknown joint '") + joint + "'");
    m.abduction_joints.push_back(j);
    for (const auto& [jname, jptr] : urdf->joints_)
      if (jptr->mimic && jptr->mimic->joint_name == joint) m.abduction_joints.push_back(m.joint_index(jname));
    m.abduction_hold = number_attribute(a, "hold_angle", path, where);
  }
  return m;
}

namespace {
Eigen::Isometry3d pose_attributes(const TiXmlElement* e, const std::string& xyz_attr,
                                  const std::string& rpy_attr, const std::string& file,
                                  const std::string& where) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  auto triple = [&](const std::string& attr, Eigen::Vector3d* v) {
    const char* text = e->Attribute(attr.c_str());
    if (text == nullptr) return;
    std::istringstream in(text);
    if (!(in >> (*v)[0] >> (*v)[1] >> (*v)[2]) || !v->allFinite())
      fail(file, where, attr + " must be three numbers; got '" + text + "'");
  };
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero(), rpy = Eigen::Vector3d::Zero();
  triple(xyz_attr, &xyz);
  triple(rpy_attr, &rpy);
  X.translation() = xyz;
  X.linear() = (Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return X;
}
}  // namespace

ObjectModel load_object_model(const std::string& path) {
  ParsedUrdf parsed;
  parse_urdf_file(path, &parsed);
  const TiXmlElement* robot = parsed.doc.RootElement();
  ObjectModel o;
  o.source = path;
  o.name = parsed.urdf->getName();
  if (parsed.urdf->links_.size() != 1)
    fail(path, "<robot>", "an object is one <link>; got " +
                              std::to_string(parsed.urdf->links_.size()));
  o.link = parse_link(*parsed.urdf->getRoot(), path);
  const std::string lwhere = "link '" + o.link.name + "'";
  if (o.link.mass <= 0.0) fail(path, lwhere + " <inertial>", "missing: an object needs a mass");
  if (o.link.shapes.empty()) fail(path, lwhere + " <collision>", "missing: an object needs a shape");

  // Colour: the link's visual material, else the first robot-level material with a colour.
  urdf::MaterialSharedPtr material;
  const urdf::LinkConstSharedPtr root = parsed.urdf->getRoot();
  if (root->visual && root->visual->material) material = root->visual->material;
  for (const auto& [name, mat] : parsed.urdf->materials_)
    if (!material && mat) material = mat;
  if (material) {
    const urdf::Color& c = material->color;
    for (float v : {c.r, c.g, c.b})
      if (!(v >= 0.0f && v <= 1.0f))
        fail(path, "<material name=\"" + material->name + "\">", "color rgba must be in 0..1");
    o.rgb = Eigen::Vector3f(c.r, c.g, c.b);
  }

  if (const TiXmlElement* c = robot->FirstChildElement("ijpf:contact")) {
    const std::string where = "<ijpf:contact> (line " + std::to_string(c->Row()) + ")";
    o.friction = positive_attribute(c, "friction", path, where);
    o.spinning_friction = positive_attribute(c, "spinning_friction", path, where, true);
  }
  if (const TiXmlElement* g = robot->FirstChildElement("ijpf:grasp")) {
    const std::string where = "<ijpf:grasp> (line " + std::to_string(g->Row()) + ")";
    if (g->Attribute("yaw")) o.grasp_yaw = number_attribute(g, "yaw", path, where);
    if (g->Attribute("x")) o.grasp_xy.x() = number_attribute(g, "x", path, where);
    if (g->Attribute("y")) o.grasp_xy.y() = number_attribute(g, "y", path, where);
    if (g->Attribute("contact_height"))
      o.grasp_contact_height = number_attribute(g, "contact_height", path, where);
  }
  int unions = 0;
  for (const TiXmlElement* u = robot->FirstChildElement("ijpf:convex_union"); u != nullptr;
       u = u->NextSiblingElement("ijpf:convex_union"), ++unions) {
    const std::string where = "<ijpf:convex_union> (line " + std::to_string(u->Row()) + ")";
    const char* text = u->Attribute("collisions");
    if (text == nullptr) fail(path, where, "missing attribute collisions");
    std::istringstream in(text);
    std::vector<std::string> names;
    for (std::string n; in >> n;) names.push_back(n);
    // At most 4: the convexity check below samples every pair, each pair against every shape.
    if (names.size() < 2 || names.size() > 4)
      fail(path, where, std::string("collisions must name two to four of the link's <collision name=...>; got '") +
                            text + "'");
    std::vector<CollisionShape> members;
    for (const std::string& n : names) {
      int found = -1;
      for (std::size_t i = 0; i < o.link.shapes.size(); ++i) {
        if (o.link.shapes[i].name != n) continue;
        if (found >= 0) fail(path, where, "two <collision> elements are named '" + n + "'");
        found = static_cast<int>(i);
      }
      if (found < 0) fail(path, where, "no <collision name=\"" + n + "\"> in " + lwhere);
      CollisionShape& shape = o.link.shapes[found];
      if (shape.convex_union >= 0)
        fail(path, where, "collision '" + n + "' is named twice or in another <ijpf:convex_union>");
      shape.convex_union = unions;
      members.push_back(shape);
    }
    // The twin simulates the hull of the shapes: it must be their union, or the object would
    // be solid where it is not.
    const ConvexityGap gap = convexity_gap(members);
    if (gap.distance > 1e-6) {
      std::ostringstream what;
      what.precision(3);
      what << "the union of '" << text << "' is not convex: the point (" << gap.point.x() * 1e3
           << ", " << gap.point.y() * 1e3 << ", " << gap.point.z() * 1e3 << ") mm between them is "
           << gap.distance * 1e3 << " mm outside every one of them; join only shapes whose union is convex";
      fail(path, where, what.str());
    }
  }

  const TiXmlElement* pom = robot->FirstChildElement("ijpf:pom");
  if (pom == nullptr)
    fail(path, "<robot>", "no <ijpf:pom>: an object needs its tag and point of manipulation");
  const std::string where = "<ijpf:pom> (line " + std::to_string(pom->Row()) + ")";
  const char* family = pom->Attribute("tag_family");
  if (family == nullptr || std::string(family) != "tag36h11")
    fail(path, where, "tag_family must be tag36h11");
  const double id = number_attribute(pom, "tag_id", path, where);
  if (id < 0 || id != std::floor(id) || id > 586)
    fail(path, where, "tag_id must be a tag36h11 id, 0 to 586; got " + std::to_string(id));
  o.tag_id = static_cast<int>(id);
  o.tag_size = positive_attribute(pom, "tag_size", path, where);
  o.X_OT = pose_attributes(pom, "tag_xyz", "tag_rpy", path, where);
  o.X_TP = pose_attributes(pom, "pom_xyz", "pom_rpy", path, where);
  return o;
}

}  // namespace ijpf::sim

#include "ijpf/sim/renderer.h"

// OSMesa with Mesa's compatibility profile: the fixed-function pipeline is all this needs
// (llvmpipe renders it in software; no display, no GLX).
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <apriltag/tag36h11.h>

#include "ijpf/filter/rng.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace ijpf::sim {
namespace {

// A triangle mesh with normals, drawn with client-side arrays.
struct Mesh {
  std::vector<float> vertices, normals;  // xyz per vertex
  void add(const Eigen::Vector3d& v, const Eigen::Vector3d& n) {
    for (int i = 0; i < 3; ++i) {
      vertices.push_back(static_cast<float>(v[i]));
      normals.push_back(static_cast<float>(n[i]));
    }
  }
  void quad(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
            const Eigen::Vector3d& d, const Eigen::Vector3d& n) {
    add(a, n), add(b, n), add(c, n), add(a, n), add(c, n), add(d, n);
  }
};

// Unit shapes, scaled per drawable: a box of extents 1, a cylinder of radius 1 and length 1
// along z, a sphere of radius 1.
Mesh unit_box() {
  Mesh m;
  for (int axis = 0; axis < 3; ++axis)
    for (double sign : {-1.0, 1.0}) {
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      n[axis] = sign;
      const Eigen::Vector3d u = Eigen::Vector3d::Unit((axis + 1) % 3) * 0.5;
      const Eigen::Vector3d v = Eigen::Vector3d::Unit((axis + 2) % 3) * 0.5;
      const Eigen::Vector3d c = n * 0.5;
      m.quad(c - u - v, c + u - v, c + u + v, c - u + v, n);
    }
  return m;
}
Mesh unit_cylinder(int segments) {
  Mesh m;
  for (int i = 0; i < segments; ++i) {
    const double a0 = 2 * M_PI * i / segments, a1 = 2 * M_PI * (i + 1) / segments;
    const Eigen::Vector3d r0(std::cos(a0), std::sin(a0), 0), r1(std::cos(a1), std::sin(a1), 0);
    const Eigen::Vector3d lo(0, 0, -0.5), hi(0, 0, 0.5);
    // Side with smooth normals.
    m.add(r0 + lo, r0), m.add(r1 + lo, r1), m.add(r1 + hi, r1);
    m.add(r0 + lo, r0), m.add(r1 + hi, r1), m.add(r0 + hi, r0);
    // Caps.
    m.add(hi, Eigen::Vector3d::UnitZ()), m.add(r0 + hi, Eigen::Vector3d::UnitZ()),
        m.add(r1 + hi, Eigen::Vector3d::UnitZ());
    m.add(lo, -Eigen::Vector3d::UnitZ()), m.add(r1 + lo, -Eigen::Vector3d::UnitZ()),
        m.add(r0 + lo, -Eigen::Vector3d::UnitZ());
  }
  return m;
}
Mesh unit_sphere(int rings, int segments) {
  Mesh m;
  auto point = [&](int i, int j) {
    const double th = M_PI * i / rings, ph = 2 * M_PI * j / segments;
    return Eigen::Vector3d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
  };
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const Eigen::Vector3d a = point(i, j), b = point(i + 1, j), c = point(i + 1, j + 1),
                            d = point(i, j + 1);
      m.add(a, a), m.add(b, b), m.add(c, c);
      m.add(a, a), m.add(c, c), m.add(d, d);
    }
  return m;
}

// The tag36h11 image of one id, as the AprilTag library lays its families out: total_width
// cells square, a white outer ring, the black border (width_at_border cells across), the code's
// bits inside it at (bit_x, bit_y), most significant bit first. Each cell is `scale` texels.
cv::Mat tag_image(int id, int scale) {
  apriltag_family_t* f = tag36h11_create();
  if (id < 0 || id >= static_cast<int>(f->ncodes)) {
    tag36h11_destroy(f);
    throw std::invalid_argument("renderer: tag36h11 has no id " + std::to_string(id));
  }
  const int n = f->total_width;
  cv::Mat cells(n, n, CV_8UC1, cv::Scalar(0));
  const int border_start = (n - f->width_at_border) / 2;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (i < border_start || j < border_start || i >= n - border_start || j >= n - border_start)
        cells.at<uint8_t>(i, j) = 255;
  const uint64_t code = f->codes[id];
  for (uint32_t i = 0; i < f->nbits; ++i)
    if (code & (uint64_t{1} << (f->nbits - i - 1)))
      cells.at<uint8_t>(f->bit_y[i] + border_start, f->bit_x[i] + border_start) = 255;
  tag36h11_destroy(f);
  cv::Mat texels;
  cv::resize(cells, texels, cv::Size(n * scale, n * scale), 0, 0, cv::INTER_NEAREST);
  return texels;
}

void multiply(const Eigen::Isometry3d& X) {
  const Eigen::Matrix4d M = X.matrix();
  glMultMatrixd(M.data());  // column-major, as GL wants
}

}  // namespace

struct Renderer::Impl {
  OSMesaContext context = nullptr;
  std::vector<uint8_t> buffer;
  int supersampling = 2;
  filter::Rng rng;
  std::vector<float> noise;
  explicit Impl(std::uint64_t seed) : rng(seed, 0x72656e646572ULL) {}
  Mesh box, cylinder, sphere;
  std::map<int, GLuint> tag_textures;
  // Tag family geometry: the full tag image is total_width cells, the black square width_at_border.
  double tag_extent = 10.0 / 8.0;

  ~Impl() {
    if (context) OSMesaDestroyContext(context);
  }
  GLuint texture_of(int id) {
    auto it = tag_textures.find(id);
    if (it != tag_textures.end()) return it->second;
    const cv::Mat img = tag_image(id, 16);
    GLuint tex = 0;
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_2D, tex);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexParameteri(GL_TEXTURE_2D, GL_GENERATE_MIPMAP, GL_TRUE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_LUMINANCE, img.cols, img.rows, 0, GL_LUMINANCE,
                 GL_UNSIGNED_BYTE, img.data);
    tag_textures[id] = tex;
    return tex;
  }
  void draw(const Mesh& m) {
    glVertexPointer(3, GL_FLOAT, 0, m.vertices.data());
    glNormalPointer(GL_FLOAT, 0, m.normals.data());
    glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(m.vertices.size() / 3));
  }
};

Renderer::Renderer(std::uint64_t seed, int supersampling) : impl_(std::make_unique<Impl>(seed)) {
  if (supersampling < 1 || supersampling > 4)
    throw std::invalid_argument("renderer: supersampling must be 1 to 4");
  Impl& m = *impl_;
  m.supersampling = supersampling;
  const int attributes[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24,
                            OSMESA_PROFILE, OSMESA_COMPAT_PROFILE, 0};
  m.context = OSMesaCreateContextAttribs(attributes, nullptr);
  if (m.context == nullptr)
    throw std::runtime_error("renderer: OSMesa could not create a compatibility context");
  m.box = unit_box();
  m.cylinder = unit_cylinder(64);
  m.sphere = unit_sphere(24, 48);
}

Renderer::~Renderer() = default;

cv::Mat Renderer::render(const std::vector<Drawable>& scene, const Eigen::Isometry3d& X_WC,
                         const hal::CameraIntrinsics& camera, const ImageEffects& fx) {
  camera.validate();
  Impl& m = *impl_;
  const int ss = m.supersampling;
  const int W = camera.width * ss, H = camera.height * ss;
  m.buffer.resize(static_cast<std::size_t>(W) * H * 4);
  if (!OSMesaMakeCurrent(m.context, m.buffer.data(), GL_UNSIGNED_BYTE, W, H))
    throw std::runtime_error("renderer: OSMesaMakeCurrent failed for " + std::to_string(W) + " x " +
                             std::to_string(H));
  OSMesaPixelStore(OSMESA_Y_UP, 0);  // row 0 at the top: the buffer maps straight onto cv::Mat

  glViewport(0, 0, W, H);
  glClearColor(0.35f, 0.37f, 0.40f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glDisable(GL_CULL_FACE);  // the y flip below reverses the winding; nothing here needs culling

  // Projection straight from OpenCV's camera frame (x right, y down, z forward) to clip space:
  // a pixel centre (u, v) of the supersampled image lands on the centre of GL's pixel.
  const double fxs = camera.fx * ss, fys = camera.fy * ss;
  const double cxs = ss * (camera.cx + 0.5) - 0.5, cys = ss * (camera.cy + 0.5) - 0.5;
  const double n = 0.001, f = 3.0;
  Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
  P(0, 0) = 2 * fxs / W;
  P(0, 2) = 2 * (cxs + 0.5) / W - 1;
  P(1, 1) = -2 * fys / H;
  P(1, 2) = 1 - 2 * (cys + 0.5) / H;
  P(2, 2) = (f + n) / (f - n);
  P(2, 3) = -2 * f * n / (f - n);
  P(3, 2) = 1;
  glMatrixMode(GL_PROJECTION);
  glLoadMatrixd(P.data());
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();

  // A light at the camera (the scene lit from the viewer, like a lamp beside the lens) and some
  // ambient light.
  const float light = static_cast<float>(fx.light);
  const GLfloat position[] = {0, 0, 0, 1};
  const GLfloat diffuse[] = {0.8f * light, 0.8f * light, 0.8f * light, 1};
  const GLfloat ambient[] = {0.25f * light, 0.25f * light, 0.25f * light, 1};
  const GLfloat black[] = {0, 0, 0, 1};
  glEnable(GL_LIGHTING);
  glEnable(GL_LIGHT0);
  glLightfv(GL_LIGHT0, GL_POSITION, position);
  glLightfv(GL_LIGHT0, GL_DIFFUSE, diffuse);
  glLightfv(GL_LIGHT0, GL_AMBIENT, black);
  glLightModelfv(GL_LIGHT_MODEL_AMBIENT, ambient);
  glEnable(GL_COLOR_MATERIAL);
  glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
  // One-sided: the normal given is used as it is. (The projection's y flip mirrors the winding,
  // so two-sided lighting would light every front face from behind.)
  glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_FALSE);
  glEnable(GL_NORMALIZE);
  glEnableClientState(GL_VERTEX_ARRAY);
  glEnableClientState(GL_NORMAL_ARRAY);

  const Eigen::Isometry3d X_CW = X_WC.inverse();
  for (const Drawable& d : scene) {
    glPushMatrix();
    multiply(X_CW * d.X_WS);
    glColor3f(d.rgb.x(), d.rgb.y(), d.rgb.z());
    switch (d.kind) {
      case Drawable::Kind::kBox:
        glScaled(d.size.x(), d.size.y(), d.size.z());
        m.draw(m.box);
        break;
      case Drawable::Kind::kCylinder:
        glScaled(d.size.x(), d.size.y(), d.size.z());
        m.draw(m.cylinder);
        break;
      case Drawable::Kind::kSphere:
        glScaled(d.size.x(), d.size.x(), d.size.x());
        m.draw(m.sphere);
        break;
      case Drawable::Kind::kTag: {
        // The tag with its white border, exactly in its plane: a polygon offset (depth only, not
        // geometry) keeps the face it is stuck on from showing through.
        const double h = 0.5 * d.size.x() * m.tag_extent, z = 0.0;
        glEnable(GL_POLYGON_OFFSET_FILL);
        glPolygonOffset(-2.0f, -8.0f);
        glColor3f(1, 1, 1);
        glEnable(GL_TEXTURE_2D);
        glBindTexture(GL_TEXTURE_2D, m.texture_of(d.tag_id));
        glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_MODULATE);
        glDisableClientState(GL_VERTEX_ARRAY);
        glDisableClientState(GL_NORMAL_ARRAY);
        glBegin(GL_QUADS);
        glNormal3d(0, 0, -1);
        glTexCoord2d(0, 0), glVertex3d(-h, -h, z);
        glTexCoord2d(1, 0), glVertex3d(h, -h, z);
        glTexCoord2d(1, 1), glVertex3d(h, h, z);
        glTexCoord2d(0, 1), glVertex3d(-h, h, z);
        glEnd();
        glEnableClientState(GL_VERTEX_ARRAY);
        glEnableClientState(GL_NORMAL_ARRAY);
        glDisable(GL_TEXTURE_2D);
        glDisable(GL_POLYGON_OFFSET_FILL);
        break;
      }
    }
    glPopMatrix();
  }
  glFinish();  // the pixels reach the buffer only here

  cv::Mat rgba(H, W, CV_8UC4, m.buffer.data()), bgr;
  cv::cvtColor(rgba, bgr, cv::COLOR_RGBA2BGR);
  cv::Mat out;
  if (ss > 1) cv::resize(bgr, out, cv::Size(camera.width, camera.height), 0, 0, cv::INTER_AREA);
  else out = bgr;
  if (fx.blur_sigma > 0) cv::GaussianBlur(out, out, cv::Size(0, 0), fx.blur_sigma);
  if (fx.pixel_noise > 0) {
    // Additive Gaussian noise per pixel and channel, from the seeded batched generator (OpenCV's
    // own normal generator took 25 ms a frame here).
    const std::size_t count = out.total() * out.channels();
    m.noise.resize(count);
    m.rng.fill_normal(m.noise.data(), count);
    const float sigma = static_cast<float>(fx.pixel_noise);
    uint8_t* px = out.ptr<uint8_t>();  // continuous: resize and cvtColor allocate fresh
    for (std::size_t i = 0; i < count; ++i) {
      const float v = std::clamp(px[i] + sigma * m.noise[i], 0.0f, 255.0f);
      px[i] = static_cast<uint8_t>(v + 0.5f);
    }
  }
  return out;
}

std::vector<Drawable> twin_scene(const HandWorld& world, bool with_palm) {
  const HandModel& model = world.model();
  std::vector<Drawable> scene;
  auto add_shapes = [&](const std::vector<CollisionShape>& shapes, const Eigen::Isometry3d& X_WL,
                        const Eigen::Vector3f& rgb) {
    for (const CollisionShape& s : shapes) {
      Drawable d;
      d.X_WS = X_WL * s.X_LS;
      d.size = s.size;
      d.rgb = rgb;
      switch (s.kind) {
        case CollisionShape::Kind::kBox: d.kind = Drawable::Kind::kBox; break;
        case CollisionShape::Kind::kCylinder: d.kind = Drawable::Kind::kCylinder; break;
        case CollisionShape::Kind::kSphere: d.kind = Drawable::Kind::kSphere; break;
      }
      scene.push_back(d);
    }
  };
  // The Model O is printed in black or dark grey plastic; pads a lighter grey.
  for (std::size_t l = 0; l < model.links.size(); ++l) {
    if (model.links[l].shapes.empty()) continue;
    if (l == 0 && !with_palm) continue;
    add_shapes(model.links[l].shapes, world.link_pose(static_cast<int>(l)),
               l == 0 ? Eigen::Vector3f(0.22f, 0.22f, 0.24f) : Eigen::Vector3f(0.12f, 0.12f, 0.13f));
  }
  if (world.has_object()) {
    const ObjectModel& o = world.object();
    const Eigen::Isometry3d X_WO = world.object_pose();
    add_shapes(o.link.shapes, X_WO, o.rgb);
    Drawable tag;
    tag.kind = Drawable::Kind::kTag;
    tag.X_WS = X_WO * o.X_OT;
    tag.size = Eigen::Vector3d::Constant(o.tag_size);
    tag.tag_id = o.tag_id;
    scene.push_back(tag);
  }
  return scene;
}

Eigen::Isometry3d palm_camera_pose(const HandWorld& world) {
  const int c = world.model().camera_link;
  if (c < 0) throw std::invalid_argument(world.model().source + ": no camera link");
  return world.link_pose(c);
}

Eigen::Isometry3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                          const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(up).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = x;
  X.linear().col(1) = y;
  X.linear().col(2) = z;
  X.translation() = eye;
  return X;
}

Eigen::Isometry3d outside_camera_pose() {
  return look_at(Eigen::Vector3d(0.21, -0.21, 0.17), Eigen::Vector3d(0, 0, 0.07),
                 Eigen::Vector3d::UnitZ());
}

}  // namespace ijpf::sim

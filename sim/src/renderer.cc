#include "ijpf/sim/renderer.h"

// OSMesa with Mesa's compatibility profile: the fixed-function pipeline is all this needs
// (llvmpipe renders it in software; no display, no GLX).
#define GL_GLEXT_PROTOTYPES 1  // buffer objects (GL 1.5), which libOSMesa exports
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>
#include <apriltag/tag36h11.h>

#include "ijpf/filter/rng.h"

#include <Eigen/SVD>

#include <algorithm>
#include <array>
#include <cstring>
#include <cmath>
#include <map>
#ifdef __SSE2__
#include <emmintrin.h>
#endif
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace ijpf::sim {
namespace {

// A triangle mesh with normals: built as a list of triangles, drawn from buffer objects with
// each distinct vertex (position and normal, bit for bit) stored once and the triangles as
// indices into them. The same triangles with the same values, so the same pixels, but llvmpipe
// transforms and lights a sphere's 1,225 vertices instead of 6,912 every frame (the hand's
// three spheres were most of the vertex work of a frame, for mostly a window that does not
// show them).
struct Mesh {
  std::vector<float> vertices, normals;  // xyz per vertex, three per triangle, until uploaded
  GLuint vertex_buffer = 0, normal_buffer = 0, index_buffer = 0;
  GLsizei vertex_count = 0, index_count = 0;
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
      // u x v along the outward normal: counter-clockwise seen from outside, like every mesh here.
      const Eigen::Vector3d u = Eigen::Vector3d::Unit((axis + 1) % 3) * 0.5;
      const Eigen::Vector3d v = Eigen::Vector3d::Unit((axis + 2) % 3) * (0.5 * sign);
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

// px[i] += sigma * noise[i], clamped to 0 to 255 and rounded half up, for n pixels. The compiler
// kept the clamp's branches scalar (a sixth of a frame's render); SSE2 (every x86-64) does 16 a
// step with the same arithmetic: single-precision multiply, add, clamp, +0.5, truncation, so the
// same bytes as the scalar loop that does the rest.
void add_noise(uint8_t* px, const float* noise, std::size_t n, float sigma) {
  std::size_t i = 0;
#ifdef __SSE2__
  const __m128 s = _mm_set1_ps(sigma), lo = _mm_setzero_ps(), hi = _mm_set1_ps(255.0f), half = _mm_set1_ps(0.5f);
  const __m128i zero = _mm_setzero_si128();
  for (; i + 16 <= n; i += 16) {
    const __m128i bytes = _mm_loadu_si128(reinterpret_cast<const __m128i*>(px + i));
    const __m128i w0 = _mm_unpacklo_epi8(bytes, zero), w1 = _mm_unpackhi_epi8(bytes, zero);
    const __m128i d[4] = {_mm_unpacklo_epi16(w0, zero), _mm_unpackhi_epi16(w0, zero), _mm_unpacklo_epi16(w1, zero),
                          _mm_unpackhi_epi16(w1, zero)};
    __m128i r[4];
    for (int k = 0; k < 4; ++k) {
      // (p + s * z): the product rounded to float, then the sum, as the scalar expression.
      __m128 v = _mm_add_ps(_mm_cvtepi32_ps(d[k]), _mm_mul_ps(s, _mm_loadu_ps(noise + i + 4 * k)));
      v = _mm_min_ps(_mm_max_ps(v, lo), hi);
      r[k] = _mm_cvttps_epi32(_mm_add_ps(v, half));
    }
    const __m128i packed = _mm_packus_epi16(_mm_packs_epi32(r[0], r[1]), _mm_packs_epi32(r[2], r[3]));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(px + i), packed);
  }
#endif
  for (; i < n; ++i) {
    const float v = std::clamp(px[i] + sigma * noise[i], 0.0f, 255.0f);
    px[i] = static_cast<uint8_t>(v + 0.5f);
  }
}

// Whether a square of half-side h (m) in the z = 0 plane of X_CS, textured with `texels` across,
// covers at least 1 / 0.7 pixels per texel in every direction at its corners and centre (the
// projection's Jacobian's smaller singular value; the margin covers its variation in between):
// then GL's level of detail is below 0 everywhere on it, and it is magnified all over.
bool magnified_everywhere(const Eigen::Isometry3d& X_CS, double h, double fx, double fy, int texels) {
  const double texel = 2 * h / texels;  // m
  auto pixel = [&](double x, double y) {
    const Eigen::Vector3d p = X_CS * Eigen::Vector3d(x, y, 0);
    return Eigen::Vector2d(fx * p.x() / p.z(), fy * p.y() / p.z());
  };
  for (const Eigen::Vector2d& c : {Eigen::Vector2d(-h, -h), Eigen::Vector2d(h, -h), Eigen::Vector2d(h, h),
                                   Eigen::Vector2d(-h, h), Eigen::Vector2d(0, 0)}) {
    if (!((X_CS * Eigen::Vector3d(c.x(), c.y(), 0)).z() > 0)) return false;
    const Eigen::Vector2d p = pixel(c.x(), c.y());
    Eigen::Matrix2d J;  // pixels per texel
    J.col(0) = pixel(c.x() + texel, c.y()) - p;
    J.col(1) = pixel(c.x(), c.y() + texel) - p;
    const double smallest = Eigen::JacobiSVD<Eigen::Matrix2d>(J).singularValues()(1);
    if (!(smallest * 0.7 >= 1.0)) return false;
  }
  return true;
}

void multiply(const Eigen::Isometry3d& X) {
  const Eigen::Matrix4d M = X.matrix();
  glMultMatrixd(M.data());  // column-major, as GL wants
}

// An OSMesa context and the framebuffer it renders into. OSMesa (Mesa 22) keeps one framebuffer
// per context and, whenever OSMesaMakeCurrent is given another size, frees it and makes a new
// one, which llvmpipe clears page by fresh page: 29 ms for the whole palm frame at 2 x
// supersampling, 2.5 ms for a 320 x 320 window, where drawing the window takes 4 ms. So a
// framebuffer, once made, is kept, and a frame is drawn in its top-left corner (the viewport).
struct Target {
  OSMesaContext context = nullptr;
  std::vector<uint8_t> buffer;  // RGBA, width x height, row 0 at the top
  int width = 0, height = 0;    // px of the framebuffer (supersampled)
  Target() = default;
  Target(const Target&) = delete;
  Target& operator=(const Target&) = delete;
  ~Target() {
    if (context) OSMesaDestroyContext(context);
  }
};

}  // namespace

struct Renderer::Impl {
  // Two contexts sharing their textures and buffer objects: one for whole frames (their size
  // fixed by the camera), one for windows (its framebuffer grown to the largest window that
  // needs it, and made anew smaller only when a window needs less than half of it), so that a
  // run that reads windows and now and then a whole frame, or a video's whole frames and a
  // window, never makes a framebuffer anew.
  Target whole, window;
  cv::Mat reduced;  // the buffer at the camera's resolution, RGBA, kept between frames
  int supersampling = 2;
  filter::Rng rng;
  std::vector<float> noise;
  explicit Impl(std::uint64_t seed) : rng(seed, 0x72656e646572ULL) {}
  Mesh box, cylinder, sphere;
  std::map<int, GLuint> tag_textures;
  // Tag family geometry: the full tag image is total_width cells, the black square width_at_border.
  double tag_extent = 10.0 / 8.0;
  int tag_texels = 160;  // the tag texture's side

  GLuint texture_of(int id) {
    auto it = tag_textures.find(id);
    if (it != tag_textures.end()) return it->second;
    const cv::Mat img = tag_image(id, 16);
    tag_texels = img.cols;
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
  cv::Mat render(const std::vector<Drawable>& scene, const Eigen::Isometry3d& X_WC,
                 const hal::CameraIntrinsics& camera, const ImageEffects& fx, const cv::Rect& region);
  // The buffer objects of a mesh, made at its first draw (a context must be current; the two
  // contexts share them).
  static void upload(Mesh* m) {
    std::map<std::array<uint32_t, 6>, uint32_t> seen;
    std::vector<float> vertices, normals;
    std::vector<uint32_t> indices;
    for (std::size_t i = 0; i < m->vertices.size(); i += 3) {
      std::array<uint32_t, 6> key;
      std::memcpy(key.data(), &m->vertices[i], 3 * sizeof(float));
      std::memcpy(key.data() + 3, &m->normals[i], 3 * sizeof(float));
      const auto [it, fresh] = seen.emplace(key, static_cast<uint32_t>(vertices.size() / 3));
      if (fresh) {
        vertices.insert(vertices.end(), &m->vertices[i], &m->vertices[i] + 3);
        normals.insert(normals.end(), &m->normals[i], &m->normals[i] + 3);
      }
      indices.push_back(it->second);
    }
    auto buffer = [](GLenum target, const auto& data) {
      GLuint id = 0;
      glGenBuffers(1, &id);
      glBindBuffer(target, id);
      glBufferData(target, static_cast<GLsizeiptr>(data.size() * sizeof(data[0])), data.data(), GL_STATIC_DRAW);
      return id;
    };
    m->vertex_buffer = buffer(GL_ARRAY_BUFFER, vertices);
    m->normal_buffer = buffer(GL_ARRAY_BUFFER, normals);
    m->index_buffer = buffer(GL_ELEMENT_ARRAY_BUFFER, indices);
    m->vertex_count = static_cast<GLsizei>(vertices.size() / 3);
    m->index_count = static_cast<GLsizei>(indices.size());
    m->vertices = {}, m->normals = {};  // in the buffers now
  }
  void draw(Mesh& m) {
    if (m.index_buffer == 0) upload(&m);
    glBindBuffer(GL_ARRAY_BUFFER, m.vertex_buffer);
    glVertexPointer(3, GL_FLOAT, 0, nullptr);
    glBindBuffer(GL_ARRAY_BUFFER, m.normal_buffer);
    glNormalPointer(GL_FLOAT, 0, nullptr);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, m.index_buffer);
    glDrawRangeElements(GL_TRIANGLES, 0, m.vertex_count - 1, m.index_count, GL_UNSIGNED_INT, nullptr);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
  }
};

Renderer::Renderer(std::uint64_t seed, int supersampling) : impl_(std::make_unique<Impl>(seed)) {
  if (supersampling < 1 || supersampling > 4)
    throw std::invalid_argument("renderer: supersampling must be 1 to 4");
  Impl& m = *impl_;
  m.supersampling = supersampling;
  const int attributes[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24,
                            OSMESA_PROFILE, OSMESA_COMPAT_PROFILE, 0};
  m.whole.context = OSMesaCreateContextAttribs(attributes, nullptr);
  if (m.whole.context != nullptr) m.window.context = OSMesaCreateContextAttribs(attributes, m.whole.context);
  if (m.whole.context == nullptr || m.window.context == nullptr)
    throw std::runtime_error("renderer: OSMesa could not create a compatibility context");
  m.box = unit_box();
  m.cylinder = unit_cylinder(64);
  m.sphere = unit_sphere(24, 48);
}

Renderer::~Renderer() = default;

cv::Mat Renderer::render(const std::vector<Drawable>& scene, const Eigen::Isometry3d& X_WC,
                         const hal::CameraIntrinsics& camera, const ImageEffects& fx) {
  camera.validate();
  return impl_->render(scene, X_WC, camera, fx, cv::Rect(0, 0, camera.width, camera.height));
}

cv::Mat Renderer::render(const std::vector<Drawable>& scene, const Eigen::Isometry3d& X_WC,
                         const hal::CameraIntrinsics& camera, const ImageEffects& fx, const cv::Rect& region) {
  camera.validate();
  const cv::Rect clipped = region & cv::Rect(0, 0, camera.width, camera.height);
  if (clipped.empty())
    throw std::invalid_argument("renderer: the region (" + std::to_string(region.x) + ", " + std::to_string(region.y) +
                                ", " + std::to_string(region.width) + " x " + std::to_string(region.height) +
                                ") has no pixel in the " + std::to_string(camera.width) + " x " +
                                std::to_string(camera.height) + " image");
  return impl_->render(scene, X_WC, camera, fx, clipped);
}

cv::Mat Renderer::Impl::render(const std::vector<Drawable>& scene, const Eigen::Isometry3d& X_WC,
                               const hal::CameraIntrinsics& camera, const ImageEffects& fx, const cv::Rect& region) {
  Impl& m = *this;
  const cv::Rect image(0, 0, camera.width, camera.height);
  const bool whole = region == image;
  // What is drawn: the region, and around it what its blur reaches (OpenCV's 8-bit Gaussian
  // kernel reaches 3 sigma; one pixel more), within the image.
  const int reach = fx.blur_sigma > 0 ? static_cast<int>(std::ceil(3 * fx.blur_sigma)) + 1 : 0;
  const cv::Rect drawn =
      whole ? image
            : cv::Rect(region.x - reach, region.y - reach, region.width + 2 * reach, region.height + 2 * reach) & image;
  const int ss = m.supersampling;
  const int W = drawn.width * ss, H = drawn.height * ss;
  Target& t = whole ? m.whole : m.window;
  if (W > t.width || H > t.height || 2.0 * W * H < 1.0 * t.width * t.height) {
    // Sides in steps of 64 px (llvmpipe's tiles), within the supersampled image, so that a
    // window growing a few pixels a frame is not a new framebuffer each time.
    t.width = whole ? W : std::min(image.width * ss, (W + 63) / 64 * 64);
    t.height = whole ? H : std::min(image.height * ss, (H + 63) / 64 * 64);
    t.buffer.resize(static_cast<std::size_t>(t.width) * t.height * 4);
  }
  if (!OSMesaMakeCurrent(t.context, t.buffer.data(), GL_UNSIGNED_BYTE, t.width, t.height))
    throw std::runtime_error("renderer: OSMesaMakeCurrent failed for " + std::to_string(t.width) + " x " +
                             std::to_string(t.height));
  OSMesaPixelStore(OSMESA_Y_UP, 0);  // row 0 at the top: the buffer maps straight onto cv::Mat

  // The frame in the framebuffer's top-left W x H (GL counts rows from the bottom). The clear
  // takes the whole framebuffer, at most twice the frame: a scissor to the frame made llvmpipe
  // 0.3 to 0.5 ms a frame slower.
  glViewport(0, t.height - H, W, H);
  glClearColor(0.35f, 0.37f, 0.40f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  // Back faces are culled: every mesh is closed and wound counter-clockwise seen from outside, so
  // its faces turned away are hidden behind its own front faces and need not be shaded (half the
  // object's fragments). The projection's y flip turns OpenCV's y down into GL's y up, the same
  // image: a face counter-clockwise seen from the camera is counter-clockwise on screen.
  glEnable(GL_CULL_FACE);
  glCullFace(GL_BACK);
  glFrontFace(GL_CCW);

  // Projection straight from OpenCV's camera frame (x right, y down, z forward) to clip space:
  // a pixel centre (u, v) of the supersampled image lands on the centre of GL's pixel.
  const double fxs = camera.fx * ss, fys = camera.fy * ss;
  // A window of the image: the principal point shifted by the window's origin, whole pixels.
  const double cxs = ss * (camera.cx - drawn.x + 0.5) - 0.5, cys = ss * (camera.cy - drawn.y + 0.5) - 0.5;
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
  // One-sided: the normal given is used as it is (back faces are culled, and the tag's quad is
  // seen from its face).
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
        glDisable(GL_CULL_FACE);  // one quad, seen from its face
        glEnable(GL_POLYGON_OFFSET_FILL);
        glPolygonOffset(-2.0f, -8.0f);
        glColor3f(1, 1, 1);
        glEnable(GL_TEXTURE_2D);
        glBindTexture(GL_TEXTURE_2D, m.texture_of(d.tag_id));
        // Where the tag is magnified all over (more than a pixel per texel: GL then filters with
        // the magnification filter alone), the mipmaps are not looked at, and leaving them out
        // spares llvmpipe the level of detail per pixel: the same pixels, a sixth faster.
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER,
                        magnified_everywhere(X_CW * d.X_WS, h, fxs, fys, m.tag_texels) ? GL_LINEAR
                                                                                      : GL_LINEAR_MIPMAP_LINEAR);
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
        glEnable(GL_CULL_FACE);
        break;
      }
    }
    glPopMatrix();
  }
  glFinish();  // the pixels reach the buffer only here

  // Down to the camera's pixels, then to BGR: the area average is per channel, so averaging the
  // RGBA buffer and dropping alpha after gives the same bytes as converting first, on a quarter
  // of the pixels (at 2 x supersampling).
  cv::Mat rgba(H, W, CV_8UC4, t.buffer.data(), static_cast<std::size_t>(t.width) * 4), small;
  if (ss > 1) {
    cv::resize(rgba, m.reduced, drawn.size(), 0, 0, cv::INTER_AREA);
    cv::cvtColor(m.reduced, small, cv::COLOR_RGBA2BGR);
  } else {
    cv::cvtColor(rgba, small, cv::COLOR_RGBA2BGR);
  }
  if (fx.blur_sigma > 0) cv::GaussianBlur(small, small, cv::Size(0, 0), fx.blur_sigma);
  cv::Mat out;
  if (whole) {
    out = small;
  } else {
    out = cv::Mat::zeros(camera.height, camera.width, CV_8UC3);
    small(cv::Rect(region.tl() - drawn.tl(), region.size())).copyTo(out(region));
  }
  if (fx.pixel_noise > 0) {
    // Additive Gaussian noise per pixel and channel, from the seeded batched generator (OpenCV's
    // own normal generator took 25 ms a frame here): the region's rows, in order.
    const std::size_t row = static_cast<std::size_t>(region.width) * out.channels();
    const std::size_t count = row * static_cast<std::size_t>(region.height);
    m.noise.resize(count);
    m.rng.fill_normal(m.noise.data(), count);
    const float sigma = static_cast<float>(fx.pixel_noise);
    for (int y = 0; y < region.height; ++y) {
      uint8_t* px = out.ptr<uint8_t>(region.y + y) + static_cast<std::size_t>(region.x) * out.channels();
      const float* nz = m.noise.data() + row * static_cast<std::size_t>(y);
      add_noise(px, nz, row, sigma);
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

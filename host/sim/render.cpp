// Software rasterizer behind sim::Renderer (see render.h and docs/rendering.md).
//
// Per frame: clear the super-sampled buffers; for each shape, pick a unit mesh (level of detail
// from its projected radius), transform its vertices to the camera frame with per-vertex
// Lambert intensity, clip triangles against the near plane (and a guard band), snap to 8-bit
// sub-pixel fixed point, and fill with integer edge functions (top-left rule) and a 1/z
// z-buffer, interpolating intensity and texture coordinates perspective-correctly. Then project
// every shape onto each textured box's top plane along the light and mark the covered samples
// of that face as shadowed, and box-filter the S x S samples down to 8-bit RGB.
//
// Determinism: only +, -, *, / and sqrt (IEEE-exact) feed pixel decisions; this file is
// compiled with -ffp-contract=off; coverage is decided in integers; ties in depth keep the
// earlier shape.
#include "sim/render.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "sim/mesh.h"
#include "sim/texture.h"
#include "util/error.h"

namespace dpga::sim {
namespace {

constexpr int kSubBits = 8;  // sub-pixel precision of snapped vertices
constexpr int64_t kOne = int64_t{1} << kSubBits;
constexpr int kMaxReceivers = 254;

struct Mat3 {
  double m[3][3];
};
struct Vec3 {
  double x, y, z;
};

Mat3 rotation_of(const Eigen::Isometry3d& t) {
  Mat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.m[i][j] = t.linear()(i, j);
  return r;
}
Vec3 translation_of(const Eigen::Isometry3d& t) {
  return {t.translation().x(), t.translation().y(), t.translation().z()};
}
// Explicit scalar products in a fixed order (Eigen may vectorize sums differently per platform).
Mat3 mul(const Mat3& a, const Mat3& b) {
  Mat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.m[i][j] = (a.m[i][0] * b.m[0][j] + a.m[i][1] * b.m[1][j]) + a.m[i][2] * b.m[2][j];
  return r;
}
Vec3 mul(const Mat3& a, const Vec3& v) {
  return {(a.m[0][0] * v.x + a.m[0][1] * v.y) + a.m[0][2] * v.z, (a.m[1][0] * v.x + a.m[1][1] * v.y) + a.m[1][2] * v.z,
          (a.m[2][0] * v.x + a.m[2][1] * v.y) + a.m[2][2] * v.z};
}
Vec3 mul_transposed(const Mat3& a, const Vec3& v) {
  return {(a.m[0][0] * v.x + a.m[1][0] * v.y) + a.m[2][0] * v.z, (a.m[0][1] * v.x + a.m[1][1] * v.y) + a.m[2][1] * v.z,
          (a.m[0][2] * v.x + a.m[1][2] * v.y) + a.m[2][2] * v.z};
}
Mat3 transposed(const Mat3& a) {
  Mat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.m[i][j] = a.m[j][i];
  return r;
}
Vec3 add(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
double dot(const Vec3& a, const Vec3& b) { return (a.x * b.x + a.y * b.y) + a.z * b.z; }
Vec3 normalized(const Eigen::Vector3d& v, const char* what) {
  const double n = std::sqrt((v.x() * v.x() + v.y() * v.y()) + v.z() * v.z());
  require(std::isfinite(n) && n > 0, std::string("render: ") + what + " must be a finite non-zero vector");
  return {v.x() / n, v.y() / n, v.z() / n};
}

// A vertex in the camera frame with its shading attributes.
struct CamVert {
  float x, y, z;
  float I;     // light intensity
  float u, v;  // texture coordinates
};

// A vertex snapped to the super-sampled pixel grid, attributes divided by z.
struct ScreenVert {
  int64_t X, Y;  // fixed point, kSubBits fraction bits
  float iz;      // 1 / z
  float Iz, uz, vz;
};

// Affine function a0 + A (x - x0) + B (y - y0) over the sample grid.
struct Plane {
  float a0, A, B;
  float at(float dx, float dy) const { return a0 + A * dx + B * dy; }
};

// Shape-independent per-frame geometry.
struct Frame {
  int W, H, S;                 // super-sampled size, factor
  double fx, fy, cx, cy;       // intrinsics on the super-sampled grid
  double near_z;
  double guard;                // guard band [samples] beyond the image before clipping is needed
  double clip[5][4];           // clip planes a x + b y + c z + d >= 0 (camera frame)
};

// Returns false when the projection leaves the guard band.
bool project(const Frame& f, const CamVert& c, ScreenVert& s) {
  const double inv = 1.0 / static_cast<double>(c.z);
  const double px = f.fx * static_cast<double>(c.x) * inv + f.cx;
  const double py = f.fy * static_cast<double>(c.y) * inv + f.cy;
  const bool inside = px >= -f.guard && px <= f.W - 1 + f.guard && py >= -f.guard && py <= f.H - 1 + f.guard;
  s.X = static_cast<int64_t>(std::floor(px * static_cast<double>(kOne) + 0.5));
  s.Y = static_cast<int64_t>(std::floor(py * static_cast<double>(kOne) + 0.5));
  s.iz = static_cast<float>(inv);
  s.Iz = static_cast<float>(c.I * inv);
  s.uz = static_cast<float>(c.u * inv);
  s.vz = static_cast<float>(c.v * inv);
  return inside;
}

// Fills the front-facing triangle (a, b, c) on the sample grid: calls fn.setup(v) once with the
// vertices in positive orientation, then fn.sample(index, dx, dy) for each covered sample with
// its offset from v[0]. Front-facing (counter-clockwise seen from outside) = negative signed
// area in the y-down pixel frame; back faces and degenerate triangles are skipped. Returns
// whether the triangle was front-facing.
template <class Fn>
bool fill_triangle(const Frame& f, const ScreenVert& a, const ScreenVert& b, const ScreenVert& c, Fn& fn) {
  const int64_t area = (b.X - a.X) * (c.Y - a.Y) - (b.Y - a.Y) * (c.X - a.X);
  if (area >= 0) return false;
  const ScreenVert v[3] = {a, c, b};  // positive orientation
  int64_t min_x = std::min(v[0].X, std::min(v[1].X, v[2].X)), max_x = std::max(v[0].X, std::max(v[1].X, v[2].X));
  int64_t min_y = std::min(v[0].Y, std::min(v[1].Y, v[2].Y)), max_y = std::max(v[0].Y, std::max(v[1].Y, v[2].Y));
  // Samples sit at integer grid positions: ceil of the min, floor of the max (arithmetic shifts).
  const int64_t x0 = std::max<int64_t>(0, (min_x + kOne - 1) >> kSubBits);
  const int64_t x1 = std::min<int64_t>(f.W - 1, max_x >> kSubBits);
  const int64_t y0 = std::max<int64_t>(0, (min_y + kOne - 1) >> kSubBits);
  const int64_t y1 = std::min<int64_t>(f.H - 1, max_y >> kSubBits);
  if (x0 > x1 || y0 > y1) return true;
  fn.setup(v);
  // Edge k runs v[k] -> v[k+1]; E_k(p) = dx (p.y - a.y) - dy (p.x - a.x) > 0 inside. Top-left
  // rule: samples exactly on a top edge (dy == 0, dx > 0) or a left edge (dy < 0) are inside.
  int64_t ex[3], ey[3], bias[3];
  for (int k = 0; k < 3; ++k) {
    const ScreenVert& p = v[k];
    const ScreenVert& q = v[(k + 1) % 3];
    ex[k] = q.X - p.X;
    ey[k] = q.Y - p.Y;
    const bool top_left = (ey[k] == 0 && ex[k] > 0) || ey[k] < 0;
    bias[k] = top_left ? 0 : -1;
  }
  const float ox = static_cast<float>(static_cast<double>(v[0].X) / kOne);
  const float oy = static_cast<float>(static_cast<double>(v[0].Y) / kOne);
  for (int64_t y = y0; y <= y1; ++y) {
    const int64_t py = y << kSubBits, px = x0 << kSubBits;
    // Along the row E_k(x0 + n) = e - step n with step = dy_k * kOne; solve E_k >= 0 for the
    // span [n_lo, n_hi] exactly in integers (the same samples a per-sample test would take).
    int64_t n_lo = 0, n_hi = x1 - x0;
    for (int k = 0; k < 3; ++k) {
      const int64_t e = ex[k] * (py - v[k].Y) - ey[k] * (px - v[k].X) + bias[k];
      const int64_t step = ey[k] * kOne;
      if (step == 0) {
        if (e < 0) n_hi = -1;
      } else if (step > 0) {
        n_hi = e < 0 ? -1 : std::min(n_hi, e / step);
      } else if (e < 0) {
        n_lo = std::max(n_lo, (-e - step - 1) / -step);  // ceil(-e / |step|)
      }
    }
    const float dy = static_cast<float>(y) - oy;
    size_t index = static_cast<size_t>(y) * f.W + static_cast<size_t>(x0 + n_lo);
    for (int64_t x = x0 + n_lo; x <= x0 + n_hi; ++x, ++index) fn.sample(index, static_cast<float>(x) - ox, dy);
  }
  return true;
}

// Clips (a, b, c) against the near plane and guard band when needed, projects and fills it.
// Returns the number of front-facing triangles filled.
template <class Fn>
int draw_triangle(const Frame& f, const CamVert& a, const CamVert& b, const CamVert& c, Fn& fn) {
  const float nz = static_cast<float>(f.near_z);
  if (a.z >= nz && b.z >= nz && c.z >= nz) {
    ScreenVert s[3];
    const bool inside = project(f, a, s[0]) & project(f, b, s[1]) & project(f, c, s[2]);
    if (inside) return fill_triangle(f, s[0], s[1], s[2], fn) ? 1 : 0;
  } else if (a.z < nz && b.z < nz && c.z < nz) {
    return 0;
  }
  // Sutherland-Hodgman in the camera frame; attributes are affine there, so lerp is exact.
  CamVert buf[2][9];
  int n = 3;
  buf[0][0] = a;
  buf[0][1] = b;
  buf[0][2] = c;
  int cur = 0;
  for (int p = 0; p < 5 && n >= 3; ++p) {
    const double* pl = f.clip[p];
    auto dist = [pl](const CamVert& v) { return (pl[0] * v.x + pl[1] * v.y) + (pl[2] * v.z + pl[3]); };
    int m = 0;
    const CamVert* in = buf[cur];
    CamVert* out = buf[1 - cur];
    for (int i = 0; i < n; ++i) {
      const CamVert& p0 = in[i];
      const CamVert& p1 = in[(i + 1) % n];
      const double d0 = dist(p0), d1 = dist(p1);
      if (d0 >= 0) out[m++] = p0;
      if ((d0 >= 0) != (d1 >= 0)) {
        const double t = d0 / (d0 - d1);
        auto lerp = [t](float u, float v) { return static_cast<float>(u + t * (v - u)); };
        out[m++] = CamVert{lerp(p0.x, p1.x), lerp(p0.y, p1.y), lerp(p0.z, p1.z),
                           lerp(p0.I, p1.I), lerp(p0.u, p1.u), lerp(p0.v, p1.v)};
      }
    }
    n = m;
    cur = 1 - cur;
  }
  if (n < 3) return 0;
  ScreenVert s[9];
  for (int i = 0; i < n; ++i) {
    CamVert v = buf[cur][i];
    if (v.z < nz) v.z = nz;  // rounding in the lerp must not put a vertex behind the near plane
    project(f, v, s[i]);
  }
  int filled = 0;
  for (int i = 1; i + 1 < n; ++i) filled += fill_triangle(f, s[0], s[i], s[i + 1], fn) ? 1 : 0;
  return filled;
}

// Bilinear fetch from a packed texture with 8-bit weights in integers (two channels per 32-bit
// word in the horizontal step). Same texture coordinate convention as sample_bilinear().
inline void sample_packed(const uint32_t* px, int w, int h, float u, float v, float out[3]) {
  float tx = u * static_cast<float>(w) - 0.5f, ty = v * static_cast<float>(h) - 0.5f;
  tx = tx < 0.f ? 0.f : (tx > static_cast<float>(w - 1) ? static_cast<float>(w - 1) : tx);
  ty = ty < 0.f ? 0.f : (ty > static_cast<float>(h - 1) ? static_cast<float>(h - 1) : ty);
  const int x0 = static_cast<int>(tx), y0 = static_cast<int>(ty);
  const uint32_t wx = static_cast<uint32_t>((tx - static_cast<float>(x0)) * 256.f);
  const uint32_t wy = static_cast<uint32_t>((ty - static_cast<float>(y0)) * 256.f);
  const int x1 = x0 + 1 < w ? x0 + 1 : x0;
  const size_t r0 = static_cast<size_t>(y0) * w, r1 = static_cast<size_t>(y0 + 1 < h ? y0 + 1 : y0) * w;
  auto row = [wx](uint32_t a, uint32_t b, uint32_t& rb, uint32_t& g) {
    rb = (a & 0xFF00FFu) * (256 - wx) + (b & 0xFF00FFu) * wx;  // each 16-bit lane <= 255 * 256
    g = ((a >> 8) & 0xFFu) * (256 - wx) + ((b >> 8) & 0xFFu) * wx;
  };
  uint32_t rb0, g0, rb1, g1;
  row(px[r0 + x0], px[r0 + x1], rb0, g0);
  row(px[r1 + x0], px[r1 + x1], rb1, g1);
  const uint32_t iy = 256 - wy;
  const uint32_t r = (rb0 & 0xFFFFu) * iy + (rb1 & 0xFFFFu) * wy;
  const uint32_t g = g0 * iy + g1 * wy;
  const uint32_t b = (rb0 >> 16) * iy + (rb1 >> 16) * wy;
  const float k = 1.f / (255.f * 65536.f);
  out[0] = static_cast<float>(r) * k;
  out[1] = static_cast<float>(g) * k;
  out[2] = static_cast<float>(b) * k;
}

// Colour pass: depth test, perspective-correct intensity (and texture), write colour.
struct ColorFill {
  float* depth;
  float* color;
  uint8_t* receiver;
  float albedo[3];
  const uint32_t* texture = nullptr;  // packed texels, or null for the albedo
  int tex_w = 0, tex_h = 0;
  uint8_t receiver_id = 0;
  Plane iz{}, Iz{}, uz{}, vz{};

  static Plane plane(const ScreenVert v[3], float ScreenVert::*attr) {
    const double dx1 = static_cast<double>(v[1].X - v[0].X) / kOne, dy1 = static_cast<double>(v[1].Y - v[0].Y) / kOne;
    const double dx2 = static_cast<double>(v[2].X - v[0].X) / kOne, dy2 = static_cast<double>(v[2].Y - v[0].Y) / kOne;
    const double det = dx1 * dy2 - dx2 * dy1;
    const double d1 = static_cast<double>(v[1].*attr) - v[0].*attr, d2 = static_cast<double>(v[2].*attr) - v[0].*attr;
    return Plane{v[0].*attr, static_cast<float>((d1 * dy2 - d2 * dy1) / det), static_cast<float>((d2 * dx1 - d1 * dx2) / det)};
  }
  void setup(const ScreenVert v[3]) {
    iz = plane(v, &ScreenVert::iz);
    Iz = plane(v, &ScreenVert::Iz);
    if (texture) {
      uz = plane(v, &ScreenVert::uz);
      vz = plane(v, &ScreenVert::vz);
    }
  }
  void sample(size_t i, float dx, float dy) {
    const float z_inv = iz.at(dx, dy);
    if (!(z_inv > depth[i])) return;  // nearer wins; ties keep the earlier shape
    depth[i] = z_inv;
    const float w = 1.f / z_inv;
    const float I = Iz.at(dx, dy) * w;
    float rgb[3] = {albedo[0], albedo[1], albedo[2]};
    if (texture) sample_packed(texture, tex_w, tex_h, uz.at(dx, dy) * w, vz.at(dx, dy) * w, rgb);
    float* out = color + 3 * i;
    for (int c = 0; c < 3; ++c) {
      const float v = rgb[c] * I;
      out[c] = v < 1.f ? v : 1.f;
    }
    receiver[i] = receiver_id;
  }
};

// Shadow pass: marks the samples where receiver `id` is visible.
struct ShadowFill {
  const uint8_t* receiver;
  uint8_t* shadow;
  uint8_t id;
  void setup(const ScreenVert*) {}
  void sample(size_t i, float, float) {
    if (receiver[i] == id) shadow[i] = 1;
  }
};

// The shape's unit mesh and scales (see mesh.h).
struct ShapeMesh {
  const UnitMesh* mesh;
  float sx, sy, sz, h;
  double bound_radius;  // bounding sphere about the shape origin
};

ShapeMesh shape_mesh(const Shape& s, int level) {
  const UnitMeshes& um = unit_meshes();
  const double a = s.size.x(), b = s.size.y(), c = s.size.z();
  switch (s.kind) {
    case Shape::Kind::Box:
      return {&um.box, float(a), float(b), float(c), 0.f, std::sqrt((a * a + b * b) + c * c)};
    case Shape::Kind::Sphere:
      return {&um.sphere[level], float(a), float(a), float(a), 0.f, a};
    case Shape::Kind::Cylinder:
      return {&um.cylinder[level], float(a), float(a), float(b), 0.f, std::sqrt(a * a + b * b)};
    case Shape::Kind::Capsule:
    default:
      return {&um.capsule[level], float(a), float(a), float(a), float(b), a + b};
  }
}

void check_shape(const Shape& s, size_t index) {
  const auto& m = s.world_from_shape.matrix();
  bool finite = true;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 4; ++j) finite = finite && std::isfinite(m(i, j));
  require(finite, "render: shape " + std::to_string(index) + " has a non-finite pose");
  const int used = s.kind == Shape::Kind::Box ? 3 : (s.kind == Shape::Kind::Sphere ? 1 : 2);
  for (int i = 0; i < used; ++i)
    require(std::isfinite(s.size[i]) && s.size[i] >= 0,
            "render: shape " + std::to_string(index) + " has a negative or non-finite size");
  require(s.color.allFinite(), "render: shape " + std::to_string(index) + " has a non-finite colour");
  if (s.texture)
    require(s.texture->width > 0 && s.texture->height > 0 &&
                s.texture->rgb.size() == static_cast<size_t>(s.texture->width) * s.texture->height * 3,
            "render: shape " + std::to_string(index) + " has a texture whose size does not match its pixels");
}

bool is_receiver(const Shape& s) { return s.kind == Shape::Kind::Box && s.texture != nullptr; }

}  // namespace

const Renderer::PackedTexture& Renderer::packed(const Texture& t) {
  for (PackedTexture& p : textures_)
    if (p.source == &t) {
      if (p.width == t.width && p.height == t.height && p.rgb == t.rgb) return p;
      textures_.erase(textures_.begin() + (&p - textures_.data()));
      break;
    }
  if (textures_.size() >= 16) textures_.erase(textures_.begin());  // bounded: oldest goes
  PackedTexture p;
  p.source = &t;
  p.width = t.width;
  p.height = t.height;
  p.rgb = t.rgb;
  p.rgbx.resize(static_cast<size_t>(t.width) * t.height);
  for (size_t i = 0; i < p.rgbx.size(); ++i)
    p.rgbx[i] = uint32_t{t.rgb[3 * i]} | uint32_t{t.rgb[3 * i + 1]} << 8 | uint32_t{t.rgb[3 * i + 2]} << 16;
  textures_.push_back(std::move(p));
  return textures_.back();
}

Renderer::Renderer(const Camera& camera, const RenderOptions& options) : camera_(camera), options_(options) {
  require(camera.width > 0 && camera.height > 0 && camera.width <= 8192 && camera.height <= 8192,
          "render: camera size must be 1..8192 pixels per side");
  require(std::isfinite(camera.fx) && std::isfinite(camera.fy) && camera.fx > 0 && camera.fy > 0 &&
              std::isfinite(camera.cx) && std::isfinite(camera.cy),
          "render: camera needs positive finite focal lengths and a finite principal point");
  require(options.supersample >= 1 && options.supersample <= 4, "render: supersample must be 1..4");
  require(std::isfinite(options.near_clip) && options.near_clip > 0, "render: near_clip must be > 0");
}

void Renderer::render(const Scene& scene, std::vector<uint8_t>& rgb) {
  stats_ = RenderStats{};
  Frame f;
  f.S = options_.supersample;
  f.W = camera_.width * f.S;
  f.H = camera_.height * f.S;
  // Sample (i, j) of pixel (u, v) sits at u + (i + 0.5) / S - 0.5: pixel centres stay at integers.
  f.fx = camera_.fx * f.S;
  f.fy = camera_.fy * f.S;
  f.cx = (camera_.cx + 0.5) * f.S - 0.5;
  f.cy = (camera_.cy + 0.5) * f.S - 0.5;
  f.near_z = options_.near_clip;
  f.guard = 2.0 * std::max(f.W, f.H);
  const double planes[5][4] = {{0, 0, 1, -f.near_z},
                               {f.fx, 0, f.cx + f.guard, 0},
                               {-f.fx, 0, f.W - 1 + f.guard - f.cx, 0},
                               {0, f.fy, f.cy + f.guard, 0},
                               {0, -f.fy, f.H - 1 + f.guard - f.cy, 0}};
  for (int p = 0; p < 5; ++p)
    for (int k = 0; k < 4; ++k) f.clip[p][k] = planes[p][k];
  // View frustum side planes through the camera centre (unit normals), for culling whole shapes.
  Vec3 side[4] = {{f.fx, 0, f.cx + 0.5}, {-f.fx, 0, f.W - 0.5 - f.cx}, {0, f.fy, f.cy + 0.5}, {0, -f.fy, f.H - 0.5 - f.cy}};
  for (Vec3& n : side) {
    const double len = std::sqrt(dot(n, n));
    n = {n.x / len, n.y / len, n.z / len};
  }

  require(std::isfinite(scene.ambient) && std::isfinite(scene.key_light) && std::isfinite(scene.fill_light) &&
              std::isfinite(scene.shadow_strength) && scene.background.allFinite(),
          "render: scene lights, shadow strength and background must be finite");
  const size_t samples = static_cast<size_t>(f.W) * f.H;
  depth_.assign(samples, 0.f);
  color_.resize(samples * 3);
  for (size_t i = 0; i < samples; ++i)
    for (int c = 0; c < 3; ++c) color_[3 * i + c] = scene.background[c];
  receiver_.assign(samples, 0);

  const Mat3 R_wc = rotation_of(camera_.world_from_cam);
  const Vec3 t_wc = translation_of(camera_.world_from_cam);
  const Mat3 R_cw = transposed(R_wc);
  const Vec3 mt = mul(R_cw, t_wc);
  const Vec3 t_cw = {-mt.x, -mt.y, -mt.z};
  const Vec3 L = normalized(scene.light_dir, "light_dir");
  const Vec3 F = normalized(scene.fill_dir, "fill_dir");
  const Vec3 to_key = {-L.x, -L.y, -L.z}, to_fill = {-F.x, -F.y, -F.z};

  // Level of detail from the radius in samples at the shape's depth (nearest level at the camera).
  auto level_of = [&](const Shape& s, double z) {
    if (s.kind == Shape::Kind::Box) return 0;
    return mesh_level_for_radius(f.fy * s.size.x() / std::max(z, f.near_z));
  };

  std::vector<CamVert> verts;
  std::vector<char> below;            // shadow pass: vertex under the receiving face
  std::vector<int> receivers;         // shape indices of the shadow receivers
  std::vector<float> receiver_ratio;  // shadowed / lit intensity per receiver
  for (size_t k = 0; k < scene.shapes.size(); ++k) {
    const Shape& s = scene.shapes[k];
    check_shape(s, k);
    uint8_t rid = 0;
    if (is_receiver(s) && receivers.size() < static_cast<size_t>(kMaxReceivers)) {
      receivers.push_back(static_cast<int>(k));
      rid = static_cast<uint8_t>(receivers.size());
    }
    const Mat3 R_ws = rotation_of(s.world_from_shape);
    const Vec3 t_ws = translation_of(s.world_from_shape);
    const Mat3 R = mul(R_cw, R_ws);
    const Vec3 t = add(mul(R_cw, t_ws), t_cw);
    const Vec3 key_local = mul_transposed(R_ws, to_key), fill_local = mul_transposed(R_ws, to_fill);
    if (rid) {
      // The receiver's +z face is flat: its lit and shadowed intensities are constants.
      const double lit_key = scene.key_light * std::max(0.0, key_local.z);
      const double lit = scene.ambient + lit_key + scene.fill_light * std::max(0.0, fill_local.z);
      receiver_ratio.push_back(lit > 0 ? static_cast<float>((lit - scene.shadow_strength * lit_key) / lit) : 1.f);
    }
    const ShapeMesh sm = shape_mesh(s, level_of(s, t.z));
    bool culled = t.z + sm.bound_radius < f.near_z;
    for (const Vec3& n : side) culled = culled || dot(n, t) < -sm.bound_radius;
    if (culled) {
      ++stats_.shapes_culled;
      continue;
    }
    ++stats_.shapes_drawn;

    const UnitMesh& mesh = *sm.mesh;
    verts.resize(mesh.vertices.size());
    const float Rf[3][3] = {{float(R.m[0][0]), float(R.m[0][1]), float(R.m[0][2])},
                            {float(R.m[1][0]), float(R.m[1][1]), float(R.m[1][2])},
                            {float(R.m[2][0]), float(R.m[2][1]), float(R.m[2][2])}};
    const float tf[3] = {float(t.x), float(t.y), float(t.z)};
    const float kl[3] = {float(key_local.x), float(key_local.y), float(key_local.z)};
    const float fl[3] = {float(fill_local.x), float(fill_local.y), float(fill_local.z)};
    for (size_t i = 0; i < mesh.vertices.size(); ++i) {
      const MeshVertex& mv = mesh.vertices[i];
      const float p[3] = {sm.sx * mv.ux, sm.sy * mv.uy, sm.sz * mv.uz + mv.cap * sm.h};
      CamVert& c = verts[i];
      c.x = (Rf[0][0] * p[0] + Rf[0][1] * p[1]) + Rf[0][2] * p[2] + tf[0];
      c.y = (Rf[1][0] * p[0] + Rf[1][1] * p[1]) + Rf[1][2] * p[2] + tf[1];
      c.z = (Rf[2][0] * p[0] + Rf[2][1] * p[1]) + Rf[2][2] * p[2] + tf[2];
      const float dk = (mv.nx * kl[0] + mv.ny * kl[1]) + mv.nz * kl[2];
      const float df = (mv.nx * fl[0] + mv.ny * fl[1]) + mv.nz * fl[2];
      c.I = scene.ambient + scene.key_light * (dk > 0.f ? dk : 0.f) + scene.fill_light * (df > 0.f ? df : 0.f);
      c.u = mv.u;
      c.v = mv.v;
    }
    ColorFill fill{depth_.data(), color_.data(), receiver_.data(), {s.color[0], s.color[1], s.color[2]}};
    const PackedTexture* tex = (s.texture && s.kind == Shape::Kind::Box) ? &packed(*s.texture) : nullptr;
    const int tris = mesh.triangles();
    for (int tri = 0; tri < tris; ++tri) {
      const bool textured = tex && tri < mesh.textured_triangles;
      fill.texture = textured ? tex->rgbx.data() : nullptr;
      fill.tex_w = textured ? tex->width : 0;
      fill.tex_h = textured ? tex->height : 0;
      fill.receiver_id = textured ? rid : 0;
      const uint16_t* ix = &mesh.indices[3 * tri];
      stats_.triangles_rasterized += draw_triangle(f, verts[ix[0]], verts[ix[1]], verts[ix[2]], fill);
    }
  }

  // Drop shadows: each shape projected along the light onto each receiver's top plane. The
  // light-facing half of a convex shape projects to front-facing triangles there (the camera sees
  // the top), so back-face culling leaves one layer of shadow triangles.
  shadow_.assign(samples, 0);
  if (scene.shadows && scene.shadow_strength > 0) {
    for (size_t r = 0; r < receivers.size(); ++r) {
      const Shape& rs = scene.shapes[receivers[r]];
      const Mat3 Rr = rotation_of(rs.world_from_shape);
      const Vec3 n = {Rr.m[0][2], Rr.m[1][2], Rr.m[2][2]};
      const Vec3 top = add(translation_of(rs.world_from_shape), {n.x * rs.size.z(), n.y * rs.size.z(), n.z * rs.size.z()});
      const double d = dot(n, top), nL = dot(n, L);
      if (!(nL < -1e-6)) continue;  // light from below or grazing: no shadow on this face
      ShadowFill mark{receiver_.data(), shadow_.data(), static_cast<uint8_t>(r + 1)};
      for (size_t k = 0; k < scene.shapes.size(); ++k) {
        const Shape& s = scene.shapes[k];
        if (is_receiver(s)) continue;
        const Mat3 R_ws = rotation_of(s.world_from_shape);
        const Vec3 t_ws = translation_of(s.world_from_shape);
        const double zc = dot({R_cw.m[2][0], R_cw.m[2][1], R_cw.m[2][2]}, t_ws) + t_cw.z;
        const ShapeMesh sm = shape_mesh(s, level_of(s, zc));
        if (dot(n, t_ws) - d + sm.bound_radius <= 0) continue;  // wholly under the face: no shadow on it
        const UnitMesh& mesh = *sm.mesh;
        verts.resize(mesh.vertices.size());
        below.resize(mesh.vertices.size());
        for (size_t i = 0; i < mesh.vertices.size(); ++i) {
          const MeshVertex& mv = mesh.vertices[i];
          const Vec3 p_local = {double(sm.sx * mv.ux), double(sm.sy * mv.uy), double(sm.sz * mv.uz + mv.cap * sm.h)};
          Vec3 p = add(mul(R_ws, p_local), t_ws);
          const double above = dot(n, p) - d;
          below[i] = above <= 0;
          if (above > 0) {
            const double tr = -above / nL;  // along the light down to the plane
            p = {p.x + L.x * tr, p.y + L.y * tr, p.z + L.z * tr};
          } else {
            p = {p.x - n.x * above, p.y - n.y * above, p.z - n.z * above};  // parts below: straight up
            // (a pole standing through the table shades only its own footprint there)
          }
          const Vec3 c = add(mul(R_cw, p), t_cw);
          verts[i] = CamVert{float(c.x), float(c.y), float(c.z), 0.f, 0.f, 0.f};
        }
        const int tris = mesh.triangles();
        for (int tri = 0; tri < tris; ++tri) {
          const uint16_t* ix = &mesh.indices[3 * tri];
          if (below[ix[0]] && below[ix[1]] && below[ix[2]]) continue;  // under the face
          stats_.shadow_triangles += draw_triangle(f, verts[ix[0]], verts[ix[1]], verts[ix[2]], mark);
        }
      }
    }
  }

  // Box filter S x S samples per pixel.
  const int S = f.S, W = camera_.width, H = camera_.height;
  const float scale = 255.f / static_cast<float>(S * S);
  rgb.resize(static_cast<size_t>(W) * H * 3);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      float sum[3] = {0.f, 0.f, 0.f};
      for (int j = 0; j < S; ++j) {
        const size_t row = static_cast<size_t>(y * S + j) * f.W + static_cast<size_t>(x * S);
        for (int i = 0; i < S; ++i) {
          const size_t s = row + i;
          const float k = shadow_[s] ? receiver_ratio[receiver_[s] - 1] : 1.f;
          for (int c = 0; c < 3; ++c) sum[c] += color_[3 * s + c] * k;
        }
      }
      uint8_t* out = &rgb[(static_cast<size_t>(y) * W + x) * 3];
      for (int c = 0; c < 3; ++c) {
        const float v = std::floor(sum[c] * scale + 0.5f);
        out[c] = static_cast<uint8_t>(v < 0.f ? 0.f : (v > 255.f ? 255.f : v));
      }
    }
}

}  // namespace dpga::sim

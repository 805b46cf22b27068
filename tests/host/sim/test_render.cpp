// Renderer: geometry vs Camera::project, z-buffer order, lighting and texturing vs independent
// expectations, drop shadows, determinism, near-plane clipping, bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "sim/render.h"
#include "sim/texture.h"
#include "util/error.h"

using namespace dpga::sim;

namespace {

// Flat white shapes on black, no shading: a pixel's value is 255 x its coverage.
Scene coverage_scene() {
  Scene s;
  s.background = Eigen::Vector3f::Zero();
  s.ambient = 1.f;
  s.key_light = 0.f;
  s.fill_light = 0.f;
  s.shadows = false;
  return s;
}

Shape make(Shape::Kind kind, const Eigen::Vector3d& pos, const Eigen::Vector3d& size,
           const Eigen::Vector3f& color = Eigen::Vector3f::Ones()) {
  Shape sh;
  sh.kind = kind;
  sh.world_from_shape.translation() = pos;
  sh.size = size;
  sh.color = color;
  return sh;
}

// A camera 1 m above the origin looking straight down: image x = world +x, image y = world -y.
Camera down_camera(int w, int h, double f) {
  Camera c = Camera::look_at("down", w, h, 60, {0, 0, 1}, {0, 0, 0}, Eigen::Vector3d::UnitY());
  c.fx = c.fy = f;
  return c;
}

Eigen::Vector2d coverage_centroid(const std::vector<uint8_t>& rgb, int w, int h, double* area = nullptr) {
  double sx = 0, sy = 0, sw = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double v = rgb[(y * w + x) * 3];
      sx += v * x;
      sy += v * y;
      sw += v;
    }
  if (area) *area = sw / 255.0;
  return {sx / sw, sy / sw};
}

}  // namespace

TEST(Render, SilhouetteCentroidIsTheProjectedCentre) {
  Camera cam = Camera::look_at("front", 128, 96, 50, {1.2, 0.3, 0.8}, {0.4, 0, 0});
  Renderer r(cam);
  const std::vector<Eigen::Vector3d> centres = {{0.4, 0, 0}, {0.55, 0.2, 0.05}, {0.2, -0.25, 0.1}, {0.7, -0.1, -0.1}};
  for (Shape::Kind kind : {Shape::Kind::Sphere, Shape::Kind::Box}) {
    for (const Eigen::Vector3d& c : centres) {
      Scene s = coverage_scene();
      // A small shape: its silhouette's centroid is the centre's projection to << 0.1 px.
      s.shapes.push_back(make(kind, c, kind == Shape::Kind::Sphere ? Eigen::Vector3d(0.03, 0, 0)
                                                                  : Eigen::Vector3d(0.025, 0.025, 0.025)));
      std::vector<uint8_t> rgb;
      r.render(s, rgb);
      ASSERT_EQ(rgb.size(), 128u * 96u * 3u);
      double area = 0;
      const Eigen::Vector2d centroid = coverage_centroid(rgb, 128, 96, &area);
      Eigen::Vector2d uv;
      ASSERT_TRUE(cam.project(c, uv));
      EXPECT_GT(area, 10.0);
      EXPECT_NEAR(centroid.x(), uv.x(), 0.2) << c.transpose();
      EXPECT_NEAR(centroid.y(), uv.y(), 0.2) << c.transpose();
    }
  }
}

// A sphere's silhouette against coverage computed by casting 8x8 rays per pixel at the exact sphere.
TEST(Render, SphereCoverageMatchesRayCasting) {
  const int w = 96, h = 72;
  Camera cam = Camera::look_at("c", w, h, 40, {0.9, -0.4, 0.6}, {0, 0, 0});
  const Eigen::Vector3d centre(0.05, 0.02, 0.03);
  const double radius = 0.12;
  Scene s = coverage_scene();
  s.shapes.push_back(make(Shape::Kind::Sphere, centre, {radius, 0, 0}));
  Renderer r(cam);
  std::vector<uint8_t> rgb;
  r.render(s, rgb);

  const Eigen::Isometry3d wc = cam.world_from_cam;
  std::vector<double> exact(w * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      int hit = 0;
      for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i) {
          const double u = x - 0.5 + (i + 0.5) / 8, v = y - 0.5 + (j + 0.5) / 8;
          const Eigen::Vector3d d = (wc.linear() * Eigen::Vector3d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1)).normalized();
          const Eigen::Vector3d oc = wc.translation() - centre;
          const double b = oc.dot(d), c = oc.squaredNorm() - radius * radius;
          hit += (b * b - c >= 0 && -b > 0);
        }
      exact[y * w + x] = hit / 64.0;
    }
  double abs_sum = 0, exact_area = 0;
  int interior = 0, exterior = 0;
  for (int y = 1; y + 1 < h; ++y)
    for (int x = 1; x + 1 < w; ++x) {
      const double got = rgb[(y * w + x) * 3] / 255.0;
      abs_sum += std::fabs(got - exact[y * w + x]);
      exact_area += exact[y * w + x];
      double lo = 1, hi = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          lo = std::min(lo, exact[(y + dy) * w + x + dx]);
          hi = std::max(hi, exact[(y + dy) * w + x + dx]);
        }
      if (lo == 1) {  // well inside: fully covered
        ++interior;
        EXPECT_EQ(rgb[(y * w + x) * 3], 255) << x << "," << y;
      }
      if (hi == 0) {  // well outside: background
        ++exterior;
        EXPECT_EQ(rgb[(y * w + x) * 3], 0) << x << "," << y;
      }
      EXPECT_LT(std::fabs(got - exact[y * w + x]), 0.35) << x << "," << y;
    }
  EXPECT_GT(interior, 200);
  EXPECT_GT(exterior, 200);
  // Edge pixels: the tessellated, 2x2-sampled silhouette differs from the exact one by a sliver.
  const double perimeter_px = 2 * std::sqrt(M_PI * exact_area);
  EXPECT_LT(abs_sum / perimeter_px, 0.15);  // measured 0.107
}

TEST(Render, NearSurfaceOccludesFarOneInEitherDrawOrder) {
  Camera cam = down_camera(64, 48, 60);
  const Shape near = make(Shape::Kind::Box, {0, 0, 0.3}, {0.1, 0.1, 0.05}, {1, 0, 0});
  const Shape far = make(Shape::Kind::Box, {0.05, 0, 0}, {0.3, 0.3, 0.05}, {0, 0, 1});
  Renderer r(cam);
  for (int order = 0; order < 2; ++order) {
    Scene s = coverage_scene();
    s.shapes = order ? std::vector<Shape>{near, far} : std::vector<Shape>{far, near};
    std::vector<uint8_t> rgb;
    r.render(s, rgb);
    const uint8_t* centre = &rgb[(24 * 64 + 32) * 3];
    EXPECT_EQ(centre[0], 255);
    EXPECT_EQ(centre[2], 0);
    // Beyond the near box (its top's edge x = 0.1 m at 0.65 m projects to 32 + 9.2 px), the far one.
    const uint8_t* side = &rgb[(24 * 64 + 48) * 3];
    EXPECT_EQ(side[0], 0);
    EXPECT_EQ(side[2], 255);
  }
}

// Lambert + ambient + fill on a flat face facing the camera vs the formula computed here.
TEST(Render, FlatFaceShadingMatchesTheLightingFormula) {
  Camera cam = down_camera(32, 24, 30);
  Scene s;
  s.shadows = false;
  s.light_dir = Eigen::Vector3d(0.2, -0.3, -0.9);
  s.fill_dir = Eigen::Vector3d(-0.5, 0.1, -0.3);
  s.ambient = 0.3f;
  s.key_light = 0.6f;
  s.fill_light = 0.2f;
  const Eigen::Vector3f albedo(0.8f, 0.5f, 0.25f);
  s.shapes.push_back(make(Shape::Kind::Box, {0, 0, -0.1}, {2, 2, 0.1}, albedo));  // +z face at z = 0
  Renderer r(cam);
  std::vector<uint8_t> rgb;
  r.render(s, rgb);
  const Eigen::Vector3d n(0, 0, 1);
  const double I = 0.3 + 0.6 * std::max(0.0, -s.light_dir.normalized().dot(n)) +
                   0.2 * std::max(0.0, -s.fill_dir.normalized().dot(n));
  for (int c = 0; c < 3; ++c) {
    const int expect = static_cast<int>(std::lround(255 * std::min(1.0, albedo[c] * I)));
    for (int p = 0; p < 32 * 24; ++p) ASSERT_NEAR(rgb[p * 3 + c], expect, 1) << "channel " << c << " pixel " << p;
  }
}

// A textured table seen straight down with one texel per pixel: every pixel is the bilinear mix
// of the texels under its samples, times the face's light, computed here independently.
TEST(Render, TextureMapsOntoTheTopFace) {
  const int w = 64, h = 48;
  const Texture tex = make_table_texture(true, 11, w, h, {20, 0.1, 0.3});
  for (int ss : {1, 2}) {
    Camera cam = down_camera(w, h, 100);  // 1 m away: 1 px = 1 cm = 1 texel
    Scene s;
    s.shadows = false;
    Shape table = make(Shape::Kind::Box, {0, 0, -0.05}, {0.32, 0.24, 0.05});  // top face at z = 0
    table.texture = &tex;
    s.shapes.push_back(table);
    RenderOptions opt;
    opt.supersample = ss;
    Renderer r(cam, opt);
    std::vector<uint8_t> rgb;
    r.render(s, rgb);
    const double I = s.ambient + s.key_light * std::max(0.0, -s.light_dir.normalized().z()) +
                     s.fill_light * std::max(0.0, -s.fill_dir.normalized().z());
    auto texel = [&](int x, int y, int c) {
      x = std::clamp(x, 0, w - 1);
      y = std::clamp(y, 0, h - 1);
      return static_cast<double>(tex.rgb[(y * w + x) * 3 + c]);
    };
    int worst = 0;
    for (int y = 1; y + 1 < h; ++y)
      for (int x = 1; x + 1 < w; ++x)
        for (int c = 0; c < 3; ++c) {
          double sum = 0;
          for (int j = 0; j < ss; ++j)
            for (int i = 0; i < ss; ++i) {
              const double tx = x + (i + 0.5) / ss - 0.5, ty = y + (j + 0.5) / ss - 0.5;
              const int x0 = static_cast<int>(std::floor(tx)), y0 = static_cast<int>(std::floor(ty));
              const double fx = tx - x0, fy = ty - y0;
              sum += (1 - fx) * (1 - fy) * texel(x0, y0, c) + fx * (1 - fy) * texel(x0 + 1, y0, c) +
                     (1 - fx) * fy * texel(x0, y0 + 1, c) + fx * fy * texel(x0 + 1, y0 + 1, c);
            }
          const double expect = std::min(255.0, sum / (ss * ss) * I);
          worst = std::max(worst, static_cast<int>(std::fabs(rgb[(y * w + x) * 3 + c] - expect) + 0.5));
        }
    EXPECT_LE(worst, 2) << "supersample " << ss;
  }
}

// Seen obliquely, a texel block lands where its world position projects: texture coordinates
// are interpolated perspective-correctly across the table's two big triangles.
TEST(Render, TextureIsPerspectiveCorrectOnAnObliqueTable) {
  Texture tex;
  tex.width = tex.height = 64;
  tex.rgb.assign(64 * 64 * 3, 200);
  for (int r = 10; r < 14; ++r)
    for (int c = 40; c < 44; ++c) {
      uint8_t* t = &tex.rgb[(r * 64 + c) * 3];
      t[0] = 255;
      t[1] = t[2] = 0;
    }
  // Columns 40..43 span x in [-0.5 + 40/64, -0.5 + 44/64]; rows 10..13 span y from 0.5 - 10/64 down.
  const Eigen::Vector3d block_centre(-0.5 + 42.0 / 64, 0.5 - 12.0 / 64, 0);
  for (const Eigen::Vector3d& eye : {Eigen::Vector3d(1.0, -0.6, 0.5), Eigen::Vector3d(-0.4, 1.1, 0.35)}) {
    Camera cam = Camera::look_at("c", 128, 96, 60, eye, {0, 0, 0});
    Scene s;
    s.shadows = false;
    Shape table = make(Shape::Kind::Box, {0, 0, -0.02}, {0.5, 0.5, 0.02});
    table.texture = &tex;
    s.shapes.push_back(table);
    Renderer r(cam);
    std::vector<uint8_t> rgb;
    r.render(s, rgb);
    double sx = 0, sy = 0, sw = 0;
    for (int y = 0; y < 96; ++y)
      for (int x = 0; x < 128; ++x) {
        const double redness = std::max(0, rgb[(y * 128 + x) * 3] - rgb[(y * 128 + x) * 3 + 1]);
        sx += redness * x;
        sy += redness * y;
        sw += redness;
      }
    ASSERT_GT(sw, 0);
    Eigen::Vector2d uv;
    ASSERT_TRUE(cam.project(block_centre, uv));
    EXPECT_NEAR(sx / sw, uv.x(), 0.3) << eye.transpose();
    EXPECT_NEAR(sy / sw, uv.y(), 0.3) << eye.transpose();
  }
}

TEST(Render, DropShadowDarkensTheTableWhereTheLightIsBlocked) {
  const Texture tex = make_table_texture(false, 0, 64, 64);
  Camera cam = Camera::look_at("c", 96, 72, 50, {0.8, 0, 0.8}, {0, 0, 0});
  Scene s;
  s.light_dir = Eigen::Vector3d(0.5, 0.3, -1);
  Shape table = make(Shape::Kind::Box, {0, 0, -0.02}, {0.5, 0.5, 0.02});
  table.texture = &tex;
  const Eigen::Vector3d c(-0.1, 0, 0.15);
  s.shapes = {table, make(Shape::Kind::Sphere, c, {0.04, 0, 0})};
  Renderer r(cam);
  std::vector<uint8_t> lit, shadowed;
  s.shadows = false;
  r.render(s, lit);
  s.shadows = true;
  r.render(s, shadowed);
  // Where the ray from the sphere's centre along the light meets the table.
  const Eigen::Vector3d L = s.light_dir.normalized();
  const Eigen::Vector3d hit = c + L * (-c.z() / L.z());
  Eigen::Vector2d uv, far_uv;
  ASSERT_TRUE(cam.project(hit, uv));
  ASSERT_TRUE(cam.project(Eigen::Vector3d(0.3, -0.3, 0), far_uv));
  const size_t at = (static_cast<size_t>(std::lround(uv.y())) * 96 + std::lround(uv.x())) * 3 + 1;
  const size_t away = (static_cast<size_t>(std::lround(far_uv.y())) * 96 + std::lround(far_uv.x())) * 3 + 1;
  const double lk = s.key_light * -L.z();
  const double lit_I = s.ambient + lk + s.fill_light * std::max(0.0, -s.fill_dir.normalized().z());
  const double ratio = (lit_I - s.shadow_strength * lk) / lit_I;
  EXPECT_NEAR(shadowed[at], lit[at] * ratio, 2.0);
  EXPECT_EQ(shadowed[away], lit[away]);
  EXPECT_NE(lit, shadowed);
  // A shape under the table (a pedestal, say) casts nothing onto its top.
  s.shapes[1].world_from_shape.translation() = Eigen::Vector3d(-0.1, 0, -0.2);
  r.render(s, shadowed);
  s.shadows = false;
  r.render(s, lit);
  EXPECT_EQ(lit, shadowed);
}

TEST(Render, SameSceneGivesIdenticalBytes) {
  const Texture tex = make_table_texture(true, 3, 240, 180);
  const Scene s = make_benchmark_scene(&tex, 40, 0.3);
  const Camera cam = make_benchmark_camera(128, 96);
  Renderer a(cam), b(cam);
  std::vector<uint8_t> first, second, third;
  a.render(s, first);
  a.render(make_benchmark_scene(&tex, 40, 1.0), second);  // reuse the buffers on another scene
  a.render(s, second);
  b.render(s, third);
  EXPECT_EQ(first, second);
  EXPECT_EQ(first, third);
  EXPECT_GT(a.stats().shapes_drawn, 60);
  // The picture is not trivial: many distinct colours.
  std::vector<uint32_t> colours;
  for (size_t i = 0; i < first.size(); i += 3) colours.push_back(first[i] << 16 | first[i + 1] << 8 | first[i + 2]);
  std::sort(colours.begin(), colours.end());
  EXPECT_GT(std::unique(colours.begin(), colours.end()) - colours.begin(), 500);
}

TEST(Render, EditingATextureInPlaceIsSeen) {
  Texture tex = make_table_texture(false, 0, 64, 48);
  Camera cam = down_camera(64, 48, 100);
  Scene s;
  Shape table = make(Shape::Kind::Box, {0, 0, -0.05}, {0.32, 0.24, 0.05});
  table.texture = &tex;
  s.shapes.push_back(table);
  Renderer r(cam);
  std::vector<uint8_t> before, after;
  r.render(s, before);
  std::fill(tex.rgb.begin(), tex.rgb.end(), uint8_t{200});
  r.render(s, after);
  EXPECT_NE(before, after);
  // Default lights on a face looking up: 0.35 + 0.65 * 0.894 + 0.15 * 0.456 = 1.000.
  EXPECT_NEAR(after[(24 * 64 + 32) * 3], 200, 2);
}

TEST(Render, ShapesBehindOrStraddlingTheCameraAreClipped) {
  Camera cam = Camera::look_at("c", 64, 48, 60, {0, 0, 0.5}, {1, 0, 0.5});  // looking along +x
  Renderer r(cam);
  Scene s = coverage_scene();
  std::vector<uint8_t> rgb;
  // Entirely behind: nothing drawn.
  s.shapes = {make(Shape::Kind::Sphere, {-1, 0, 0.5}, {0.2, 0, 0}), make(Shape::Kind::Box, {-0.5, 0, 0.5}, {0.1, 2, 2})};
  r.render(s, rgb);
  EXPECT_TRUE(std::all_of(rgb.begin(), rgb.end(), [](uint8_t v) { return v == 0; }));
  // A floor reaching far behind the camera and a pole through it: the floor fills the lower half,
  // the pole (from behind the camera to far ahead) shows, nothing crashes.
  s.shapes = {make(Shape::Kind::Box, {0, 0, -0.05}, {50, 50, 0.05})};
  Shape pole;
  pole.kind = Shape::Kind::Capsule;
  pole.world_from_shape.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  pole.world_from_shape.translation() = Eigen::Vector3d(0, 0.1, 0.5);
  pole.size = Eigen::Vector3d(0.03, 5, 0);
  pole.color = Eigen::Vector3f::Ones();
  s.shapes.push_back(pole);
  // The camera sitting inside a box: its back faces are culled, the floor stays visible.
  s.shapes.push_back(make(Shape::Kind::Box, {0, 0, 0.5}, {0.1, 0.1, 0.1}));
  r.render(s, rgb);
  for (int x = 0; x < 64; ++x) EXPECT_EQ(rgb[(47 * 64 + x) * 3], 255) << x;  // floor at the bottom row
  for (int x = 0; x < 64; ++x) EXPECT_EQ(rgb[(5 * 64 + x) * 3], 0) << x;     // sky above the horizon
  Eigen::Vector2d uv;
  ASSERT_TRUE(cam.project(Eigen::Vector3d(0.5, 0.1, 0.5), uv));  // 2.5 px from the pole's edges
  EXPECT_EQ(rgb[(std::lround(uv.y()) * 64 + std::lround(uv.x())) * 3], 255);
  std::vector<uint8_t> again;
  r.render(s, again);
  EXPECT_EQ(rgb, again);
}

TEST(Render, BadInputIsAnError) {
  Camera cam = down_camera(32, 24, 30);
  RenderOptions bad;
  bad.supersample = 0;
  EXPECT_THROW(Renderer(cam, bad), dpga::Error);
  Camera no_focal = cam;
  no_focal.fx = 0;
  EXPECT_THROW(Renderer{no_focal}, dpga::Error);
  Renderer r(cam);
  std::vector<uint8_t> rgb;
  Scene s;
  s.shapes = {make(Shape::Kind::Sphere, {0, 0, 0}, {-0.1, 0, 0})};
  EXPECT_THROW(r.render(s, rgb), dpga::Error);
  s.shapes = {make(Shape::Kind::Box, {0, NAN, 0}, {0.1, 0.1, 0.1})};
  EXPECT_THROW(r.render(s, rgb), dpga::Error);
  s.shapes = {make(Shape::Kind::Box, {0, 0, 0}, {0.1, 0.1, 0.1}, {NAN, 0, 0})};
  EXPECT_THROW(r.render(s, rgb), dpga::Error);
  s.shapes = {make(Shape::Kind::Box, {0, 0, 0}, {0.1, 0.1, 0.1})};
  s.ambient = INFINITY;
  EXPECT_THROW(r.render(s, rgb), dpga::Error);
  s.ambient = 0.3f;
  r.render(s, rgb);  // and a good scene still renders after errors
  EXPECT_EQ(rgb.size(), 32u * 24u * 3u);
  Texture broken;
  broken.width = 4;
  broken.height = 4;
  s.shapes = {make(Shape::Kind::Box, {0, 0, 0}, {0.1, 0.1, 0.1})};
  s.shapes[0].texture = &broken;
  EXPECT_THROW(r.render(s, rgb), dpga::Error);
}

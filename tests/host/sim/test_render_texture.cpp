// Table textures (seeded determinism, patches, the solid-green ID look) and the renderer's unit
// meshes (closed, outward-facing) and deterministic trigonometry.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <utility>

#include "sim/mesh.h"
#include "sim/texture.h"
#include "util/error.h"

using namespace dpga::sim;

TEST(TableTexture, SameSeedSameTexelsOtherSeedOtherPatches) {
  const Texture a = make_table_texture(true, 42, 200, 150), b = make_table_texture(true, 42, 200, 150);
  const Texture c = make_table_texture(true, 43, 200, 150);
  ASSERT_EQ(a.rgb.size(), 200u * 150u * 3u);
  EXPECT_EQ(a.rgb, b.rgb);
  EXPECT_NE(a.rgb, c.rgb);
  // Where a and c differ, it is by patches (large differences), not noise.
  int far_apart = 0;
  for (size_t i = 0; i < a.rgb.size(); ++i) far_apart += std::abs(a.rgb[i] - c.rgb[i]) > 60;
  EXPECT_GT(far_apart, 500);
}

TEST(TableTexture, PlainTableIsSolidGreenWithSubtleGrainIndependentOfSeed) {
  const Texture a = make_table_texture(false, 1, 160, 120), b = make_table_texture(false, 999, 160, 120);
  EXPECT_EQ(a.rgb, b.rgb);
  double mean[3] = {0, 0, 0};
  int max_dev = 0;
  const size_t n = a.rgb.size() / 3;
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      mean[c] += a.rgb[3 * i + c];
      max_dev = std::max(max_dev, std::abs(a.rgb[3 * i + c] - kTableGreen[c]));
    }
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(mean[c] / n, kTableGreen[c], 3.0);
  EXPECT_LE(max_dev, 20);  // subtle: within a few percent of the base colour
  EXPECT_GT(max_dev, 2);   // but not flat: the tracker needs some texture
}

TEST(TableTexture, PatchesAreColourfulAndSquare) {
  TablePatchOptions one;
  one.count = 1;
  one.min_side = one.max_side = 0.25;
  const Texture t = make_table_texture(true, 7, 200, 200, one);
  const Texture plain = make_table_texture(false, 7, 200, 200);
  // One patch of side 50 texels: ~2500 changed texels (less where it leaves the texture).
  int changed = 0;
  for (size_t i = 0; i < t.rgb.size(); i += 3) {
    const int d = std::abs(t.rgb[i] - plain.rgb[i]) + std::abs(t.rgb[i + 1] - plain.rgb[i + 1]) +
                  std::abs(t.rgb[i + 2] - plain.rgb[i + 2]);
    changed += d > 40;
  }
  EXPECT_GT(changed, 600);
  EXPECT_LT(changed, 2600);
}

TEST(TableTexture, BadSizesAreErrors) {
  EXPECT_THROW(make_table_texture(false, 0, 0, 10), dpga::Error);
  EXPECT_THROW(make_table_texture(false, 0, 10, 100000), dpga::Error);
  TablePatchOptions bad;
  bad.min_side = 0.5;
  bad.max_side = 0.1;
  EXPECT_THROW(make_table_texture(true, 0, 10, 10, bad), dpga::Error);
}

TEST(TableTexture, BilinearSampleHitsTexelCentresAndInterpolates) {
  Texture t;
  t.width = 2;
  t.height = 1;
  t.rgb = {0, 100, 200, 255, 0, 50};
  float out[3];
  sample_bilinear(t, 0.25f, 0.5f, out);  // centre of texel 0
  EXPECT_FLOAT_EQ(out[0], 0.f);
  EXPECT_FLOAT_EQ(out[1] * 255.f, 100.f);
  sample_bilinear(t, 0.5f, 0.5f, out);  // half way
  EXPECT_NEAR(out[0] * 255.f, 127.5f, 1e-3);
  EXPECT_NEAR(out[2] * 255.f, 125.f, 1e-3);
  sample_bilinear(t, 1.5f, -3.f, out);  // clamped to the edge texel
  EXPECT_NEAR(out[0] * 255.f, 255.f, 1e-3);
}

TEST(Mesh, DeterministicSinCosMatchesLibm) {
  for (int i = -2000; i <= 2000; ++i) {
    const double a = i * 0.01234567;
    double s, c;
    det_sincos(a, s, c);
    EXPECT_NEAR(s, std::sin(a), 2e-15) << a;
    EXPECT_NEAR(c, std::cos(a), 2e-15) << a;
  }
}

// Every unit mesh is closed (each edge used once in each direction) and wound outward.
TEST(Mesh, UnitMeshesAreClosedAndOutwardFacing) {
  const UnitMeshes& m = unit_meshes();
  std::vector<const UnitMesh*> all = {&m.box};
  for (int l = 0; l < kMeshLevels; ++l) {
    all.push_back(&m.sphere[l]);
    all.push_back(&m.cylinder[l]);
    all.push_back(&m.capsule[l]);
  }
  for (const UnitMesh* mesh : all) {
    // Weld by position (boxes and cylinders duplicate vertices for flat normals).
    std::map<std::tuple<float, float, float>, int> id;
    auto key = [&](int i) {
      const MeshVertex& v = mesh->vertices[i];
      return id.emplace(std::make_tuple(v.ux, v.uy, v.uz + v.cap), static_cast<int>(id.size())).first->second;
    };
    std::map<std::pair<int, int>, int> edges;
    double volume = 0;
    for (int t = 0; t < mesh->triangles(); ++t) {
      int k[3];
      Eigen::Vector3d p[3];
      for (int j = 0; j < 3; ++j) {
        const MeshVertex& v = mesh->vertices[mesh->indices[3 * t + j]];
        k[j] = key(mesh->indices[3 * t + j]);
        p[j] = Eigen::Vector3d(v.ux, v.uy, v.uz + v.cap);
      }
      for (int j = 0; j < 3; ++j) ++edges[{k[j], k[(j + 1) % 3]}];
      volume += p[0].dot(p[1].cross(p[2])) / 6;  // positive for outward (CCW from outside) winding
    }
    for (const auto& [e, count] : edges) {
      EXPECT_EQ(count, 1);
      EXPECT_EQ(edges.count({e.second, e.first}), 1u);
    }
    EXPECT_GT(volume, 0.5) << mesh->triangles();
  }
  EXPECT_EQ(m.box.triangles(), 12);
  EXPECT_EQ(m.box.textured_triangles, 2);
  for (int t = 0; t < 2; ++t)
    for (int j = 0; j < 3; ++j) EXPECT_EQ(m.box.vertices[m.box.indices[3 * t + j]].nz, 1.f);
}

TEST(Mesh, FinerLevelsForLargerRadii) {
  EXPECT_EQ(mesh_level_for_radius(0.5), 0);
  int prev = 0;
  for (double r = 0.5; r < 1000; r *= 1.5) {
    const int l = mesh_level_for_radius(r);
    EXPECT_GE(l, prev);
    prev = l;
  }
  EXPECT_EQ(prev, kMeshLevels - 1);
}

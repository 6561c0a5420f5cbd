// Lightmaps (lightmap.h): texels against the wall's closed form, the least-squares fit exact in the bilinear
// space and better than point sampling at equal rays, seams stitched, gutters complete, bad UVs refused,
// files written, read back and used, bounces gathered by the texels.
#include "test_schema.h"
#include "test_util.h"

#include <nlohmann/json.hpp>

#include <map>
#include <random>

#include "prt/bake/engine_transfer.h"
#include "prt/bake/lightmap.h"
#include "prt/math/hemisphere.h"
#include "prt/bake/vertex_fit.h"
#include "prt/files/lightmap_files.h"
#include "prt/files/output.h"
#include "prt/scene/image.h"
#include "prt/shade/light.h"
#include "prt/testing/procedural.h"

using namespace testutil;
using prt::Vec2f;
using prt::Vec3d;

namespace {

prt::BakeSettings lightmapSettings(int size, prt::Fit fit, int samples) {
  prt::BakeSettings s;
  s.projection = prt::Projection::Standard;
  s.samples = samples;
  s.lightmap.width = s.lightmap.height = size;
  s.lightmap.fit = fit;
  return s;
}

// A floor of n x n quads ([-4, 4] in x and z, normal +y) whose lightmap UVs fill [0.05, 0.95]^2.
prt::GltfPrimitiveData lightmappedFloor(int n) {
  prt::GltfPrimitiveData p = prt::grid({-4, 0, 4}, {8, 0, 0}, {0, 0, -8}, n, n);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) p.texcoords1.push_back(Vec2f(0.05f + 0.9f * float(i) / float(n), 0.05f + 0.9f * float(j) / float(n)));
  return p;
}

// A box with one chart per face in its own atlas.
prt::GltfPrimitiveData lightmappedBox(const Vec3d& lo, const Vec3d& hi, int n, int size) {
  prt::GltfPrimitiveData p = prt::box(lo, hi, n, false);
  prt::gridChartUvs(p, 6, n, n, size, 2.0);
  return p;
}

// The world position of a texel's bake point.
Vec3d texelPoint(const prt::Primitive& prim, const prt::TexelPoint& tp) {
  Vec3d p(0, 0, 0);
  for (int k = 0; k < 3; ++k) p += tp.w[size_t(k)] * Vec3d(prim.positions[prim.triangles[3 * size_t(tp.triangle) + size_t(k)]]);
  return p;
}

// Relative RMS of the lightmap's first coefficient, looked up bilinearly at reference points of the surface,
// against the transfer traced there (kept points only).
double lightmapSurfaceError(const prt::Scene& scene, const prt::Lightmap& map, const std::vector<prt::SurfacePointOf>& pts,
                            const std::vector<float>& ref, const std::vector<uint8_t>& kept, int nc) {
  const prt::Primitive& prim = scene.primitives[size_t(scene.instances[map.instance].primitive)];
  double e = 0, n = 0;
  std::vector<double> v(size_t(map.coefficientCount));
  for (size_t j = 0; j < pts.size(); ++j) {
    if (!kept[j]) continue;
    const auto uv = prt::uvAt(prim, 1, pts[j].first, pts[j].second);
    prt::sampleLightmap(map, uv[0], uv[1], v.data());
    for (int i = 0; i < nc; ++i) {
      const double r = ref[j * size_t(map.coefficientCount) + size_t(i)];
      e += (v[size_t(i)] - r) * (v[size_t(i)] - r);
      n += r * r;
    }
  }
  return std::sqrt(e / n);
}

}  // namespace

// Ground beside a tall wall (the vertex bake's closed form, test_bake.cpp): the cosine-weighted visible fraction
// at distance d from a wall of height H is 1/2 (1 + 1/sqrt(1 + (H/d)^2)). Every baked texel of the ground's
// lightmap matches it at its own bake point, within 4 sigma of its rays (plus the wall's truncation).
TEST(Lightmap, TexelsOfGroundBesideAWallMatchTheClosedForm) {
  const double h = 1.0, w = 1e4;
  prt::Scene scene;
  prt::GltfPrimitiveData ground = prt::grid({-1, 0, 3}, {2, 0, 0}, {0, 0, -2.5}, 2, 2);  // z from 3 down to 0.5
  for (int j = 0; j <= 2; ++j)
    for (int i = 0; i <= 2; ++i) ground.texcoords1.push_back(Vec2f(0.1f + 0.4f * float(i), 0.1f + 0.4f * float(j)));
  addInstance(scene, ground);
  prt::GltfPrimitiveData wall = prt::grid({-w, 0, 0}, {2 * w, 0, 0}, {0, h, 0}, 1, 1);
  prt::gridChartUvs(wall, 1, 1, 1, 16, 1.0);
  addInstance(scene, wall);
  prt::BakeSettings s = lightmapSettings(16, prt::Fit::Filled, 4096);
  const prt::BakeResult r = bakeScene(scene, s);
  ASSERT_EQ(r.lightmaps.size(), 2u);
  const prt::Lightmap& map = r.lightmaps[0];
  const prt::TexelCoverage cov = prt::coverTexels(scene.primitives[0], 1, 16, 16);
  EXPECT_EQ(map.coveredTexels, cov.covered);
  EXPECT_EQ(cov.covered, 14u * 14u);  // u, v in [0.1, 0.9] at 16 texels: texels 1..14 (conservatively)
  size_t checked = 0;
  double worst = 0;
  for (size_t t = 0; t < cov.texels.size(); ++t) {
    if (cov.texels[t].triangle < 0) continue;
    ASSERT_EQ(map.state[t], uint8_t(prt::TexelState::Baked)) << t;
    const Vec3d p = texelPoint(scene.primitives[0], cov.texels[t]);
    const double k = h / p[2];
    const double expect = 0.5 * (1 + 1 / std::sqrt(1 + k * k));
    const double visible = map.coefficients[t * 9] / (std::sqrt(kPi) / 2);
    const double tol = 4 * std::sqrt(expect * (1 - expect) / s.samples) + 1e-4;
    EXPECT_NEAR(visible, expect, tol) << "texel " << t << " at z = " << p[2];
    worst = std::max(worst, std::abs(visible - expect) / tol);
    ++checked;
  }
  std::printf("%zu texels against the closed form: worst |error| / tolerance %.3f\n", checked, worst);
  EXPECT_EQ(r.texelRays, uint64_t(s.samples) * (cov.covered + r.lightmaps[1].coveredTexels));
}

// Conservative coverage: a texel whose centre lies outside a thin triangle but which the triangle crosses is
// baked at a point inside the triangle.
TEST(Lightmap, ConservativeCoverageBakesInsideTheTriangle) {
  prt::Primitive p;
  p.positions = {{0, 0, 0}, {1, 0, 0}, {0, 0, -1}};
  p.normals = {{0, 1, 0}, {0, 1, 0}, {0, 1, 0}};
  p.triangles = {0, 1, 2};
  // A sliver along the top edge of texel row 0 of a 4 x 4 map: below every centre of that row.
  p.texcoords[1] = {{0.0f, 0.01f}, {1.0f, 0.01f}, {0.0f, 0.1f}};
  const prt::TexelCoverage cov = prt::coverTexels(p, 1, 4, 4);
  EXPECT_EQ(cov.covered, 4u);
  for (int x = 0; x < 4; ++x) {
    const prt::TexelPoint& tp = cov.texels[size_t(x)];
    ASSERT_EQ(tp.triangle, 0) << x;
    for (double w : tp.w) EXPECT_GE(w, 0.0);
    const auto uv = prt::uvAt(p, 1, 0, tp.w);
    EXPECT_GE(uv[1], 0.01 - 1e-12);
    EXPECT_LT(uv[1], 0.125);  // below the centre row v = 0.125: inside the triangle, not at the texel's centre
    EXPECT_GE(uv[0], x / 4.0);
    EXPECT_LE(uv[0], (x + 1) / 4.0);
  }
}

// The least-squares solve reproduces a signal that lies in the bilinear space exactly: random texel values x,
// samples f(p) = sum_t x_t phi_t(uv(p)) at random points, no smoothness: the fit returns x on every texel
// that the samples determine (all the chart's, here).
TEST(Lightmap, LeastSquaresReproducesABilinearSignalExactly) {
  const int size = 8;
  prt::Primitive p;
  p.positions = {{0, 0, 0}, {1, 0, 0}, {1, 0, -1}, {0, 0, -1}};
  p.normals = {{0, 1, 0}, {0, 1, 0}, {0, 1, 0}, {0, 1, 0}};
  p.triangles = {0, 1, 2, 0, 2, 3};
  p.texcoords[1] = {{0.1f, 0.1f}, {0.9f, 0.1f}, {0.9f, 0.9f}, {0.1f, 0.9f}};
  const prt::TexelCoverage cov = prt::coverTexels(p, 1, size, size);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<double> truth(size_t(size * size));
  for (double& x : truth) x = unit(rng) * 2 - 1;
  prt::TexelSamples samples;
  const size_t n = 20000;
  for (size_t j = 0; j < n; ++j) {
    const double u = 0.1 + 0.8 * unit(rng), v = 0.1 + 0.8 * unit(rng);
    const prt::BilinearStencil st = prt::bilinearStencil(u, v, size, size);
    double f = 0;
    for (int k = 0; k < 4; ++k) f += st.weight[k] * truth[st.texel[k]];
    samples.stencil.push_back(st);
    samples.kept.push_back(1);
    samples.weight.push_back(1.0 / n);
    samples.values.push_back(float(f));
    for (double c : {0.0, 1.0, 0.0}) samples.normal.push_back(c);
  }
  prt::Lightmap map;
  map.width = map.height = size;
  map.coefficientCount = 1;
  map.coefficients.assign(size_t(size * size), 0.0f);
  map.normals.assign(size_t(size * size) * 3, 0.0f);
  map.state.assign(size_t(size * size), 0);
  std::vector<uint8_t> mustFill(size_t(size * size), 0);
  prt::fitTexels(samples, {}, 0.0, cov, &map, &mustFill);
  size_t fitted = 0;
  double worst = 0;
  for (size_t t = 0; t < truth.size(); ++t) {
    if (map.state[t] != uint8_t(prt::TexelState::Baked)) continue;
    worst = std::max(worst, std::abs(map.coefficients[t] - truth[t]));
    ++fitted;
  }
  std::printf("%zu texels fitted, worst error %.3g\n", fitted, worst);
  EXPECT_EQ(fitted, cov.covered);  // the chart covers texels 0..7 in each direction: all read by some footprint
  EXPECT_LT(worst, 1e-5);
  for (uint8_t m : mustFill) EXPECT_EQ(m, 0);
}

// Traced, the fit is exact where the transfer is constant: an unoccluded plane has t_0 = sqrt(pi)/2 at every
// point, which the fit returns at every texel (the smoothness term vanishes on constants).
TEST(Lightmap, LeastSquaresOfAnUnoccludedPlaneIsExact) {
  prt::Scene scene;
  addInstance(scene, lightmappedFloor(2));
  const prt::BakeResult r = bakeScene(scene, lightmapSettings(16, prt::Fit::LeastSquares, 64));
  const prt::Lightmap& map = r.lightmaps.at(0);
  size_t baked = 0;
  for (size_t t = 0; t < map.state.size(); ++t) {
    if (map.state[t] == uint8_t(prt::TexelState::Empty)) continue;
    EXPECT_NEAR(map.coefficients[t * 9] / (std::sqrt(kPi) / 2), 1.0, 1e-5) << t;
    baked += map.state[t] == uint8_t(prt::TexelState::Baked);
  }
  EXPECT_GE(baked, map.coveredTexels);
}

// A coarse floor (one quad) with a block resting on it, in a 16 x 16 lightmap, at equal rays: point sampling
// with 1024 rays a texel against 4 points of 256 rays a texel fitted. The fit's surface L2 error of t_0 (the
// lightmap looked up bilinearly at 4000 points, against 8192-ray references there) is the smaller.
TEST(Lightmap, LeastSquaresBeatsPointSamplingOnAShadowedPlaneAtEqualRays) {
  prt::Scene scene;
  addInstance(scene, lightmappedFloor(1));
  addInstance(scene, lightmappedBox({-1, 0, -1}, {1, 2, 1}, 1, 16));
  prt::BakeSettings ref;
  ref.projection = prt::Projection::Standard;
  ref.samples = 8192;
  const auto pts = prt::surfacePoints(scene, 0, 4000, 99);
  std::vector<float> rv;
  std::vector<uint8_t> kept;
  std::string err;
  ASSERT_TRUE(prt::surfaceTransfer(scene, ref, 0, pts, &rv, &kept, &err)) << err;
  const prt::BakeResult a = bakeScene(scene, lightmapSettings(16, prt::Fit::Filled, 1024));
  const prt::BakeResult b = bakeScene(scene, lightmapSettings(16, prt::Fit::LeastSquares, 256));
  EXPECT_LE(b.texelRays, a.texelRays);  // at most equal rays (the fit's points in partly covered texels may fall outside)
  const double ep = lightmapSurfaceError(scene, a.lightmaps[0], pts, rv, kept, 1);
  const double el = lightmapSurfaceError(scene, b.lightmaps[0], pts, rv, kept, 1);
  const double ep9 = lightmapSurfaceError(scene, a.lightmaps[0], pts, rv, kept, 9);
  const double el9 = lightmapSurfaceError(scene, b.lightmaps[0], pts, rv, kept, 9);
  std::printf("surface L2 error of t_0: point %.4f, least squares %.4f; of 9 coefficients: %.4f, %.4f\n", ep, el, ep9, el9);
  EXPECT_LT(el, ep);
  EXPECT_LT(el9, ep9);
}

namespace {
// A floor in two charts (x < 0 and x > 0, separate vertices along x = 0: a UV seam where the surface is one
// plane), with a block resting across the seam, in a 32 x 32 lightmap.
prt::Scene seamScene() {
  prt::GltfPrimitiveData left = prt::grid({-4, 0, 4}, {4, 0, 0}, {0, 0, -8}, 1, 2),
                         right = prt::grid({0, 0, 4}, {4, 0, 0}, {0, 0, -8}, 1, 2);
  for (int j = 0; j <= 2; ++j)
    for (int i = 0; i <= 1; ++i) {
      left.texcoords1.push_back(Vec2f(0.05f + 0.35f * float(i), 0.05f + 0.45f * float(j)));
      right.texcoords1.push_back(Vec2f(0.55f + 0.35f * float(i), 0.05f + 0.45f * float(j)));
    }
  prt::appendPrimitive(left, right);
  prt::Scene scene;
  addInstance(scene, left);
  addInstance(scene, lightmappedBox({-1, 0, -1.5}, {1, 1.5, 0.5}, 1, 32));
  return scene;
}

// The largest |t_0 left - t_0 right| / (sqrt(pi)/2) of the floor's lightmap along the seam (x = 0), looked up on
// both sides at 400 points where the floor is lit (away from the block's footprint).
double seamDiscontinuity(const prt::Lightmap& map) {
  double worst = 0;
  std::vector<double> a(9), b(9);
  for (int k = 0; k < 400; ++k) {
    const double s = (k + 0.5) / 400;                 // along the seam: z = 4 - 8 s
    if (std::abs((4 - 8 * s) + 0.5) < 1.4) continue;  // the block's footprint (z in [-1.5, 0.5]) and its edge
    prt::sampleLightmap(map, 0.40, 0.05 + 0.9 * s, a.data());
    prt::sampleLightmap(map, 0.55, 0.05 + 0.9 * s, b.data());
    worst = std::max(worst, std::abs(a[0] - b[0]) / (std::sqrt(kPi) / 2));
  }
  return worst;
}
}  // namespace

// Seams: the fit's seam constraints make both sides of a UV seam filter to the same value (Iwanicki; ands/
// seamoptimizer). Point sampling bakes each side on its own, so the noise and the bilinear reconstruction
// differ across it; the fit's jump is a fraction of that.
TEST(Lightmap, LeastSquaresStitchesAUvSeam) {
  const prt::Scene scene = seamScene();
  const auto seams = prt::seamSamples(scene.primitives[0], 1, 32, 32);
  EXPECT_EQ(seams.size(), 2u * size_t(std::ceil(5.0 * 0.45 * 32)));       // two edges along x = 0, 5 samples a texel
  EXPECT_TRUE(prt::seamSamples(scene.primitives[1], 1, 32, 32).empty());  // the box's edges are creases (90 degrees)
  const prt::BakeResult p = bakeScene(scene, lightmapSettings(32, prt::Fit::Filled, 256));
  const prt::BakeResult l = bakeScene(scene, lightmapSettings(32, prt::Fit::LeastSquares, 64));
  const double dp = seamDiscontinuity(p.lightmaps[0]), dl = seamDiscontinuity(l.lightmaps[0]);
  std::printf("largest jump of t_0 across the seam (relative to the unoccluded value): point %.4f, least squares %.4f\n", dp, dl);
  EXPECT_LT(dl, 0.01);
  EXPECT_LT(dl, 0.25 * dp);
}

// Gutters: every bilinear lookup at a point of the surface reads only baked or filled texels (padding >= 1),
// also where points are buried (under the resting block). Without padding some lookups read empty texels,
// which is what the gutters are for.
TEST(Lightmap, GuttersCoverEveryBilinearLookup) {
  const prt::Scene scene = seamScene();
  for (prt::Fit fit : {prt::Fit::Filled, prt::Fit::LeastSquares})
    for (int padding : {0, 1, 2}) {
      prt::BakeSettings s = lightmapSettings(32, fit, 64);
      s.lightmap.padding = padding;
      const prt::BakeResult r = bakeScene(scene, s);
      size_t empty = 0, lookups = 0;
      for (const prt::Lightmap& map : r.lightmaps) {
        const prt::Primitive& prim = scene.primitives[size_t(scene.instances[map.instance].primitive)];
        for (const auto& pt : prt::surfacePoints(scene, map.instance, 20000, 3)) {
          // Not the block's bottom: it rests on the floor, in contact (bake.h, Contacts), with no texel of its own.
          if (prim.normals[prim.triangles[3 * size_t(pt.first)]][1] < -0.5f) continue;
          const auto uv = prt::uvAt(prim, 1, pt.first, pt.second);
          const prt::BilinearStencil st = prt::bilinearStencil(uv[0], uv[1], map.width, map.height);
          for (uint32_t t : st.texel) empty += map.state[t] == uint8_t(prt::TexelState::Empty);
          ++lookups;
        }
      }
      std::printf("%s, padding %d: %zu empty texels read in %zu lookups\n", prt::toString(fit), padding, empty, lookups);
      if (padding > 0) {
        EXPECT_EQ(empty, 0u) << prt::toString(fit) << " padding " << padding;
      } else {
        EXPECT_GT(empty, 0u) << prt::toString(fit);  // what the gutters are for
      }
    }
}

// Buried texels (under the resting block): the filled fit (the default) fills them from their neighbours, the
// point fit keeps them baked at zero (plain point sampling); every other texel is traced alike. (A chart buried
// whole, the block's bottom, has no neighbour to fill from and stays empty.)
TEST(Lightmap, PointKeepsBuriedTexelsZeroFilledFillsThem) {
  const prt::Scene scene = seamScene();
  const prt::BakeResult p = bakeScene(scene, lightmapSettings(32, prt::Fit::Point, 64));
  const prt::BakeResult f = bakeScene(scene, lightmapSettings(32, prt::Fit::Filled, 64));
  ASSERT_EQ(p.lightmaps.size(), f.lightmaps.size());
  size_t buried = 0;
  for (size_t k = 0; k < p.lightmaps.size(); ++k) {
    const prt::Lightmap &a = p.lightmaps[k], &b = f.lightmaps[k];
    EXPECT_EQ(a.buriedTexels, b.buriedTexels);
    buried += b.buriedTexels;
    const size_t nc = size_t(a.channels) * size_t(a.coefficientCount);
    size_t zeroFilled = 0;
    for (size_t t = 0; t < a.state.size(); ++t) {
      const bool zero = std::all_of(&a.coefficients[t * nc], &a.coefficients[t * nc] + nc, [](float x) { return x == 0.0f; });
      if (a.state[t] == uint8_t(prt::TexelState::Baked) && zero && b.state[t] != uint8_t(prt::TexelState::Baked)) ++zeroFilled;
      if (b.state[t] == uint8_t(prt::TexelState::Baked)) {
        EXPECT_EQ(a.state[t], b.state[t]) << t;
        for (size_t x = 0; x < nc; ++x) EXPECT_EQ(a.coefficients[t * nc + x], b.coefficients[t * nc + x]) << t;
      }
    }
    EXPECT_EQ(zeroFilled, b.buriedTexels) << k;
  }
  EXPECT_GT(buried, 0u);
}

// The same bake with 1 and 2 threads: bit-identical lightmaps.
TEST(Lightmap, DeterministicForAnyThreadCount) {
  const prt::Scene scene = seamScene();
  for (prt::Fit fit : {prt::Fit::Filled, prt::Fit::LeastSquares}) {
    prt::BakeSettings s = lightmapSettings(32, fit, 64);
    s.projection = prt::Projection::Optimal;
    s.threads = 1;
    const prt::BakeResult a = bakeScene(scene, s);
    s.threads = 2;
    const prt::BakeResult b = bakeScene(scene, s);
    ASSERT_EQ(a.lightmaps.size(), b.lightmaps.size());
    for (size_t k = 0; k < a.lightmaps.size(); ++k) {
      EXPECT_EQ(a.lightmaps[k].coefficients, b.lightmaps[k].coefficients);
      EXPECT_EQ(a.lightmaps[k].normals, b.lightmaps[k].normals);
      EXPECT_EQ(a.lightmaps[k].state, b.lightmaps[k].state);
    }
  }
}

namespace {
// A glTF file of one floor quad (two triangles) whose TEXCOORD_1 is given (empty: none).
std::string writeQuad(const TempDir& dir, const std::string& name, const std::vector<Vec2f>& uv1) {
  prt::GltfDocument d;
  prt::GltfPrimitiveData q = prt::grid({-1, 0, 1}, {2, 0, 0}, {0, 0, -2}, 1, 1);
  q.texcoords1 = uv1;
  d.meshes.push_back({q});
  d.nodes.push_back({"quad", 0, {}, {}, {}, {}, {}});
  d.scenes.push_back({0});
  std::string err;
  EXPECT_TRUE(prt::writeGltfFile(d, dir.file(name), &err)) << err;
  return dir.file(name);
}
}  // namespace

// Bad UVs: no lightmap UV set, UVs outside [0, 1], triangles overlapping in UV space (measured): each a clear
// error naming the primitive; nothing is written.
TEST(Lightmap, BadUvsAreClearErrorsAndWriteNothing) {
  TempDir dir;
  const struct {
    const char* name;
    std::vector<Vec2f> uv;
    const char* expect;
  } cases[] = {
      {"none.glb", {}, "mesh 0 primitive 0 (node 0): has no TEXCOORD_1"},
      {"outside.glb", {{0.1f, 0.1f}, {1.2f, 0.1f}, {0.1f, 0.9f}, {0.9f, 0.9f}}, "1 TEXCOORD_1 coordinate(s) lie outside [0, 1] (vertex 1"},
      // The quad's triangles (0, 1, 3) and (0, 3, 2) with vertex 2 folded over to the side of vertex 1.
      {"overlap.glb", {{0.1f, 0.1f}, {0.9f, 0.1f}, {0.9f, 0.5f}, {0.5f, 0.9f}}, "triangles overlap in TEXCOORD_1"},
  };
  for (const auto& c : cases) {
    const std::string in = writeQuad(dir, c.name, c.uv);
    const std::string out = dir.file(std::string(c.name) + ".json");
    const prt::PipelineResult r = bakeFile(in, out, lightmapSettings(16, prt::Fit::Filled, 16));
    EXPECT_FALSE(r.ok) << c.name;
    EXPECT_NE(r.error.find(c.expect), std::string::npos) << r.error;
    EXPECT_NE(r.error.find(c.name), std::string::npos) << r.error;  // names the input
    std::printf("%s\n", r.error.c_str());
  }
  EXPECT_EQ(fileNames(dir.path.string()).size(), 3u);  // the inputs only
  // --lightmap-uv 0 on a file without TEXCOORD_0 says so too.
  prt::BakeSettings s0 = lightmapSettings(16, prt::Fit::Filled, 16);
  s0.lightmap.uvSet = 0;
  const prt::PipelineResult r0 = bakeFile(dir.file("outside.glb"), dir.file("uv0.json"), s0);
  EXPECT_NE(r0.error.find("has no TEXCOORD_0"), std::string::npos) << r0.error;
}

// The overlap is measured: one UV triangle laid half over another covers an area of exactly that half.
TEST(Lightmap, UvOverlapIsMeasured) {
  prt::Primitive p;
  p.positions = {{0, 0, 0}, {1, 0, 0}, {0, 0, -1}, {1, 0, -1}, {2, 0, 0}, {2, 0, -1}};
  p.normals.assign(6, {0, 1, 0});
  p.triangles = {0, 1, 2, 3, 4, 5};
  // Triangle A: (0.1, 0.1), (0.5, 0.1), (0.1, 0.5), area 0.08. Triangle B: A shifted by 0.2 in u: the
  // intersection is the triangle (0.3, 0.1), (0.5, 0.1), (0.3, 0.3), area 0.02.
  p.texcoords[1] = {{0.1f, 0.1f}, {0.5f, 0.1f}, {0.1f, 0.5f}, {0.3f, 0.1f}, {0.7f, 0.1f}, {0.3f, 0.5f}};
  int a = -1, b = -1;
  EXPECT_NEAR(prt::uvOverlapArea(p, 1, &a, &b), 0.02, 1e-7);
  EXPECT_EQ(a, 0);
  EXPECT_EQ(b, 1);
  const std::string msg = prt::uvProblem(p, 1, 100, 100, "mesh 7 primitive 0");
  EXPECT_NE(msg.find("200 texels at 100x100, 12.5% of the UV area; e.g. triangles 0 and 1"), std::string::npos) << msg;
  // At 3 x 3 texels the same overlap is 0.18 texels, within the tolerance for slivers: a warning, no error.
  std::string warning;
  EXPECT_EQ(prt::uvProblem(p, 1, 3, 3, "mesh 7 primitive 0", &warning), "");
  EXPECT_NE(warning.find("overlap in TEXCOORD_1 by 0.18 texels at 3x3"), std::string::npos) << warning;
  // A triangle without area in UV space (all its UVs on a line) owns no texel: a warning says so.
  p.texcoords[1] = {{0.1f, 0.1f}, {0.5f, 0.1f}, {0.1f, 0.5f}, {0.6f, 0.6f}, {0.7f, 0.7f}, {0.8f, 0.8f}};
  warning.clear();
  EXPECT_EQ(prt::uvProblem(p, 1, 16, 16, "mesh 7 primitive 0", &warning), "");
  EXPECT_NE(warning.find("1 of its 2 triangles have no area in TEXCOORD_1"), std::string::npos) << warning;
  // Triangles that only share an edge do not overlap.
  p.texcoords[1] = {{0.1f, 0.1f}, {0.5f, 0.1f}, {0.1f, 0.5f}, {0.5f, 0.5f}, {0.1f, 0.5f}, {0.5f, 0.1f}};
  EXPECT_EQ(prt::uvOverlapArea(p, 1, &a, &b), 0.0);
  EXPECT_EQ(a, -1);
}

// Sizes are checked before anything is read: the CLI refuses a bad SIZE and a size out of range (exit 2).
TEST(Lightmap, BadSizesAreRefused) {
  TempDir dir;
  const std::string in = std::string(PRTBAKE_ASSETS) + "/lightmap_courtyard.glb";
  for (const char* size : {"0", "9000", "12x", "x12", "-4", "1e3", "64x64x2"}) {
    const RunResult r = run({kExe, "bake", in, "-o", dir.file("o.json"), "--lightmap", size, "--samples", "4"});
    EXPECT_EQ(r.status, 2) << size << ": " << r.output;
    EXPECT_NE(r.output.find("prtbake: error: --lightmap: "), std::string::npos) << r.output;
  }
  const RunResult r = run({kExe, "bake", in, "-o", dir.file("o.json"), "--lightmap-fit", "least-squares", "--samples", "4"});
  EXPECT_EQ(r.status, 2) << r.output;  // --lightmap-fit without --lightmap
  EXPECT_NE(r.output.find("prtbake: error: --lightmap-fit applies to --lightmap only"), std::string::npos) << r.output;
  EXPECT_TRUE(fileNames(dir.path.string()).empty());
  // Lightmaps are held in memory until the write: 64 instances of 8192 x 8192 (about 450 GiB) are refused
  // before anything is traced, with the estimate.
  prt::Scene scene;
  for (int i = 0; i < 64; ++i) addInstance(scene, lightmappedFloor(1), prt::Mat4::translation(10.0 * i, 0, 0));
  prt::BakeResult out;
  std::string err;
  EXPECT_FALSE(prt::bake(scene, lightmapSettings(8192, prt::Fit::Filled, 4), &out, &err));
  EXPECT_NE(err.find("64 lightmaps of 8192x8192 need about"), std::string::npos) << err;
}

// End to end through the files: bake with lightmaps, read back bit for bit (EXR channels by name), info,
// compare (identical: 0 difference; another seed: a texel-wise difference), render through the lightmap.
TEST(Lightmap, FilesRoundTripInfoCompareAndRender) {
  TempDir dir;
  const std::string in = std::string(PRTBAKE_ASSETS) + "/lightmap_courtyard.glb";
  prt::BakeSettings s = lightmapSettings(64, prt::Fit::LeastSquares, 32);
  const prt::PipelineResult r = bakeFile(in, dir.file("a.json"), s);
  ASSERT_TRUE(r.ok) << r.error;
  prt::StoredBake f;
  std::string err;
  ASSERT_TRUE(prt::readBake(dir.file("a.json"), &f, &err)) << err;
  ASSERT_EQ(f.result.lightmaps.size(), r.bake.lightmaps.size());
  EXPECT_EQ(f.settings.lightmap.width, 64);
  EXPECT_EQ(f.settings.lightmap.fit, prt::Fit::LeastSquares);
  EXPECT_EQ(f.result.texelRays, r.bake.texelRays);
  for (size_t k = 0; k < f.result.lightmaps.size(); ++k) {
    EXPECT_EQ(f.result.lightmaps[k].coefficients, r.bake.lightmaps[k].coefficients) << k;
    EXPECT_EQ(f.result.lightmaps[k].normals, r.bake.lightmaps[k].normals) << k;
    EXPECT_EQ(f.result.lightmaps[k].state, r.bake.lightmaps[k].state) << k;
    EXPECT_EQ(f.result.lightmaps[k].coveredTexels, r.bake.lightmaps[k].coveredTexels) << k;
    EXPECT_TRUE(std::filesystem::exists(prt::lightmapPathFor(dir.file("a.json"), k)));
  }
  prt::Image img;
  ASSERT_TRUE(prt::readImage(dir.file("a.lightmap0.exr"), &img, &err, 64)) << err;
  EXPECT_EQ(img.channels, 13);
  const RunResult info = run({kExe, "info", dir.file("a.json")});
  EXPECT_EQ(info.status, 0) << info.output;
  EXPECT_NE(
      info.output.find("lightmaps.width 64, lightmaps.height 64, lightmaps.uvSet 1, lightmaps.fit least-squares, lightmaps.padding 2"),
      std::string::npos)
      << info.output;
  EXPECT_NE(info.output.find("a.lightmap4.exr"), std::string::npos) << info.output;
  std::filesystem::copy_file(dir.file("a.json"), dir.file("same.json"));
  std::filesystem::copy_file(dir.file("a.bin"), dir.file("same.bin"));
  for (size_t k = 0; k < f.result.lightmaps.size(); ++k)
    std::filesystem::copy_file(prt::lightmapPathFor(dir.file("a.json"), k), dir.file("same.lightmap" + std::to_string(k) + ".exr"));
  EXPECT_EQ(run({kExe, "compare", dir.file("a.json"), dir.file("same.json")}).status, 0);
  s.seed = 7;
  ASSERT_TRUE(bakeFile(in, dir.file("b.json"), s).ok);
  const RunResult cmp = run({kExe, "compare", dir.file("a.json"), dir.file("b.json"), "--format", "json"});
  EXPECT_EQ(cmp.status, 1) << cmp.output;
  const auto j = nlohmann::json::parse(cmp.output);
  EXPECT_GT(j["lightmaps"]["maxAbs"].get<double>(), 1e-3);
  EXPECT_EQ(j["lightmaps"]["maps"].size(), 5u);
  // Render: through the lightmap the floor's contact shadow is resolved; the vertex values (9 floor vertices)
  // cannot show it. The two images differ; --vertex-values gives the vertex render.
  const std::string bake = dir.file("a.json");
  ASSERT_EQ(run({kExe, "render", bake, "--scene", in, "--show", "ao", "-o", dir.file("lm.exr")}).status, 0);
  ASSERT_EQ(run({kExe, "render", bake, "--scene", in, "--show", "ao", "--vertex-values", "-o", dir.file("vx.exr")}).status, 0);
  prt::Image lm, vx;
  ASSERT_TRUE(prt::readImage(dir.file("lm.exr"), &lm, &err)) << err;
  ASSERT_TRUE(prt::readImage(dir.file("vx.exr"), &vx, &err)) << err;
  double diff = 0;
  for (size_t i = 0; i < lm.pixels.size(); ++i) diff = std::max(diff, double(std::abs(lm.pixels[i] - vx.pixels[i])));
  EXPECT_GT(diff, 0.1);
}

// Shards of a lightmap bake hold whole textures (by instance); merged, every file equals the one bake's byte for
// byte (the EXRs carry no time stamp), and the baked glTF records each primitive's lightmap in its extras.
TEST(Lightmap, ShardsMergeToTheWholeBakeAndTheBakedGltfRecordsThem) {
  TempDir dir;
  const std::string in = std::string(PRTBAKE_ASSETS) + "/lightmap_courtyard.glb";
  const std::vector<std::string> common = {"--lightmap", "32", "--lightmap-fit", "least-squares", "--samples", "16", "-q"};
  ASSERT_EQ(run(concat(concat({kExe, "bake", in, "-o", dir.file("w.json")}, common), {"--gltf", dir.file("w.glb")})).status, 0);
  std::vector<std::string> merge = {kExe, "merge", dir.file("m.json")};
  for (int i = 0; i < 3; ++i) {
    const std::string out = dir.file("s" + std::to_string(i) + ".json");
    const RunResult r = run(concat(concat({kExe, "bake", in, "-o", out}, common), {"--shard", std::to_string(i) + "/3"}));
    ASSERT_EQ(r.status, 0) << r.output;
    merge.push_back(out);
  }
  const RunResult m = run(merge);
  ASSERT_EQ(m.status, 0) << m.output;
  for (int k = 0; k < 5; ++k) {
    const std::string name = ".lightmap" + std::to_string(k) + ".exr";
    EXPECT_EQ(readAll(dir.file("m" + name)), readAll(dir.file("w" + name))) << name;
  }
  EXPECT_EQ(readAll(dir.file("m.bin")), readAll(dir.file("w.bin")));
  prt::StoredBake s1;
  std::string err;
  ASSERT_TRUE(prt::readBake(dir.file("s1.json"), &s1, &err)) << err;
  ASSERT_EQ(s1.result.lightmaps.size(), 2u);  // instances 1 and 2 of 5: shardRange(5, 1, 3)
  EXPECT_EQ(s1.result.lightmaps[0].instance, 1u);
  // The baked glTF: each primitive's PRTBAKE_lightmap (its textures relative to the .glb, UV set and size), the
  // conventions at the root, the extension used but not required.
  const std::string glb = readAll(dir.file("w.glb"));
  const uint32_t jsonLength =
      uint32_t(uint8_t(glb[12])) | uint32_t(uint8_t(glb[13])) << 8 | uint32_t(uint8_t(glb[14])) << 16 | uint32_t(uint8_t(glb[15])) << 24;
  const auto doc = nlohmann::json::parse(glb.substr(20, jsonLength));
  const auto& lm = doc["meshes"][0]["primitives"][0]["extensions"]["PRTBAKE_lightmap"];
  EXPECT_EQ(lm["textures"],
            nlohmann::json::parse(R"([{"uri": "w.lightmap0.sh0.exr"}, {"uri": "w.lightmap0.sh1.exr"}, {"uri": "w.lightmap0.sh2.exr"}])"));
  EXPECT_EQ(lm["texCoord"], 1);
  EXPECT_EQ(lm["width"], 32);
  EXPECT_EQ(doc["extensions"]["PRTBAKE_lightmap"]["coefficients"], 9);
  EXPECT_EQ(doc["extensionsUsed"], nlohmann::json::array({"PRTBAKE_lightmap"}));
  const std::string schemas = kAssets + "/../extensions/PRTBAKE_lightmap/schema/";
  EXPECT_EQ(testutil::schemaProblem(doc["extensions"]["PRTBAKE_lightmap"],
                                    nlohmann::json::parse(readAll(schemas + "glTF.PRTBAKE_lightmap.schema.json")), "root"),
            "");
  for (const auto& mesh : doc["meshes"])
    for (const auto& prim : mesh["primitives"])
      EXPECT_EQ(
          testutil::schemaProblem(prim["extensions"]["PRTBAKE_lightmap"],
                                  nlohmann::json::parse(readAll(schemas + "mesh.primitive.PRTBAKE_lightmap.schema.json")), "primitive"),
          "");
  nlohmann::json extra = lm, missing = lm;
  extra["scale"] = 2;
  missing.erase("textures");
  const auto primSchema = nlohmann::json::parse(readAll(schemas + "mesh.primitive.PRTBAKE_lightmap.schema.json"));
  EXPECT_EQ(testutil::schemaProblem(extra, primSchema, "p"), "p: scale is not in the schema");
  EXPECT_EQ(testutil::schemaProblem(missing, primSchema, "p"), "p: no textures");
  EXPECT_FALSE(doc.contains("extensionsRequired"));
  // The textures decode to the engine coefficients, A_n c about each texel's normal (engine_transfer.h), within
  // half float's rounding (2^-11 of the value, 2^-25 below half's normal range) at every covered texel; their
  // values are half floats (each one survives a round trip through half), and they equal a standard bake's
  // texels (the same rays, the same fit: A_n c = b) up to that rounding.
  ASSERT_EQ(run(concat(concat({kExe, "bake", in, "-o", dir.file("std.json")}, common), {"--projection", "standard"})).status, 0);
  prt::StoredBake standard, optimal;
  ASSERT_TRUE(prt::readBake(dir.file("std.json"), &standard, &err)) << err;
  ASSERT_TRUE(prt::readBake(dir.file("w.json"), &optimal, &err)) << err;
  std::vector<prt::Image> textures(3);
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(prt::readImage(dir.file("w.lightmap0.sh" + std::to_string(k) + ".exr"), &textures[size_t(k)], &err)) << err;
    ASSERT_EQ(textures[size_t(k)].channels, 4);
  }
  const prt::Lightmap &ref = standard.result.lightmaps[0], &opt = optimal.result.lightmaps[0];
  const prt::DenseMatrix gram = prt::hemisphereGram(3);
  const auto halfRoundTrip = [](float x) {  // nearest half float (finite, normal or subnormal), as a float
    if (x == 0) return x;
    const int e = std::max(std::ilogb(x), -14);
    const double step = std::ldexp(1.0, e - 10);
    return float(std::nearbyint(double(x) / step) * step);
  };
  double worstBound = 0, worstStandard = 0;
  size_t covered = 0;
  for (size_t t = 0; t < opt.state.size(); ++t) {
    double c[9], n[3] = {opt.normals[3 * t], opt.normals[3 * t + 1], opt.normals[3 * t + 2]}, e[9];
    for (int i = 0; i < 9; ++i) c[i] = opt.coefficients[t * 9 + size_t(i)];
    const bool empty = opt.state[t] == uint8_t(prt::TexelState::Empty);
    if (!empty) {
      ++covered;
      ASSERT_TRUE(prt::normalizeInPlace(n));
      prt::engineFromStoredAt(gram, 3, 3, n, c, e);
    }
    for (int i = 0; i < 9; ++i) {
      const float h = textures[size_t(i / 4)].pixels[4 * t + size_t(i % 4)];
      EXPECT_EQ(h, halfRoundTrip(h));
      if (empty) {
        EXPECT_EQ(h, 0.0f);
        continue;
      }
      const double bound = std::ldexp(std::abs(float(e[i])), -11) + std::ldexp(1.0, -25);
      worstBound = std::max(worstBound, std::abs(h - float(e[i])) / bound);
      if (ref.state[t] == uint8_t(prt::TexelState::Baked))
        worstStandard = std::max(worstStandard, std::abs(h - ref.coefficients[t * 9 + size_t(i)]) / (bound + 1e-6));
    }
    for (int q = 1; q < 4; ++q) EXPECT_EQ(textures[2].pixels[4 * t + size_t(q)], 0.0f);  // components past the last value
  }
  EXPECT_GT(covered, 100u);
  EXPECT_LE(worstBound, 1.0);
  EXPECT_LE(worstStandard, 1.0);
}

// Bounces through lightmaps: each texel's point gathers the vertex passes 0..N-1 over its own rays (one final
// gather, point_tracer.h). The inside of a sphere with a 60-degree cap removed has the closed form t_0 = (sqrt(pi)/2)
// (1 - F) sum_k (rho F)^k, F = 3/4, the same at every point: the mean of the texels matches it as the vertices' does
// (tests/test_bounce.cpp), grey and coloured (3 channels), and the texels scatter little about it.
TEST(Lightmap, BouncesInACavityMatchTheClosedForm) {
  const double cap = kPi / 3.0, wall = (1.0 + std::cos(cap)) / 2.0;
  const auto closedForm = [&](double rho, int bounces) {
    double sum = 0.0, term = 1.0;
    for (int k = 0; k <= bounces; ++k, term *= rho * wall) sum += term;
    return std::sqrt(kPi) / 2 * (1.0 - wall) * sum;
  };
  for (const std::array<float, 3>& rgb : {std::array<float, 3>{0.8f, 0.8f, 0.8f}, std::array<float, 3>{0.9f, 0.5f, 0.2f}}) {
    prt::Scene scene;
    prt::GltfPrimitiveData d = prt::sphericalCavity({0, 0, 0}, 1.0, cap, 24, 48);  // TEXCOORD_0: (longitude, polar angle)
    d.material = 0;
    addInstance(scene, d);
    prt::Material m;
    m.baseColorFactor = {rgb[0], rgb[1], rgb[2], 1.0f};
    m.metallicFactor = 0.0f;
    scene.materials.push_back(m);
    for (prt::Fit fit : {prt::Fit::Filled, prt::Fit::LeastSquares}) {
      prt::BakeSettings s = lightmapSettings(32, fit, fit == prt::Fit::Filled ? 1024 : 256);
      s.lightmap.uvSet = 0;
      s.bounces = 3;
      const prt::BakeResult r = bakeScene(scene, s);
      ASSERT_EQ(r.lightmaps.size(), 1u);
      const prt::Lightmap& map = r.lightmaps[0];
      ASSERT_EQ(map.channels, rgb[0] == rgb[1] ? 1 : 3);
      EXPECT_TRUE(r.gatherSource.empty());  // released
      for (int c = 0; c < map.channels; ++c) {
        double sum = 0, sq = 0;
        size_t n = 0;
        for (size_t t = 0; t < map.state.size(); ++t) {
          if (map.state[t] != uint8_t(prt::TexelState::Baked)) continue;
          const double t0 = map.coefficients[(t * size_t(map.channels) + size_t(c)) * 9];
          sum += t0;
          sq += t0 * t0;
          ++n;
        }
        const double mean = sum / double(n), spread = std::sqrt(std::max(0.0, sq / double(n) - mean * mean));
        const double want = closedForm(rgb[size_t(c)], 3);
        std::printf("%s, %s, channel %d: mean t_0 of %zu texels %.5f, closed form %.5f (%.2f%%), spread %.4f\n", prt::toString(fit),
                    map.channels == 1 ? "grey" : "colour", c, n, mean, want, 100.0 * (mean / want - 1.0), spread);
        EXPECT_NEAR(mean, want, 0.01 * want);
        EXPECT_LT(spread, 0.03 * want);
      }
    }
  }
}

// The gathered bounces are turned into the bake's frame: in the mesh frame a rotated cavity's lightmap equals the
// unrotated one's (the same rays, moved), every coefficient, not only t_0.
TEST(Lightmap, BouncesOfARotatedInstanceInTheMeshFrame) {
  prt::Material m;
  m.baseColorFactor = {0.7f, 0.7f, 0.7f, 1.0f};
  m.metallicFactor = 0.0f;
  prt::BakeResult r[2];
  for (int k = 0; k < 2; ++k) {
    prt::Scene scene;
    prt::GltfPrimitiveData d = prt::sphericalCavity({0, 0, 0}, 1.0, kPi / 3.0, 12, 24);
    d.material = 0;
    addInstance(scene, d, k ? prt::Mat4::translation(2, 1, -3) * prt::Mat4::rotation(0.3, 0.5, -0.2, 0.787) : prt::Mat4::identity());
    scene.materials.push_back(m);
    prt::BakeSettings s = lightmapSettings(16, prt::Fit::Filled, 256);
    s.lightmap.uvSet = 0;
    s.bounces = 2;
    r[k] = bakeScene(scene, s);
  }
  double worst = 0;
  for (size_t i = 0; i < r[0].lightmaps[0].coefficients.size(); ++i)
    worst = std::max(worst, double(std::abs(r[0].lightmaps[0].coefficients[i] - r[1].lightmaps[0].coefficients[i])));
  std::printf("largest difference of a texel coefficient, rotated against unrotated: %.3g\n", worst);
  EXPECT_LT(worst, 1e-3);
}

// The fit's points are stratified in every texel, for any count: each texel of a fully covered map gets exactly
// K points inside it, spread over the whole texel (their mean offset from the centres is near 0 in both axes).
TEST(Lightmap, FitPointsAreStratifiedPerTexel) {
  prt::Scene scene;
  prt::GltfPrimitiveData q = prt::grid({0, 0, 0}, {1, 0, 0}, {0, 0, -1}, 1, 1);
  q.texcoords1 = {{0, 0}, {1, 0}, {0, 1}, {1, 1}};
  addInstance(scene, q);
  for (int k : {1, 2, 3, 4, 5, 6}) {
    const auto pts = prt::texelStratifiedPoints(scene, 0, 1, 32, 32, k, 7);
    std::vector<int> count(1024, 0);
    double dx = 0, dy = 0, weight = 0;
    for (const auto& p : pts) {
      const auto uv = prt::uvAt(scene.primitives[0], 1, p.triangle, p.w);
      const int x = std::min(31, int(uv[0] * 32)), y = std::min(31, int(uv[1] * 32));
      ++count[size_t(y * 32 + x)];
      dx += uv[0] * 32 - (x + 0.5);
      dy += uv[1] * 32 - (y + 0.5);
      weight += p.weight;
    }
    for (int c : count) EXPECT_EQ(c, k) << k << " points a texel";
    EXPECT_LT(std::abs(dx / double(pts.size())), 0.05) << k;  // (4 sigma of a uniform offset at 1024 points: 0.036)
    EXPECT_LT(std::abs(dy / double(pts.size())), 0.05) << k;
    EXPECT_NEAR(weight, 1.0, 1e-9) << k;  // the weights add up to the surface's area
  }
}

// More shards than instances: a shard that holds no lightmap writes an empty list, and merge assembles the rest.
TEST(Lightmap, AShardWithoutInstancesMerges) {
  TempDir dir;
  const std::string in = writeQuad(dir, "quad.glb", {{0.1f, 0.1f}, {0.9f, 0.1f}, {0.1f, 0.9f}, {0.9f, 0.9f}});
  std::vector<std::string> merge = {kExe, "merge", dir.file("m.json")};
  for (int i = 0; i < 2; ++i) {
    const std::string out = dir.file("s" + std::to_string(i) + ".json");
    const RunResult r = run({kExe, "bake", in, "-o", out, "--lightmap", "8", "--samples", "8", "-q", "--shard", std::to_string(i) + "/2"});
    ASSERT_EQ(r.status, 0) << r.output;
    merge.push_back(out);
  }
  ASSERT_EQ(run({kExe, "bake", in, "-o", dir.file("w.json"), "--lightmap", "8", "--samples", "8", "-q"}).status, 0);
  const RunResult m = run(merge);
  ASSERT_EQ(m.status, 0) << m.output;
  EXPECT_EQ(readAll(dir.file("m.lightmap0.exr")), readAll(dir.file("w.lightmap0.exr")));
}

// UVs tiled over the square (every quad of a 100 x 100 grid on the same UVs, as a tiling TEXCOORD_0 is): refused
// quickly with the overlap, without bucketing every pair.
TEST(Lightmap, TiledUvsAreRefusedQuickly) {
  prt::GltfPrimitiveData g = prt::grid({0, 0, 0}, {10, 0, 0}, {0, 0, -10}, 100, 100);
  for (int j = 0; j <= 100; ++j)
    for (int i = 0; i <= 100; ++i) g.texcoords1.push_back(Vec2f(float(i % 2), float(j % 2)));
  const prt::Primitive p = toPrimitive(g);
  const std::string msg = prt::uvProblem(p, 1, 64, 64, "mesh 0 primitive 0");
  EXPECT_NE(msg.find("triangles overlap in TEXCOORD_1"), std::string::npos) << msg;
}

// `prtbake shade` of a bake with lightmaps also writes each instance's lightmap of irradiance (R, G, B = E per
// texel): at every baked texel of a standard, world-frame bake E_c = sum_k l_k,c t_k of the texel's coefficients.
TEST(Lightmap, ShadeWritesIrradianceLightmaps) {
  TempDir dir;
  const std::string in = std::string(PRTBAKE_ASSETS) + "/lightmap_courtyard.glb";
  ASSERT_EQ(run({kExe, "sky", "-o", dir.file("sky.exr")}).status, 0);
  ASSERT_EQ(run({kExe, "light", dir.file("sky.exr"), "-o", dir.file("light.json"), "--bands", "3"}).status, 0);
  const RunResult b = run({kExe, "bake", in, "-o", dir.file("b.json"), "--lightmap", "32", "--samples", "16", "--projection", "standard",
                           "--frame", "world", "-q"});
  ASSERT_EQ(b.status, 0) << b.output;
  const RunResult s =
      run({kExe, "shade", dir.file("b.json"), "--scene", in, "--light", dir.file("light.json"), "-o", dir.file("lit.json")});
  ASSERT_EQ(s.status, 0) << s.output;
  const auto lit = nlohmann::json::parse(readAll(dir.file("lit.json")));
  ASSERT_EQ(lit["lightmaps"].size(), 5u);
  EXPECT_EQ(lit["lightmaps"][2]["uri"], "lit.lightmap2.exr");
  prt::StoredBake bake;
  prt::ShLight light;
  std::string err;
  ASSERT_TRUE(prt::readBake(dir.file("b.json"), &bake, &err)) << err;
  ASSERT_TRUE(prt::readLight(dir.file("light.json"), &light, &err)) << err;
  for (size_t k = 0; k < bake.result.lightmaps.size(); ++k) {
    prt::Image img;
    ASSERT_TRUE(prt::readImage(dir.file("lit.lightmap" + std::to_string(k) + ".exr"), &img, &err)) << err;
    ASSERT_EQ(img.channels, 3);
    const prt::Lightmap& map = bake.result.lightmaps[k];
    double worst = 0, scale = 0;
    for (size_t t = 0; t < map.state.size(); ++t) {
      if (map.state[t] != uint8_t(prt::TexelState::Baked)) continue;
      for (int c = 0; c < 3; ++c) {
        double e = 0;
        for (int i = 0; i < 9; ++i) e += light.rgb[size_t(i)][size_t(c)] * map.coefficients[t * 9 + size_t(i)];
        worst = std::max(worst, std::abs(e - img.pixels[t * 3 + size_t(c)]));
        scale = std::max(scale, std::abs(e));
      }
    }
    EXPECT_LT(worst, 1e-5 * scale) << "lightmap " << k;
  }
}

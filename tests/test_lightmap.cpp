// Lightmaps (lightmap.h): texels against the wall's closed form, the least-squares fit exact in the bilinear
// space and better than point sampling at equal rays, seams stitched, gutters complete, bad UVs refused,
// files written, read back and used.
#include "test_util.h"

#include <random>

#include "prt/bake/lightmap.h"
#include "prt/bake/vertex_fit.h"
#include "prt/files/lightmap_files.h"
#include "prt/files/output.h"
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
  prt::BakeSettings s = lightmapSettings(16, prt::Fit::Point, 4096);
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
  samples.weight = 1.0 / n;
  for (size_t j = 0; j < n; ++j) {
    const double u = 0.1 + 0.8 * unit(rng), v = 0.1 + 0.8 * unit(rng);
    const prt::BilinearStencil st = prt::bilinearStencil(u, v, size, size);
    double f = 0;
    for (int k = 0; k < 4; ++k) f += st.weight[k] * truth[st.texel[k]];
    samples.stencil.push_back(st);
    samples.kept.push_back(1);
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
  const prt::BakeResult a = bakeScene(scene, lightmapSettings(16, prt::Fit::Point, 1024));
  const prt::BakeResult b = bakeScene(scene, lightmapSettings(16, prt::Fit::LeastSquares, 256));
  EXPECT_EQ(a.texelRays, b.texelRays);  // equal rays
  const double ep = lightmapSurfaceError(scene, a.lightmaps[0], pts, rv, kept, 1);
  const double el = lightmapSurfaceError(scene, b.lightmaps[0], pts, rv, kept, 1);
  const double ep9 = lightmapSurfaceError(scene, a.lightmaps[0], pts, rv, kept, 9);
  const double el9 = lightmapSurfaceError(scene, b.lightmaps[0], pts, rv, kept, 9);
  std::printf("surface L2 error of t_0: point %.4f, least squares %.4f; of 9 coefficients: %.4f, %.4f\n", ep, el, ep9, el9);
  EXPECT_LT(el, ep);
  EXPECT_LT(el9, ep9);
}

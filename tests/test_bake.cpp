// The bake against closed forms: unoccluded vertices, a closed box, a wall, transforms, determinism.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "prt/bake/bake.h"
#include "prt/math/hemisphere.h"
#include "prt/testing/procedural.h"
#include "prt/math/sampling.h"
#include "prt/math/sh.h"
#include "test_util.h"

using namespace prt;
using testutil::kPi;

namespace {

// A quadrature over the hemisphere around unit n, exact for polynomials of degree <= 31.
struct HemiQuad {
  std::vector<std::array<double, 3>> w;
  std::vector<double> weight;
  explicit HemiQuad(const std::array<double, 3>& n) {
    double t[3], b[3];
    orthonormalBasis(n.data(), t, b);
    SphereQuadrature q(16, 32, 0.0, 1.0);
    for (int k = 0; k < q.size(); ++k) {
      std::array<double, 3> d;
      for (int i = 0; i < 3; ++i) d[i] = t[i] * q.x[k] + b[i] * q.y[k] + n[i] * q.z[k];
      w.push_back(d);
      weight.push_back(q.w[k]);
    }
  }
};

// A small triangle through p, perpendicular to n: its vertices see the whole hemisphere.
GltfPrimitiveData lonelyTriangle(const std::array<double, 3>& p, const std::array<double, 3>& n) {
  double t[3], b[3];
  orthonormalBasis(n.data(), t, b);
  GltfPrimitiveData d;
  const double s = 0.01;
  const double corners[3][2] = {{0, 0}, {s, 0}, {0, s}};
  for (const auto& c : corners) {
    d.positions.push_back(
        {float(p[0] + c[0] * t[0] + c[1] * b[0]), float(p[1] + c[0] * t[1] + c[1] * b[1]), float(p[2] + c[0] * t[2] + c[1] * b[2])});
    d.normals.push_back({float(n[0]), float(n[1]), float(n[2])});
  }
  d.indices = {0, 1, 2};
  return d;
}

}  // namespace

// Unoccluded: the standard coefficients are the clamped-cosine zonal harmonics rotated to n,
//   b_lm = z_l sqrt(4 pi / (2l + 1)) Y_lm(n),
// and the tolerance is 4 standard deviations of the independent-sample estimator (pi/N) sum Y_i(w_k) with
// w_k ~ cos/pi:  sigma_i^2 = (pi^2 E[Y_i^2] - b_i^2) / N. The stratified sampler is well inside it.
TEST(Bake, UnoccludedVertexStandardIsRotatedClampedCosine) {
  const std::array<double, 3> n = [] {
    double v[3] = {0.3, -0.5, 0.81};
    double l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    return std::array<double, 3>{v[0] / l, v[1] / l, v[2] / l};
  }();
  Scene scene;
  testutil::addInstance(scene, lonelyTriangle({0.2, 0.1, -0.3}, n));
  for (int bands : {3, 5}) {
    BakeSettings s;
    s.bands = bands;
    s.samples = 4096;
    s.projection = Projection::Standard;
    const BakeResult r = testutil::bakeScene(scene, s);
    const int nc = shCount(bands);
    const std::array<double, 3> nf = {double(float(n[0])), double(float(n[1])), double(float(n[2]))};
    std::vector<double> yn(nc), expect(nc), var(nc, 0.0), y(nc);
    shEvaluate(bands, nf[0], nf[1], nf[2], yn.data());
    for (int l = 0; l < bands; ++l)
      for (int m = -l; m <= l; ++m) expect[shIndex(l, m)] = clampedCosineZonal(l) * std::sqrt(4 * kPi / (2 * l + 1)) * yn[shIndex(l, m)];
    HemiQuad hq(nf);
    for (size_t k = 0; k < hq.w.size(); ++k) {
      const double c = hq.w[k][0] * nf[0] + hq.w[k][1] * nf[1] + hq.w[k][2] * nf[2];
      shEvaluate(bands, hq.w[k][0], hq.w[k][1], hq.w[k][2], y.data());
      for (int i = 0; i < nc; ++i) var[i] += hq.weight[k] * c / kPi * kPi * kPi * y[i] * y[i];
    }
    EXPECT_NEAR(expect[0], std::sqrt(kPi) / 2, 1e-12);
    for (int v = 0; v < 3; ++v)
      for (int i = 0; i < nc; ++i) {
        const double sigma = std::sqrt(std::max(0.0, var[i] - expect[i] * expect[i]) / s.samples);
        EXPECT_NEAR(r.coefficients[v * nc + i], expect[i], 4 * sigma + 1e-6) << "bands " << bands << " v " << v << " i " << i;
      }
  }
}

// Far from the origin, where a float ulp (0.125 at 1e6) dwarfs the offset relative to the object's size
// (1e-5 of a 2.8 diagonal), a lone plane still sees the whole sky at every vertex: the origin offset grows
// with the position's magnitude (8 ulps), so no ray starts behind the plane or hits it at t ~ 0. Its
// transfer is then exactly t_0 = sqrt(pi)/2 (standard projection: band 0 of any visible set is its count).
TEST(Bake, APlaneFarFromTheOriginSeesTheWholeSky) {
  for (double far : {1e3, 1e6, 3e7}) {
    Scene scene;
    testutil::addInstance(scene, grid({0, 0, 0}, {0, 0, 2}, {2, 0, 0}, 8, 8),
                          Mat4::translation(far, 0.37 * far, -far) * Mat4::rotation(0.2, 0.1, 0.3, 0.927));
    BakeSettings s;
    s.bands = 1;
    s.samples = 256;
    s.projection = Projection::Standard;
    const BakeResult r = testutil::bakeScene(scene, s);
    size_t shadowed = 0;
    for (float c : r.coefficients) shadowed += c != float(std::sqrt(kPi) / 2);
    EXPECT_EQ(shadowed, 0u) << "at " << far;
  }
}

// Unoccluded, optimal: the reconstruction c.Y reproduces max(0, n.w) on H. Its L2(H) error is
// sqrt(db^T A^-1 db) <= |db| / sqrt(lambda_min(A)), with |db| bounded by 4 sigma as above.
TEST(Bake, UnoccludedVertexOptimalReproducesClampedCosine) {
  const std::array<double, 3> n = {0.0, 1.0, 0.0};  // glTF up
  Scene scene;
  testutil::addInstance(scene, lonelyTriangle({1, 2, 3}, n));
  for (int bands : {2, 3, 4}) {
    BakeSettings s;
    s.bands = bands;
    s.samples = 16384;
    const BakeResult r = testutil::bakeScene(scene, s);
    const int nc = shCount(bands);
    HemiQuad hq(n);
    double err2 = 0, norm2 = 0, sigma2 = 0;
    std::vector<double> y(nc);
    for (size_t k = 0; k < hq.w.size(); ++k) {
      shEvaluate(bands, hq.w[k][0], hq.w[k][1], hq.w[k][2], y.data());
      double rec = 0, sum2 = 0;
      for (int i = 0; i < nc; ++i) {
        rec += r.coefficients[i] * y[i];
        sum2 += y[i] * y[i];
      }
      const double f = hq.w[k][1];
      err2 += hq.weight[k] * (rec - f) * (rec - f);
      norm2 += hq.weight[k] * f * f;
      sigma2 += hq.weight[k] * (f / kPi) * kPi * kPi * sum2;  // sum_i pi^2 E[Y_i^2], an upper bound on sum_i var_i
    }
    const double lambdaMin = symmetricEigenvalues(hemisphereGram(bands)).front();
    const double bound = 4 * std::sqrt(sigma2 / s.samples) / std::sqrt(lambdaMin);
    std::printf("bands %d: optimal reconstruction L2(H) error %.3g (relative %.3g), bound %.3g\n", bands, std::sqrt(err2),
                std::sqrt(err2 / norm2), bound);
    EXPECT_LT(std::sqrt(err2), bound);
    EXPECT_LT(std::sqrt(err2 / norm2), 0.01);  // stated goal: 1% at 16k rays
  }
}

// The generated shapes (the bundled samples and many tests are made of them): every index in range, every
// vertex on a triangle (a vertex on none is not baked), and every triangle wound so that its face normal
// points along its vertices' normals (outward, or inward for a room).
TEST(Procedural, EveryVertexIsOnATriangleWoundAlongItsNormals) {
  const std::vector<std::pair<std::string, GltfPrimitiveData>> shapes{
      {"sphere 2x3", uvSphere({0, 0, 0}, 1.0, 2, 3)},     {"sphere 8x16", uvSphere({1, 2, 3}, 0.5, 8, 16)},
      {"sphere 32x64", uvSphere({0, 1, 0}, 1.0, 32, 64)}, {"grid", grid({-1, 0, 1}, {2, 0, 0}, {0, 0, -2}, 5, 3)},
      {"box", box({-1, 0, -1}, {1, 2, 1}, 3, false)},     {"room", box({-2, 0, -2}, {2, 2.5, 2}, 4, true, 4)},
      {"knot", torusKnot(2, 3, 1.0, 0.45, 0.22, 64, 8)}};
  for (const auto& [name, d] : shapes) {
    SCOPED_TRACE(name);
    ASSERT_EQ(d.normals.size(), d.positions.size());
    ASSERT_EQ(d.indices.size() % 3, 0u);
    std::vector<int> uses(d.positions.size(), 0);
    for (size_t t = 0; t < d.indices.size(); t += 3) {
      const uint32_t a = d.indices[t], b = d.indices[t + 1], c = d.indices[t + 2];
      ASSERT_LT(std::max({a, b, c}), d.positions.size());
      ++uses[a], ++uses[b], ++uses[c];
      const Vec3f &pa = d.positions[a], &pb = d.positions[b], &pc = d.positions[c];
      const double e1[3] = {pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]}, e2[3] = {pc[0] - pa[0], pc[1] - pa[1], pc[2] - pa[2]};
      const double f[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
      double dot = 0;
      for (uint32_t v : {a, b, c})
        for (int i = 0; i < 3; ++i) dot += f[i] * d.normals[v][i];
      EXPECT_GT(dot, 0.0) << "triangle " << t / 3;
    }
    for (size_t v = 0; v < uses.size(); ++v) EXPECT_GT(uses[v], 0) << "vertex " << v << " is on no triangle";
  }
  // The sphere's layout: segments + 1 vertices on each ring between the poles, segments at each pole.
  EXPECT_EQ(uvSphere({0, 0, 0}, 1.0, 32, 64).positions.size(), size_t(31 * 65 + 2 * 64));
  EXPECT_EQ(uvSphere({0, 0, 0}, 1.0, 32, 64).indices.size(), size_t(3 * 2 * 64 * 31));
}

TEST(Bake, VertexInsideAClosedBoxIsExactlyZero) {
  Scene scene;
  testutil::addInstance(scene, box({-3, -3, -3}, {3, 3, 3}, 2, /*inward=*/false));
  testutil::addInstance(scene, uvSphere({0.5, 0, 0}, 1.0, 8, 16));
  for (Projection p : {Projection::Optimal, Projection::Standard}) {
    BakeSettings s;
    s.bands = 4;
    s.samples = 512;
    s.projection = p;
    const BakeResult r = testutil::bakeScene(scene, s);
    const InstanceRange& inner = r.instances[1];
    for (size_t v = inner.firstVertex; v < inner.firstVertex + inner.vertexCount; ++v)
      for (int i = 0; i < 16; ++i) ASSERT_EQ(r.coefficients[v * 16 + i], 0.0f) << v << " " << i;
    // The outside of the box sees the sky (vertex 0 is a corner: a quarter of its hemisphere... none blocked).
    if (p == Projection::Standard) {
      EXPECT_NEAR(r.coefficients[0], std::sqrt(kPi) / 2, 0.01);
    }
  }
}

namespace {
// A tiny triangle at the origin facing +y: its vertex 0 is "a vertex on the ground" of the closed forms below.
GltfPrimitiveData groundVertex() {
  GltfPrimitiveData ground;
  ground.positions = {{0, 0, 0}, {0.01f, 0, 0}, {0, 0, 0.01f}};
  ground.normals = {{0, 1, 0}, {0, 1, 0}, {0, 1, 0}};
  ground.indices = {0, 2, 1};
  return ground;
}
}  // namespace

// A vertex on the ground (normal +y) at distance d from an infinitely wide wall of height H: the
// cosine-weighted visible fraction is 1/2 (1 + 1/sqrt(1 + k^2)), k = H/d (one minus the view factor of a
// differential area to a perpendicular semi-infinite strip). Tolerance: 4 sigma of a Bernoulli mean with
// N samples, plus the truncation of the "infinite" wall (width 2e4 d, under 1e-4).
TEST(Bake, GroundBesideTallWallMatchesClosedForm) {
  for (double k : {0.25, 1.0, 3.0}) {
    const double d = 1.0, h = k * d, w = 1e4;
    Scene scene;
    testutil::addInstance(scene, groundVertex());
    testutil::addInstance(scene, grid({-w, 0, -d}, {2 * w, 0, 0}, {0, h, 0}, 1, 1));
    BakeSettings s;
    s.bands = 3;
    s.samples = 16384;
    s.projection = Projection::Standard;
    const BakeResult r = testutil::bakeScene(scene, s);
    const double visible = r.coefficients[0] / (std::sqrt(kPi) / 2);
    const double expect = 0.5 * (1 + 1 / std::sqrt(1 + k * k));
    const double tol = 4 * std::sqrt(expect * (1 - expect) / s.samples) + 1e-4;
    std::printf("k = %.2f: visible fraction %.5f, closed form %.5f, tolerance %.5f\n", k, visible, expect, tol);
    EXPECT_NEAR(visible, expect, tol);
  }
}

// --max-distance D: a vertex on the ground under an infinite ceiling at height h sees, of its hemisphere, the
// directions whose way to the ceiling, h / cos(theta), is longer than D: cos(theta) < h / D, a cosine-weighted
// fraction (h / D)^2; with D <= h the whole ceiling is beyond reach (fraction 1). D = 0 (none) is the whole ceiling:
// 0. A limit beyond every surface (1e30) is the unlimited bake bit for bit; with bounces, a ceiling out of reach
// sends nothing back either.
TEST(Bake, MaxDistanceIgnoresSurfacesBeyondItClosedForm) {
  const double h = 1.0, w = 1e4;
  Scene scene;
  testutil::addInstance(scene, groundVertex());
  testutil::addInstance(scene, grid({-w, h, -w}, {2 * w, 0, 0}, {0, 0, 2 * w}, 1, 1));  // facing down
  BakeSettings s;
  s.bands = 1;
  s.samples = 16384;
  s.projection = Projection::Standard;
  const BakeResult unlimited = testutil::bakeScene(scene, s);
  EXPECT_LT(unlimited.coefficients[0], 1e-3);
  for (double d : {0.5, 1.0, 1.5, 3.0, 1e30}) {
    s.maxDistance = d;
    const BakeResult r = testutil::bakeScene(scene, s);
    const double visible = r.coefficients[0] / (std::sqrt(kPi) / 2);
    const double expect = d <= h ? 1.0 : (h / d) * (h / d);
    const double tol = 4 * std::sqrt(std::max(expect * (1 - expect), 1e-9) / s.samples) + 1e-4;
    std::printf("D = %g: visible fraction %.5f, closed form %.5f, tolerance %.5f\n", d, visible, expect, tol);
    if (d == 1e30)
      EXPECT_EQ(r.coefficients, unlimited.coefficients);
    else
      EXPECT_NEAR(visible, expect, tol) << d;
  }
  s.maxDistance = 0.5;
  s.bounces = 1;
  s.albedo.source = AlbedoSource::Constant;
  s.albedo.constant = 0.8;
  EXPECT_NEAR(testutil::bakeScene(scene, s).coefficients[0], std::sqrt(kPi) / 2, 1e-6);
}

namespace {
// A self-occluding primitive: a room open on +z with a crate inside.
GltfPrimitiveData roomWithCrate() {
  GltfPrimitiveData p = box({-2, 0, -2}, {2, 2.5, 2}, 4, true, 4);
  appendPrimitive(p, box({-0.5, 0, -0.5}, {0.5, 1, 0.5}, 2, false));
  return p;
}
}  // namespace

// A rigidly moved (or uniformly scaled, or mirrored) instance traces the moved rays of the unmoved one:
// in the mesh frame it gives the same coefficients, in the world frame those rotated by M(Q).
TEST(Bake, TransformedInstanceMeshAndWorldFrames) {
  const GltfPrimitiveData prim = roomWithCrate();
  Scene base;
  testutil::addInstance(base, prim);
  BakeSettings s;
  s.bands = 4;
  s.samples = 1024;
  const int nc = 16;
  const Mat4 moves[] = {
      Mat4::translation(3, -1, 2) * Mat4::rotation(0.2, 0.7, -0.3, 0.6),
      Mat4::rotation(-0.5, 0.1, 0.4, 0.75) * Mat4::scale(2.5, 2.5, 2.5),
      Mat4::scale(-1, 1, 1) * Mat4::rotation(0.3, 0.3, 0.1, 0.9),
  };
  for (Projection proj : {Projection::Optimal, Projection::Standard}) {
    s.projection = proj;
    s.frame = Frame::Mesh;
    const BakeResult ref = testutil::bakeScene(base, s);
    for (const Mat4& m : moves) {
      Scene moved;
      testutil::addInstance(moved, prim, m);
      s.frame = Frame::Mesh;
      const BakeResult inMesh = testutil::bakeScene(moved, s);
      s.frame = Frame::World;
      const BakeResult inWorld = testutil::bakeScene(moved, s);
      const FrameTransforms ft = frameTransforms(m);
      const ShRotation rot(s.bands, ft.rotation);
      double worstMesh = 0, worstWorld = 0, scale = 0;
      size_t differing = 0;
      for (size_t v = 0; v < ref.vertices; ++v) {
        double in[16], out[16];
        for (int i = 0; i < nc; ++i) in[i] = ref.coefficients[v * nc + i];
        rot.apply(in, out);
        bool differs = false;
        for (int i = 0; i < nc; ++i) {
          scale = std::max(scale, std::abs(in[i]));
          const double dm = std::abs(inMesh.coefficients[v * nc + i] - in[i]);
          worstMesh = std::max(worstMesh, dm);
          worstWorld = std::max(worstWorld, std::abs(inWorld.coefficients[v * nc + i] - out[i]));
          differs |= dm > 1e-5 * (1 + std::abs(in[i]));
        }
        differing += differs;
      }
      // Identical rays up to float rounding of the transformed geometry: almost all vertices agree to float
      // precision; a ray grazing an edge may flip at a few corner vertices (measured: 4 to 6 of 179, one
      // ray each), changing coefficients by (pi/N) |Y| (standard), times A^-1 (optimal).
      EXPECT_LT(differing, ref.vertices / 20) << toString(proj);
      EXPECT_LT(worstMesh, 0.05 * scale) << toString(proj);
      EXPECT_LT(worstWorld, 0.05 * scale) << toString(proj);
    }
  }
}

// Normals transform by the inverse transpose of the linear part (up to scale), and the frame's rotation is
// the orthogonal polar factor Q of W = Q S (S symmetric positive definite). Checked independently: the world
// normal of a plane is the cross product of its transformed tangents. Under a non-uniform scale with a
// rotation, transforming the normal by the linear part itself gives another direction.
TEST(Bake, FrameTransformsOfANonUniformScale) {
  const Mat4 m = Mat4::rotation(0.2, 0.5, -0.1, 0.84) * Mat4::scale(1, 3, 0.5) * Mat4::rotation(-0.3, 0.1, 0.4, 0.86);
  const FrameTransforms ft = frameTransforms(m);
  ASSERT_TRUE(ft.invertible);
  double a[3][3];
  m.linear(a);
  auto apply = [](const double t[3][3], const double v[3], double out[3]) {
    for (int i = 0; i < 3; ++i) out[i] = t[i][0] * v[0] + t[i][1] * v[1] + t[i][2] * v[2];
  };
  // Tangents of the plane with normal n = (t1 x t2).
  const double t1[3] = {0.6, 0.0, 0.8}, t2[3] = {0.0, 1.0, 0.0};
  const double n[3] = {t1[1] * t2[2] - t1[2] * t2[1], t1[2] * t2[0] - t1[0] * t2[2], t1[0] * t2[1] - t1[1] * t2[0]};
  double w1[3], w2[3], viaNormal[3], viaLinear[3];
  apply(a, t1, w1);
  apply(a, t2, w2);
  const double expected[3] = {w1[1] * w2[2] - w1[2] * w2[1], w1[2] * w2[0] - w1[0] * w2[2], w1[0] * w2[1] - w1[1] * w2[0]};
  apply(ft.normal, n, viaNormal);
  apply(a, n, viaLinear);
  auto cosine = [](const double x[3], const double y[3]) {
    return (x[0] * y[0] + x[1] * y[1] + x[2] * y[2]) /
           std::sqrt((x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) * (y[0] * y[0] + y[1] * y[1] + y[2] * y[2]));
  };
  EXPECT_NEAR(cosine(viaNormal, expected), 1.0, 1e-12);
  EXPECT_LT(cosine(viaLinear, expected), 0.99);  // the wrong rule is far off here
  // Q orthogonal, and Q^T W symmetric positive definite.
  double s[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double qq = 0.0;
      s[i][j] = 0.0;
      for (int k = 0; k < 3; ++k) {
        qq += ft.rotation[k][i] * ft.rotation[k][j];
        s[i][j] += ft.rotation[k][i] * a[k][j];
      }
      EXPECT_NEAR(qq, i == j ? 1.0 : 0.0, 1e-12);
    }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(s[i][j], s[j][i], 1e-12);
  EXPECT_GT(s[0][0], 0.0);
  EXPECT_GT(s[0][0] * s[1][1] - s[0][1] * s[1][0], 0.0);
  EXPECT_GT(s[0][0] * (s[1][1] * s[2][2] - s[1][2] * s[2][1]) - s[0][1] * (s[1][0] * s[2][2] - s[1][2] * s[2][0]) +
                s[0][2] * (s[1][0] * s[2][1] - s[1][1] * s[2][0]),
            0.0);
}

TEST(Bake, SharedMeshIsBakedPerInstance) {
  const GltfPrimitiveData prim = roomWithCrate();
  Scene scene;
  scene.primitives.push_back(testutil::toPrimitive(prim));
  scene.instances.push_back({0, 0, Mat4::identity()});
  scene.instances.push_back({1, 0, Mat4::translation(1.0, 0, 4.5)});  // in front of the first room's opening
  BakeSettings s;
  s.samples = 256;
  const BakeResult r = testutil::bakeScene(scene, s);
  ASSERT_EQ(r.instances.size(), 2u);
  EXPECT_EQ(r.instances[1].firstVertex, prim.positions.size());
  EXPECT_EQ(r.vertices, 2 * prim.positions.size());
  // The second room shadows the first room's inside: the two instances' transfers differ.
  double diff = 0;
  for (size_t i = 0; i < prim.positions.size() * 9; ++i)
    diff += std::abs(r.coefficients[i] - r.coefficients[prim.positions.size() * 9 + i]);
  EXPECT_GT(diff, 1.0);
}

TEST(Bake, BitIdenticalForAnyThreadCount) {
  Scene scene;
  testutil::addInstance(scene, roomWithCrate());
  testutil::addInstance(scene, torusKnot(2, 3, 1.0, 0.4, 0.2, 64, 8), Mat4::translation(0, 1.5, 0));
  BakeSettings s;
  s.bands = 5;
  s.samples = 300;  // not a power of two, not a multiple of the stream size
  s.threads = 1;
  const BakeResult one = testutil::bakeScene(scene, s);
  s.threads = 2;
  const BakeResult two = testutil::bakeScene(scene, s);
  s.threads = 0;
  const BakeResult all = testutil::bakeScene(scene, s);
  ASSERT_EQ(one.coefficients.size(), two.coefficients.size());
  EXPECT_EQ(0, std::memcmp(one.coefficients.data(), two.coefficients.data(), one.coefficients.size() * 4));
  EXPECT_EQ(0, std::memcmp(one.coefficients.data(), all.coefficients.data(), one.coefficients.size() * 4));
  // A different seed gives a different (but equally valid) result.
  s.seed = 1;
  const BakeResult other = testutil::bakeScene(scene, s);
  EXPECT_NE(0, std::memcmp(one.coefficients.data(), other.coefficients.data(), one.coefficients.size() * 4));
}

// The sorted trace order only reorders the tracing: the coefficients are bit-identical to the plain
// sample order, for a sample count that fills no stream evenly and one that does, and in the coherent mode.
TEST(Bake, SortedTraceOrderGivesBitIdenticalCoefficients) {
  Scene scene;
  testutil::addInstance(scene, roomWithCrate());
  testutil::addInstance(scene, torusKnot(2, 3, 1.0, 0.4, 0.2, 64, 8), Mat4::translation(0, 1.5, 0));
  for (int samples : {300, 1024})
    for (bool coherent : {false, true}) {
      BakeSettings s;
      s.bands = 4;
      s.samples = samples;
      s.coherent = coherent;
      s.sortRays = true;
      const BakeResult sorted = testutil::bakeScene(scene, s);
      s.sortRays = false;
      const BakeResult plain = testutil::bakeScene(scene, s);
      ASSERT_EQ(sorted.coefficients.size(), plain.coefficients.size());
      EXPECT_EQ(0, std::memcmp(sorted.coefficients.data(), plain.coefficients.data(), plain.coefficients.size() * 4))
          << samples << " samples, coherent " << coherent;
      // And the scene does occlude (the test would be empty on an unoccluded scene).
      std::string error;
      auto baker = Baker::create(scene, s, &error);
      ASSERT_TRUE(baker) << error;
      const uint64_t occludedPlain = baker->traceOnly(true), occludedSorted = baker->traceOnly(false);
      EXPECT_EQ(occludedPlain, occludedSorted);
      EXPECT_GT(occludedPlain, plain.rays / 10);
    }
}

// traceOrder is a permutation of the samples in which, for 4^k samples, every aligned run of 16 lies in one
// dyadic square of area 16 / N of the sample square (Morton order of a (0, m, 2)-net): neighbouring
// directions. Plain index order has no such property (the test of that below keeps this one honest).
TEST(Bake, TraceOrderGroupsNeighbouringSamples) {
  for (int count : {256, 1024, 4096}) {
    const HemisphereSamples hs(2, count, 7);
    const std::vector<double> uv = scrambledSobol2D(uint32_t(count), 7);
    ASSERT_EQ(hs.traceOrder.size(), size_t(count));
    std::vector<int> seen(count, 0);
    for (uint32_t k : hs.traceOrder) {
      ASSERT_LT(k, uint32_t(count));
      ++seen[k];
    }
    for (int c : seen) EXPECT_EQ(c, 1);
    const int side = int(std::lround(std::sqrt(count / 16.0)));  // squares of side 1/side hold 16 points
    auto cellsOfRuns = [&](const std::vector<uint32_t>& order) {
      int compact = 0;
      for (int run = 0; run < count / 16; ++run) {
        const uint32_t k0 = order[16 * size_t(run)];
        const int cx = int(uv[2 * k0] * side), cy = int(uv[2 * k0 + 1] * side);
        bool same = true;
        for (int j = 1; j < 16; ++j) {
          const uint32_t k = order[16 * size_t(run) + j];
          same = same && int(uv[2 * k] * side) == cx && int(uv[2 * k + 1] * side) == cy;
        }
        compact += same;
      }
      return compact;
    };
    EXPECT_EQ(cellsOfRuns(hs.traceOrder), count / 16) << count;
    std::vector<uint32_t> plain(count);
    for (int k = 0; k < count; ++k) plain[k] = uint32_t(k);
    EXPECT_EQ(cellsOfRuns(plain), 0) << count;
  }
}

// The optimal and standard bakes of the same rays are related by the Gram matrix of the hemisphere
// around the vertex normal, computed here by quadrature in the output frame (no rotation code):
// A_n c_optimal = b_standard.
TEST(Bake, OptimalAndStandardRelatedByTheGramMatrixAroundN) {
  Scene scene;
  testutil::addInstance(scene, roomWithCrate(), Mat4::rotation(0.1, 0.2, 0.3, 0.9));
  for (Frame frame : {Frame::Mesh, Frame::World}) {
    BakeSettings s;
    s.bands = 3;
    s.samples = 512;
    s.frame = frame;
    s.projection = Projection::Optimal;
    const BakeResult opt = testutil::bakeScene(scene, s);
    s.projection = Projection::Standard;
    const BakeResult std_ = testutil::bakeScene(scene, s);
    const FrameTransforms ft = frameTransforms(scene.instances[0].world);
    const Primitive& prim = scene.primitives[0];
    for (size_t v = 0; v < prim.positions.size(); v += 7) {
      std::array<double, 3> n{prim.normals[v][0], prim.normals[v][1], prim.normals[v][2]};
      if (frame == Frame::World) {
        std::array<double, 3> w{};
        for (int i = 0; i < 3; ++i) w[i] = ft.rotation[i][0] * n[0] + ft.rotation[i][1] * n[1] + ft.rotation[i][2] * n[2];
        n = w;
      }
      HemiQuad hq(n);
      double an[9][9] = {};
      double y[9];
      for (size_t k = 0; k < hq.w.size(); ++k) {
        shEvaluate(3, hq.w[k][0], hq.w[k][1], hq.w[k][2], y);
        for (int i = 0; i < 9; ++i)
          for (int j = 0; j < 9; ++j) an[i][j] += hq.weight[k] * y[i] * y[j];
      }
      for (int i = 0; i < 9; ++i) {
        double s2 = 0;
        for (int j = 0; j < 9; ++j) s2 += an[i][j] * opt.coefficients[v * 9 + j];
        EXPECT_NEAR(s2, std_.coefficients[v * 9 + i], 2e-5) << "vertex " << v << " i " << i;
      }
    }
  }
}

// The bake's coefficients against a direct computation from its own traced visibility (the observer): b_local
// summed over the visible samples of HemisphereSamples, A_z^-1 from HemisphereProjector, the rotation as the
// full ShRotation matrix. The bake folds A_z^-1 into its rows, sums the minority of the rays (adding the
// visible or subtracting the occluded ones) and rotates with shRotate; every band count from 1 to 8 (the
// register-held sums up to 5 bands and the general loop above), both projections, both frames, and a sample
// count that leaves a partial 64-sample word.
TEST(Bake, CoefficientsAreTheProjectionOfTheTracedVisibility) {
  Scene scene;
  testutil::addInstance(scene, roomWithCrate(), Mat4::rotation(0.1, 0.2, 0.3, 0.9));
  testutil::addInstance(scene, torusKnot(2, 3, 1.0, 0.4, 0.2, 48, 8), Mat4::translation(0, 1.5, 0));
  for (int bands = 1; bands <= kMaxBands; ++bands)
    for (Projection projection : {Projection::Optimal, Projection::Standard})
      for (Frame frame : {Frame::Mesh, Frame::World}) {
        BakeSettings s;
        s.bands = bands;
        s.samples = 300;
        s.projection = projection;
        s.frame = frame;
        s.threads = 1;       // the observer appends without a lock
        s.fit = Fit::Point;  // each vertex's own projection (the filled fit replaces buried ones: test_fit.cpp)
        struct Seen {
          size_t vertex;
          double frame[3][3];
          std::vector<uint8_t> occluded;
        };
        std::vector<Seen> seen;
        const VisibilityObserver observer = [&](size_t v, const double(*f)[3], const uint8_t* occ) {
          Seen x;
          x.vertex = v;
          std::memcpy(x.frame, f, sizeof x.frame);
          x.occluded.assign(occ, occ + s.samples);
          seen.push_back(std::move(x));
        };
        BakeResult r;
        std::string error;
        ASSERT_TRUE(bake(scene, s, &r, &error, nullptr, &observer)) << error;
        // Every vertex but the 10 in contact (bake.h, Contacts: the crate's bottom, 3 x 3, and the floor's vertex
        // under it), which trace nothing and are zero.
        ASSERT_EQ(seen.size(), r.vertices - 10);
        std::vector<uint8_t> observed(r.vertices, 0);
        for (const Seen& x : seen) observed[x.vertex] = 1;
        for (size_t v = 0; v < r.vertices; ++v) {
          if (observed[v]) continue;
          for (int i = 0; i < bands * bands; ++i) ASSERT_EQ(r.coefficients[v * size_t(bands * bands) + size_t(i)], 0.0f) << v;
        }
        const HemisphereSamples hs(bands, s.samples, s.seed, s.sampler);
        const HemisphereProjector projector(bands, 0.0);
        const int nc = bands * bands;
        size_t mostlyOccluded = 0, partly = 0;
        double worst = 0;
        for (const Seen& x : seen) {
          std::vector<double> b(nc, 0.0), c(nc), out(nc);
          size_t occluded = 0;
          for (int k = 0; k < s.samples; ++k) {
            occluded += x.occluded[k];
            if (!x.occluded[k])
              for (int i = 0; i < nc; ++i) b[i] += hs.table[size_t(k) * nc + i];
          }
          mostlyOccluded += occluded * 2 > size_t(s.samples);
          partly += occluded > 0 && occluded * 2 <= size_t(s.samples);
          if (projection == Projection::Optimal)
            projector.optimal(b.data(), c.data());
          else
            c = b;
          ShRotation(bands, x.frame).apply(c.data(), out.data());
          double scale = 1.0;
          for (double v : out) scale = std::max(scale, std::abs(v));
          for (int i = 0; i < nc; ++i) {
            const double d = std::abs(out[i] - r.coefficients[x.vertex * nc + i]) / scale;
            worst = std::max(worst, d);
            ASSERT_LT(d, 1e-6) << "bands " << bands << " " << toString(projection) << " " << toString(frame) << " vertex " << x.vertex
                               << " i " << i;
          }
        }
        // Both of the bake's sums are exercised.
        EXPECT_GT(mostlyOccluded, 10u);
        EXPECT_GT(partly, 10u);
      }
}

TEST(Bake, RejectsInvalidSettings) {
  Scene scene;
  testutil::addInstance(scene, lonelyTriangle({0, 0, 0}, {0, 0, 1}));
  BakeResult r;
  std::string error;
  BakeSettings s;
  s.bands = 9;
  EXPECT_FALSE(bake(scene, s, &r, &error));
  EXPECT_NE(error.find("bands"), std::string::npos);
  s = BakeSettings();
  s.samples = 0;
  EXPECT_FALSE(bake(scene, s, &r, &error));
  EXPECT_NE(error.find("samples"), std::string::npos);
}

// The coherent mode (groups of neighbouring vertices sharing a direction set) is an equally valid estimator:
// deterministic for any thread count, and within noise of the default incoherent bake.
TEST(Bake, CoherentModeIsDeterministicAndAgreesWithinNoise) {
  Scene scene;
  testutil::addInstance(scene, roomWithCrate());
  BakeSettings s;
  s.projection = Projection::Standard;
  s.samples = 2048;
  s.coherent = true;
  s.threads = 1;
  const BakeResult one = testutil::bakeScene(scene, s);
  s.threads = 2;
  const BakeResult two = testutil::bakeScene(scene, s);
  EXPECT_EQ(0, std::memcmp(one.coefficients.data(), two.coefficients.data(), one.coefficients.size() * 4));
  s.coherent = false;
  const BakeResult plain = testutil::bakeScene(scene, s);
  // Two bakes with the independent random sampler (different seeds) show the noise of plain Monte Carlo at
  // this ray count; the two Sobol bakes (coherent and not) must differ by several times less: the same
  // quantity estimated with a better sampler, and no bias from the grouping.
  auto rmsDiff = [](const BakeResult& a, const BakeResult& b, double* worst) {
    double sum = 0;
    *worst = 0;
    for (size_t i = 0; i < a.coefficients.size(); ++i) {
      const double d = a.coefficients[i] - b.coefficients[i];
      sum += d * d;
      *worst = std::max(*worst, std::abs(d));
    }
    return std::sqrt(sum / a.coefficients.size());
  };
  s.sampler = Sampler::Random;
  const BakeResult r1 = testutil::bakeScene(scene, s);
  s.seed = 99;
  const BakeResult r2 = testutil::bakeScene(scene, s);
  double worst = 0, worstRandom = 0;
  const double rms = rmsDiff(one, plain, &worst), rmsRandom = rmsDiff(r1, r2, &worstRandom);
  std::printf("coherent vs incoherent (sobol): RMS %.4g, worst %.4g; two random-sampler bakes: RMS %.4g, worst %.4g\n", rms, worst,
              rmsRandom, worstRandom);
  EXPECT_LT(rms, rmsRandom / 3);
  EXPECT_LT(worst, worstRandom);
  EXPECT_GT(rms, 0.0);  // different rays, so not bit-identical
}

// The independent random sampler (for comparisons) is unbiased too: an unoccluded vertex within 4 sigma.
TEST(Bake, RandomSamplerIsUnbiased) {
  Scene scene;
  testutil::addInstance(scene, lonelyTriangle({0, 0, 0}, {0, 0, 1}));
  BakeSettings s;
  s.projection = Projection::Standard;
  s.samples = 8192;
  s.sampler = Sampler::Random;
  const BakeResult r = testutil::bakeScene(scene, s);
  // t_0 = (pi/N) sum Y_0 = sqrt(pi)/2 exactly for any directions; t_2 (the z term) has sigma^2 =
  // (pi^2 E[Y_10^2] - z_1^2) / N with E[Y_10^2] = (3/4pi) E[z^2] = 3/(8 pi).
  EXPECT_NEAR(r.coefficients[0], std::sqrt(kPi) / 2, 1e-6);
  const double sigma = std::sqrt((kPi * kPi * 3 / (8 * kPi) - kPi / 3) / s.samples);
  EXPECT_NEAR(r.coefficients[2], std::sqrt(kPi / 3), 4 * sigma);
  EXPECT_NE(r.coefficients[2], float(std::sqrt(kPi / 3)));  // an estimate, not the closed form (a float)
}

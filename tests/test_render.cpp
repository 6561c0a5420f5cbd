// Preview renders and the projection error: closed forms, standard vs optimal bakes, frames, the CLI.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "prt/bake/bake.h"
#include "prt/math/hemisphere.h"
#include "prt/scene/image.h"
#include "prt/shade/light.h"
#include "prt/files/output.h"
#include "prt/testing/procedural.h"
#include "prt/bake/projection_error.h"
#include "prt/shade/render.h"
#include "prt/math/sampling.h"
#include "prt/math/sh.h"
#include "test_util.h"

using testutil::kPi;

namespace {

prt::Scene planeScene() {
  prt::Scene s;
  // u x v = z x x = +y: a 2 x 2 ground plane facing up.
  testutil::addInstance(s, prt::grid({0, 0, 0}, {0, 0, 2}, {2, 0, 0}, 4, 4));
  return s;
}

prt::Scene sphereOnPlane(const prt::Mat4& sphereWorld = prt::Mat4::translation(0, 1, 0)) {
  prt::Scene s;
  testutil::addInstance(s, prt::grid({-3, 0, -3}, {0, 0, 6}, {6, 0, 0}, 12, 12));
  testutil::addInstance(s, prt::uvSphere({0, 0, 0}, 1.0, 10, 20), sphereWorld);
  return s;
}

prt::ShLight constantLight(int bands, double r, double g, double b) {
  prt::Image img(32, 16, 3);
  for (size_t i = 0; i < img.pixels.size(); i += 3) {
    img.pixels[i] = float(r);
    img.pixels[i + 1] = float(g);
    img.pixels[i + 2] = float(b);
  }
  return prt::projectEquirect(img, bands);
}

prt::ShLight skyLight(int bands, double sunRadiance = 300.0) {
  prt::SkySettings sky;
  sky.width = 128;
  sky.height = 64;
  sky.sunRadiusDeg = 5;
  sky.sunRadiance = sunRadiance;
  return prt::projectEquirect(prt::makeSky(sky), bands);
}

prt::Image renderOf(const prt::Scene& scene, const prt::StoredBake& bake, const prt::ShLight* light, const prt::RenderSettings& rs,
                    const std::vector<float>* values = nullptr) {
  prt::Image img;
  std::string err;
  EXPECT_TRUE(prt::render(scene, bake, light, rs, values, &img, &err)) << err;
  return img;
}

double maxAbsDiff(const prt::Image& a, const prt::Image& b) {
  double d = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) d = std::max(d, double(std::abs(a.pixels[i] - b.pixels[i])));
  return d;
}
double meanAbsDiff(const prt::Image& a, const prt::Image& b) {
  double d = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) d += std::abs(a.pixels[i] - b.pixels[i]);
  return d / double(a.pixels.size());
}
double maxValue(const prt::Image& a) { return *std::max_element(a.pixels.begin(), a.pixels.end()); }

prt::RenderSettings small() {
  prt::RenderSettings rs;
  rs.width = 64;
  rs.height = 48;
  rs.supersampling = 1;
  return rs;
}

// small(), albedo 0.5, looking straight down at planeScene() from above its centre: every pixel sees it.
prt::RenderSettings lookingDownAtThePlane() {
  prt::RenderSettings rs = small();
  rs.albedo = 0.5;
  rs.lookAt = true;
  rs.eye = {1, 2, 1.001};
  rs.target = {1, 0, 1};
  return rs;
}

}  // namespace

// An unoccluded plane under a constant sky c with albedo a: L_out = a/pi * c * pi = a c exactly, for the
// standard bake and the optimal one (through l^T A_n c). The naive dot product l . c of the optimal bake is
// about zero: the optimal fit of max(0, cos) on H is c = sqrt(4 pi / 3) Y_1,0, whose c_0 is 0.
TEST(Render, UnoccludedPlaneUnderConstantSkyIsAlbedoTimesRadiance) {
  const prt::Scene scene = planeScene();
  const prt::ShLight light = constantLight(3, 0.5, 1.0, 2.0);
  prt::RenderSettings rs = lookingDownAtThePlane();
  prt::BakeSettings bs;
  bs.samples = 256;
  for (prt::Projection p : {prt::Projection::Standard, prt::Projection::Optimal}) {
    bs.projection = p;
    const prt::StoredBake bake = testutil::bakeStored(scene, bs);
    const prt::Image img = renderOf(scene, bake, &light, rs);
    const double c[3] = {0.5, 1.0, 2.0};
    for (size_t i = 0; i < img.pixels.size(); ++i) ASSERT_NEAR(img.pixels[i], 0.5 * c[i % 3], 2e-5) << prt::toString(p);
    rs.naiveDot = true;
    const prt::Image naive = renderOf(scene, bake, &light, rs);
    rs.naiveDot = false;
    if (p == prt::Projection::Standard) {
      EXPECT_EQ(maxAbsDiff(naive, img), 0.0);
    } else {
      for (size_t i = 0; i < naive.pixels.size(); ++i) ASSERT_NEAR(naive.pixels[i], 0.0, 0.02 * c[i % 3]);
    }
  }
}

// An RGB bake (bounces off a coloured surface) is lit channel by channel: channel c of the transfer with
// channel c of the light. The unoccluded plane's three channels are each the shadowed transfer; scaled by
// (1, 2, 3), the image is a c_k k per channel k.
TEST(Render, RgbTransferIsLitChannelByChannel) {
  prt::Scene scene = planeScene();
  prt::Material m;
  m.baseColorFactor = {0.9f, 0.1f, 0.1f, 1.0f};
  m.metallicFactor = 0.0f;
  scene.materials.push_back(m);
  scene.primitives[0].material = 0;
  prt::BakeSettings bs;
  bs.samples = 256;
  bs.projection = prt::Projection::Standard;
  bs.bounces = 1;
  prt::StoredBake bake = testutil::bakeStored(scene, bs);
  ASSERT_EQ(bake.result.channels, 3);
  for (size_t i = 0; i < bake.result.coefficients.size(); ++i) bake.result.coefficients[i] *= float(1 + (i / 9) % 3);
  const prt::ShLight light = constantLight(3, 0.5, 1.0, 2.0);
  const prt::Image img = renderOf(scene, bake, &light, lookingDownAtThePlane());
  const double c[3] = {0.5, 1.0, 2.0};
  for (size_t i = 0; i < img.pixels.size(); ++i) ASSERT_NEAR(img.pixels[i], 0.5 * c[i % 3] * double(1 + i % 3), 1e-4) << i;
}

// The lighting's orientation: an up-facing unoccluded plane of albedo a under radiance c from above the
// horizon only gives a c, and under the same from below 0, at 3 bands exactly (not only in the limit).
// Both functions are zonal about +Y: the sky's Legendre coefficients are A_l = c (1/2, +-3/4, 0) (+ above,
// - below), the clamped cosine's B_l = (1/4, 1/2, 5/16), and exit radiance is
// a/pi * sum_l 4 pi / (2l + 1) A_l B_l = a/pi * (pi c/2 +- pi c/2). The optimal projection reproduces the
// cosine on H exactly: the same values. A light turned upside down (the odd bands' signs) swaps the two.
// The plane's transfer is a 256-ray estimate: the tolerance (measured: 2.2e-5; upside down: 1.0).
TEST(Render, UpFacingPlaneUnderSkyAboveOrBelowTheHorizon) {
  const prt::Scene scene = planeScene();
  const prt::RenderSettings rs = lookingDownAtThePlane();
  prt::BakeSettings bs;
  bs.samples = 256;
  for (bool above : {true, false}) {
    prt::Image env(64, 32, 3);
    for (int j = above ? 0 : 16; j < (above ? 16 : 32); ++j)
      for (int i = 0; i < 64; ++i)
        for (int c = 0; c < 3; ++c) env.at(i, j)[c] = 2.0f;
    const prt::ShLight light = prt::projectEquirect(env, 3);
    for (prt::Projection p : {prt::Projection::Standard, prt::Projection::Optimal}) {
      bs.projection = p;
      const prt::Image img = renderOf(scene, testutil::bakeStored(scene, bs), &light, rs);
      double worst = 0.0;
      for (float v : img.pixels) worst = std::max(worst, std::abs(v - (above ? 0.5 * 2.0 : 0.0)));
      EXPECT_LT(worst, 1e-4) << prt::toString(p) << (above ? " above" : " below");
    }
  }
}

// The same scene baked with the standard and the optimal projection renders the same image, at 3 and 5
// bands, under a sky with a sun (all bands of the lighting matter); the naive dot product does not (shown
// under the sky without its sun: with a dominant small sun, l . c is close to evaluating the optimal
// reconstruction at the sun, which is itself a fair approximation).
TEST(Render, StandardAndOptimalBakesRenderTheSameImage) {
  const prt::Scene scene = sphereOnPlane();
  for (int bands : {3, 5}) {
    const prt::ShLight light = skyLight(bands);
    prt::BakeSettings bs;
    bs.bands = bands;
    bs.samples = 512;
    bs.projection = prt::Projection::Standard;
    const prt::Image standard = renderOf(scene, testutil::bakeStored(scene, bs), &light, small());
    bs.seed = 7;
    const prt::Image otherSeed = renderOf(scene, testutil::bakeStored(scene, bs), &light, small());
    bs.projection = prt::Projection::Optimal;
    const prt::Image optimalOtherSeed = renderOf(scene, testutil::bakeStored(scene, bs), &light, small());
    bs.seed = 0;
    const prt::StoredBake optBake = testutil::bakeStored(scene, bs);
    const prt::Image optimal = renderOf(scene, optBake, &light, small());
    prt::RenderSettings naiveRs = small();
    naiveRs.naiveDot = true;
    const prt::ShLight gradient = skyLight(bands, 0.0);
    const prt::Image naive = renderOf(scene, optBake, &gradient, naiveRs);
    const prt::Image gradientStandard = renderOf(scene, optBake, &gradient, small());
    const double top = maxValue(standard);
    const double sameSeed = maxAbsDiff(standard, optimal) / top;
    const double noise = meanAbsDiff(standard, otherSeed) / top;
    const double optNoise = meanAbsDiff(standard, optimalOtherSeed) / top;
    const double wrong = meanAbsDiff(gradientStandard, naive) / maxValue(gradientStandard);
    std::printf(
        "bands %d: max |std - opt| (same seed) = %.2g, mean |std - std'| (seeds 0, 7) = %.2g, "
        "mean |std - opt'| = %.2g, mean |std - naive| = %.2g (relative to the brightest pixel)\n",
        bands, sameSeed, noise, optNoise, wrong);
    EXPECT_LT(sameSeed, bands == 3 ? 1e-5 : 1e-3);  // same samples: equal up to float32 storage of c
    EXPECT_LT(optNoise, 2.0 * noise + 1e-4);        // other samples: within the sampling noise
    EXPECT_GT(wrong, 0.02);                         // the plain dot product is visibly wrong
    EXPECT_GT(wrong, 50.0 * noise);
  }
}

// A rotated, non-uniformly scaled sphere: mesh-frame and world-frame bakes render the same image (the
// lighting is rotated into each instance's mesh frame), for both projections.
TEST(Render, MeshAndWorldFrameBakesRenderTheSameImage) {
  const prt::Mat4 world =
      prt::Mat4::translation(0.3, 1.2, -0.2) * prt::Mat4::rotation(0.3, 0.5, -0.2, 0.787401574) * prt::Mat4::scale(1.0, 1.3, 0.8);
  prt::Scene scene = sphereOnPlane(world);
  const prt::ShLight light = skyLight(4);
  for (prt::Projection p : {prt::Projection::Standard, prt::Projection::Optimal}) {
    prt::BakeSettings bs;
    bs.bands = 4;
    bs.samples = 256;
    bs.projection = p;
    bs.frame = prt::Frame::Mesh;
    const prt::StoredBake mesh = testutil::bakeStored(scene, bs);
    bs.frame = prt::Frame::World;
    const prt::StoredBake worldBake = testutil::bakeStored(scene, bs);
    const prt::Image a = renderOf(scene, mesh, &light, small()), b = renderOf(scene, worldBake, &light, small());
    EXPECT_LT(maxAbsDiff(a, b) / maxValue(a), 2e-4) << prt::toString(p);
    // Sanity: the mesh-frame coefficients of the sphere do differ from the world-frame ones.
    double d = 0;
    for (size_t i = mesh.result.instances[1].firstVertex * 16; i < mesh.result.coefficients.size(); ++i)
      d = std::max(d, double(std::abs(mesh.result.coefficients[i] - worldBake.result.coefficients[i])));
    EXPECT_GT(d, 0.1);
  }
}

// AO view: t_0 / (sqrt(pi)/2): 1 on the open plane far from the sphere, dark at the contact point.
TEST(Render, AoView) {
  const prt::Scene scene = sphereOnPlane();
  prt::BakeSettings bs;
  bs.samples = 256;
  prt::RenderSettings rs = small();
  rs.show = prt::RenderShow::Ao;
  rs.lookAt = true;
  rs.eye = {2.5, 0.4, 2.5};  // low, looking at the contact point past the sphere's side
  rs.target = {0, 0, 0};
  for (prt::Projection p : {prt::Projection::Standard, prt::Projection::Optimal}) {
    bs.projection = p;
    const prt::StoredBake bake = testutil::bakeStored(scene, bs);
    // The plane corner (vertex 0) is 4.2 radii from the sphere, which hides about 1.2% of its
    // cosine-weighted sky; a plane alone sees all of it.
    const std::vector<double> t = prt::renderTransfer(scene, bake, false);
    EXPECT_NEAR(t[0] / (std::sqrt(kPi) / 2), 0.988, 0.004) << prt::toString(p);
    const prt::Scene plane = planeScene();
    const std::vector<double> tp = prt::renderTransfer(plane, testutil::bakeStored(plane, bs), false);
    for (size_t v = 0; v < tp.size(); v += 9) EXPECT_NEAR(tp[v] / (std::sqrt(kPi) / 2), 1.0, 1e-6);
    const prt::Image img = renderOf(scene, bake, nullptr, rs);
    EXPECT_LE(maxValue(img), 1.0f);
    EXPECT_GT(maxValue(img), 0.95f);
    EXPECT_LT(*std::min_element(img.pixels.begin(), img.pixels.end()), 0.5f);
  }
}

// The projection error of an unoccluded vertex: optimal ~ 0, standard = the closed form of the band-limited
// clamped cosine's error on H, computed here by exact quadrature. A box vertex (T = 0) has zero error.
TEST(ProjectionError, UnoccludedVertexMatchesClosedForm) {
  const prt::Scene scene = planeScene();
  for (int bands : {2, 3, 4}) {
    prt::BakeSettings bs;
    bs.bands = bands;
    bs.samples = 4096;
    prt::ProjectionErrorResult r;
    std::string err;
    ASSERT_TRUE(prt::computeProjectionError(scene, bs, 1e-3, &r, &err)) << err;
    const prt::SphereQuadrature q(prt::kMaxBands, 2 * prt::kMaxBands, 0.0, 1.0);
    double e2 = 0, t2 = 0;
    for (int k = 0; k < q.size(); ++k) {
      double y[prt::kMaxCoefficients];
      prt::shEvaluate(bands, q.x[k], q.y[k], q.z[k], y);
      double rec = 0;
      for (int l = 0; l < bands; ++l) rec += prt::clampedCosineZonal(l) * y[prt::shIndex(l, 0)];
      e2 += q.w[k] * (q.z[k] - rec) * (q.z[k] - rec);
      t2 += q.w[k] * q.z[k] * q.z[k];
    }
    const double expect = std::sqrt(e2 / t2);
    std::printf("bands %d: closed-form standard error %.4f, measured %.4f; optimal %.2g\n", bands, expect, r.overall.standard,
                r.overall.optimal);
    EXPECT_NEAR(r.overall.standard, expect, 0.1 * expect);
    EXPECT_GT(r.overall.standard, 0.01);
    EXPECT_LT(r.overall.optimal, 0.1 * expect);
    for (float v : r.optimal) EXPECT_LT(v, 0.1 * expect);
  }
}

// Over a real occluded scene: optimal < regularised < standard in hemisphere error, and the regularised
// coefficients are smaller than the optimal ones; errors fall with bands for the optimal projection.
TEST(ProjectionError, OrderingOfProjectionsOnSphereOnPlane) {
  const prt::Scene scene = sphereOnPlane();
  double lastOptimal = 1e9;
  for (int bands : {2, 4, 6}) {
    prt::BakeSettings bs;
    bs.bands = bands;
    bs.samples = 512;
    prt::ProjectionErrorResult r;
    std::string err;
    ASSERT_TRUE(prt::computeProjectionError(scene, bs, 1e-2, &r, &err)) << err;
    const prt::ErrorSummary& e = r.overall;
    ASSERT_EQ(r.instances.size(), 2u);
    EXPECT_EQ(e.vertices, scene.vertexCount());
    EXPECT_LT(e.optimal, e.regularized);
    EXPECT_LT(e.regularized, e.standard);
    EXPECT_LT(e.normRegularized, e.normOptimal);
    EXPECT_GT(e.normOptimal, e.normStandard);
    EXPECT_LT(e.optimal, lastOptimal);
    lastOptimal = e.optimal;
    // The re-run bake equals an ordinary bake bit for bit.
    prt::BakeResult plain;
    ASSERT_TRUE(prt::bake(scene, bs, &plain, &err));
    EXPECT_EQ(plain.coefficients, r.bake.coefficients);
  }
}

// The regularised bake satisfies (A_n + lambda I) c = b, b the standard bake of the same samples.
TEST(ProjectionError, RegularisedBakeSolvesTheShiftedNormalEquations) {
  const prt::Scene scene = sphereOnPlane();
  prt::BakeSettings bs;
  bs.bands = 4;
  bs.samples = 256;
  bs.projection = prt::Projection::Standard;
  const prt::StoredBake standard = testutil::bakeStored(scene, bs);
  bs.projection = prt::Projection::Optimal;
  bs.regularization = 0.05;
  const prt::StoredBake reg = testutil::bakeStored(scene, bs);
  const std::vector<double> an = prt::renderTransfer(scene, reg, false);  // A_n c
  double worst = 0, bmax = 0;
  for (size_t i = 0; i < an.size(); ++i) {
    worst = std::max(worst, std::abs(an[i] + 0.05 * reg.result.coefficients[i] - standard.result.coefficients[i]));
    bmax = std::max(bmax, double(std::abs(standard.result.coefficients[i])));
  }
  EXPECT_LT(worst, 1e-5 * bmax);
  bs.regularization = -1;
  EXPECT_NE(prt::settingsProblem(bs), "");
}

// The error view colours by the given per-vertex value and needs one per vertex.
TEST(Render, ErrorViewAndBadInput) {
  const prt::Scene scene = sphereOnPlane();
  prt::BakeSettings bs;
  bs.samples = 64;
  const prt::StoredBake bake = testutil::bakeStored(scene, bs);
  prt::RenderSettings rs = small();
  rs.show = prt::RenderShow::Error;
  std::vector<float> zero(bake.result.vertices, 0.0f), one(bake.result.vertices, 1.0f);
  const prt::Image a = renderOf(scene, bake, nullptr, rs, &zero), b = renderOf(scene, bake, nullptr, rs, &one);
  EXPECT_GT(maxAbsDiff(a, b), 0.5);
  prt::Image img;
  std::string err;
  std::vector<float> wrong(3, 0.0f);
  EXPECT_FALSE(prt::render(scene, bake, nullptr, rs, &wrong, &img, &err));
  rs.show = prt::RenderShow::Shaded;
  EXPECT_FALSE(prt::render(scene, bake, nullptr, rs, nullptr, &img, &err));
  EXPECT_NE(err.find("light"), std::string::npos);
  const prt::Scene other = planeScene();
  EXPECT_NE(prt::bakeSceneProblem(bake, other), "");
}

// A camera beyond what Embree traces (+-1e18) is refused, given or framed automatically: before, an eye at
// 1.9e18 tripped an Embree assertion (abort), and --look-at 1e300 said "eye and target coincide".
TEST(Render, CamerasBeyondTheTraceableRangeAreRefused) {
  const prt::Scene scene = planeScene();
  prt::BakeSettings bs;
  bs.samples = 4;
  const prt::StoredBake bake = testutil::bakeStored(scene, bs);
  prt::RenderSettings rs = small();
  rs.show = prt::RenderShow::Ao;
  rs.lookAt = true;
  rs.target = {0, 0, 0};
  prt::Image img;
  std::string err;
  rs.eye = {1.9e18, 0, 0};
  EXPECT_FALSE(prt::render(scene, bake, nullptr, rs, nullptr, &img, &err));
  EXPECT_EQ(err, "the camera's eye (1.9e+18, 0, 0) is beyond the +-1e18 that can be traced");
  rs.eye = {1e300, 1e300, 1e300};
  EXPECT_FALSE(prt::render(scene, bake, nullptr, rs, nullptr, &img, &err));
  EXPECT_NE(err.find("eye (1e+300, 1e+300, 1e+300) is beyond"), std::string::npos) << err;
  rs.eye = {0, 0, 5e17};
  EXPECT_TRUE(prt::render(scene, bake, nullptr, rs, nullptr, &img, &err)) << err;  // within the range: renders
  // A plane of 2e17 x 2e17 out at x in [8e17, 1e18] (bakeable): the automatic camera would stand beyond 1e18.
  prt::Scene far;
  testutil::addInstance(far, prt::grid({0, 0, 0}, {0, 0, 2}, {2, 0, 0}, 4, 4),
                        prt::Mat4::translation(8e17, 0, 0) * prt::Mat4::scale(1e17, 1e17, 1e17));
  const prt::StoredBake farBake = testutil::bakeStored(far, bs);
  rs.lookAt = false;
  EXPECT_FALSE(prt::render(far, farBake, nullptr, rs, nullptr, &img, &err));
  EXPECT_NE(err.find("is beyond the +-1e18 that can be traced (the scene is too large to frame automatically: give --look-at)"),
            std::string::npos)
      << err;
}

namespace {
using testutil::commandLine;
using testutil::concat;
using testutil::kAssets;
using testutil::kExe;
using testutil::run;
}  // namespace

TEST(RenderCli, SkyLightBakeRenderErrorEndToEnd) {
  testutil::TempDir dir;
  const std::string scene = kAssets + "/sphere_on_plane.glb";
  auto r = run({kExe, "sky", "-o", dir.file("sky.exr"), "--width", "128", "--height", "64"});
  ASSERT_EQ(r.status, 0) << r.output;
  r = run({kExe, "light", dir.file("sky.exr"), "-o", dir.file("light.json"), "--bands", "3"});
  ASSERT_EQ(r.status, 0) << r.output;
  r = run({kExe, "bake", scene, "-o", dir.file("b.json"), "--samples", "64", "-q"});
  ASSERT_EQ(r.status, 0) << r.output;
  const std::vector<std::string> render = {kExe, "render", dir.file("b.json"), "--scene", scene, "--width", "64", "--height", "48"};
  // Each view is a picture (not one flat colour: a black or blank image failed nothing before), and the four
  // are four different pictures.
  std::vector<prt::Image> views;
  for (const std::vector<std::string>& options : std::vector<std::vector<std::string>>{{"--light", dir.file("light.json")},
                                                                                       {"--light", dir.file("light.json"), "--naive-dot"},
                                                                                       {"--show", "ao"},
                                                                                       {"--show", "error"}}) {
    const std::string extra = commandLine(options);
    r = run(concat(render, concat(options, {"-o", dir.file("p.png")})));
    ASSERT_EQ(r.status, 0) << extra << "\n" << r.output;
    prt::Image img;
    std::string err;
    ASSERT_TRUE(prt::readImage(dir.file("p.png"), &img, &err)) << err;
    EXPECT_EQ(img.width, 64);
    EXPECT_EQ(img.height, 48);
    const auto [lo, hi] = std::minmax_element(img.pixels.begin(), img.pixels.end());
    EXPECT_GT(*hi - *lo, 0.3f) << extra;
    views.push_back(img);
  }
  for (size_t a = 0; a < views.size(); ++a)
    for (size_t b = a + 1; b < views.size(); ++b) EXPECT_GT(meanAbsDiff(views[a], views[b]), 0.01) << a << " vs " << b;
  r = run(concat(render, {"--light", dir.file("light.json"), "-o", dir.file("p.exr"), "--look-at", "4", "3", "4", "0", "0.5", "0"}));
  ASSERT_EQ(r.status, 0) << r.output;
  r = run({kExe, "error", dir.file("b.json"), "--scene", scene});
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("overall"), std::string::npos);
  EXPECT_NE(r.output.find("max |difference| = 0"), std::string::npos) << r.output;

  // --regularization is recorded in the manifest and read back.
  r = run({kExe, "bake", scene, "-o", dir.file("reg.json"), "--samples", "16", "--regularization", "0.01", "-q"});
  ASSERT_EQ(r.status, 0) << r.output;
  prt::StoredBake reg;
  std::string err;
  ASSERT_TRUE(prt::readBake(dir.file("reg.json"), &reg, &err)) << err;
  EXPECT_EQ(reg.settings.regularization, 0.01);
  r = run({kExe, "bake", scene, "-o", dir.file("reg2.json"), "--regularization", "-1", "-q"});
  EXPECT_EQ(r.status, 2) << r.output;  // the command line, on an input that exists
  EXPECT_NE(r.output.find("prtbake: error: --regularization: not a finite decimal number >= 0: -1"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("reg2.json")));
  // error on a regularised bake says so, and its regularised column uses the bake's lambda (it said "optimal
  // projection stored" and used 0.001) unless --lambda says otherwise; the re-trace matches either way.
  r = run({kExe, "error", dir.file("reg.json"), "--scene", scene});
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("(optimal projection regularised with lambda = 0.01 stored)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("regularized: lambda = 0.01; stored coefficients vs re-trace: max |difference| = 0"), std::string::npos)
      << r.output;
  r = run({kExe, "error", dir.file("reg.json"), "--scene", scene, "--lambda", "0.5"});
  EXPECT_NE(r.output.find("regularized: lambda = 0.5;"), std::string::npos) << r.output;
  r = run({kExe, "error", dir.file("b.json"), "--scene", scene});
  EXPECT_NE(r.output.find("(optimal projection stored)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("regularized: lambda = 0.001;"), std::string::npos) << r.output;

  // Bad input: the wrong scene, no light, a missing environment, a bad light file.
  r = run({kExe, "render", dir.file("b.json"), "--scene", kAssets + "/box_room.glb", "--light", dir.file("light.json"), "-o",
           dir.file("q.png")});
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("prtbake: error: " + dir.file("b.json") + ": "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("does not match"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("box_room.glb"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("q.png")));
  r = run(concat(render, {"-o", dir.file("q.png")}));
  EXPECT_EQ(r.status, 2) << r.output;  // the command line
  EXPECT_NE(r.output.find("prtbake: error: shaded rendering needs --light"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("q.png")));
  r = run({kExe, "light", dir.file("none.hdr"), "-o", dir.file("l2.json")});
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("prtbake: error: " + dir.file("none.hdr") + ": "), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("l2.json")));
  testutil::writeAll(dir.file("bad.json"), "{\"format\": \"prtbake-light\"}");
  r = run(concat(render, {"--light", dir.file("bad.json"), "-o", dir.file("q.png")}));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("prtbake: error: " + dir.file("bad.json") + ": "), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("q.png")));
}

// A bake of a non-default glTF scene: render and error load the scene the manifest names, so the bake
// matches (loading the default scene instead would be refused as a mismatch).
TEST(RenderCli, UsesTheBakedGltfScene) {
  testutil::TempDir dir;
  // Two scenes of different node sets: scene 0 and scene 1 (written here, so the test owns its input).
  prt::GltfDocument doc;
  doc.meshes.push_back({prt::uvSphere({0, 1, 0}, 1.0, 6, 12)});
  doc.meshes.push_back({prt::grid({-2, 0, 2}, {4, 0, 0}, {0, 0, -4}, 4, 4)});
  doc.nodes.push_back({"sphere", 0, {}, {}, {}, {}, {}});
  doc.nodes.push_back({"ground", 1, {}, {}, {}, {}, {}});
  doc.scenes = {{0}, {0, 1}};
  const std::string scene = dir.file("two_scenes.glb");
  std::string err;
  ASSERT_TRUE(prt::writeGltfFile(doc, scene, &err)) << err;
  auto r = run({kExe, "bake", scene, "-o", dir.file("b.json"), "--samples", "32", "--scene", "1", "-q"});
  ASSERT_EQ(r.status, 0) << r.output;
  prt::StoredBake files;
  ASSERT_TRUE(prt::readBake(dir.file("b.json"), &files, &err)) << err;
  EXPECT_EQ(files.settings.scene, 1);
  EXPECT_EQ(files.result.instances.size(), 2u);
  r = run(
      {kExe, "render", dir.file("b.json"), "--scene", scene, "--width", "32", "--height", "24", "--show", "ao", "-o", dir.file("p.png")});
  EXPECT_EQ(r.status, 0) << r.output;
  r = run({kExe, "error", dir.file("b.json"), "--scene", scene});
  EXPECT_EQ(r.status, 0) << r.output;
}

// A shard holds only its own vertices: render indexed past its buffer (heap corruption) and error compared
// the wrong vertices. Both refuse it, naming the shard; a one-shard bake (--shard 0/1) is the whole bake.
TEST(RenderCli, RefusesAPartialShard) {
  testutil::TempDir dir;
  const std::string scene = kAssets + "/box_room.glb";
  const std::vector<std::string> base = {kExe, "bake", scene, "--samples", "4", "-q"};
  ASSERT_EQ(run(concat(base, {"-o", dir.file("s1.json"), "--shard", "1/2"})).status, 0);
  ASSERT_EQ(run(concat(base, {"-o", dir.file("one.json"), "--shard", "0/1"})).status, 0);
  for (const std::vector<std::string>& cmd : std::vector<std::vector<std::string>>{
           {"render", dir.file("s1.json"), "--scene", scene, "--width", "8", "--height", "8", "--show", "ao", "-o", dir.file("p.png")},
           {"error", dir.file("s1.json"), "--scene", scene}}) {
    const auto r = run(concat({kExe}, cmd));
    EXPECT_EQ(r.status, 1) << commandLine(cmd) << "\n" << r.output;
    EXPECT_NE(r.output.find("prtbake: error: " + dir.file("s1.json") + ": "), std::string::npos) << commandLine(cmd) << "\n" << r.output;
    EXPECT_NE(r.output.find("holds only part of the bake: merge the shards first"), std::string::npos) << commandLine(cmd) << "\n"
                                                                                                       << r.output;
  }
  EXPECT_FALSE(std::filesystem::exists(dir.file("p.png")));
  const auto r = run(
      {kExe, "render", dir.file("one.json"), "--scene", scene, "--width", "8", "--height", "8", "--show", "ao", "-o", dir.file("p.png")});
  EXPECT_EQ(r.status, 0) << r.output;
}

// render and light may not write over what they read: the scene's own texture, the environment image.
TEST(RenderCli, NeverOverwritesItsInputs) {
  testutil::TempDir dir;
  const std::string scene = kAssets + "/box_room.glb";
  ASSERT_EQ(run({kExe, "bake", scene, "-o", dir.file("b.json"), "--samples", "4", "-q"}).status, 0);
  ASSERT_EQ(run({kExe, "sky", "-o", dir.file("env.exr"), "--width", "16", "--height", "8"}).status, 0);
  const std::string env = testutil::readAll(dir.file("env.exr")), manifest = testutil::readAll(dir.file("b.json"));
  auto r = run({kExe, "light", dir.file("env.exr"), "-o", dir.file("env.exr")});
  EXPECT_EQ(r.status, 2) << r.output;  // the command line names it as input and as output
  EXPECT_NE(r.output.find("prtbake: error: " + dir.file("env.exr") + ": is one of the files this command reads"), std::string::npos)
      << r.output;
  EXPECT_EQ(testutil::readAll(dir.file("env.exr")), env);
  r = run(
      {kExe, "render", dir.file("b.json"), "--scene", scene, "--show", "ao", "--width", "8", "--height", "8", "-o", dir.file("b.json")});
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("prtbake: error: " + dir.file("b.json") + ": is one of the files this command reads"), std::string::npos)
      << r.output;
  EXPECT_EQ(testutil::readAll(dir.file("b.json")), manifest);
}

// The exact irradiance E = integral_H L(w) (n . w) dw at n = +y of an SH light of up to 8 bands, by a product
// Gauss-Legendre (in n . w) x uniform-angle quadrature of the hemisphere, exact for this polynomial.
static void exactIrradianceUp(const prt::ShLight& light, double exact[3]) {
  for (int c = 0; c < 3; ++c) exact[c] = 0;
  {
    const int nz = 16, nphi = 32;
    double y[prt::kMaxCoefficients];
    for (int a = 0; a < nz; ++a) {
      // Gauss-Legendre on [0, 1] for mu = n . w.
      double x = std::cos(kPi * (a + 0.75) / (nz + 0.5)), dp = 0;
      for (int it = 0; it < 100; ++it) {
        double p0 = 1, p1 = x;
        for (int k = 2; k <= nz; ++k) {
          const double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        dp = nz * (x * p1 - p0) / (x * x - 1);
        const double dx = p1 / dp;
        x -= dx;
        if (std::abs(dx) < 1e-15) break;
      }
      const double mu = 0.5 * (x + 1), wmu = 1.0 / ((1 - x * x) * dp * dp);  // weight on [0, 1]: (2 / ...) / 2
      const double st = std::sqrt(1 - mu * mu);
      for (int b = 0; b < nphi; ++b) {
        const double phi = 2 * kPi * (b + 0.5) / nphi;
        // n = +y: w = (st cos phi, mu, st sin phi).
        prt::shEvaluate(8, st * std::cos(phi), mu, st * std::sin(phi), y);
        for (int c = 0; c < 3; ++c) {
          double radiance = 0;
          for (size_t i = 0; i < light.rgb.size(); ++i) radiance += light.rgb[i][size_t(c)] * y[i];
          exact[c] += wmu * (2 * kPi / nphi) * radiance * mu;
        }
      }
    }
  }
}

// Full-band shading (engine_transfer.h): an unoccluded up-facing plane at 3 bands under an 8-band sun and sky.
// The exact irradiance E = integral_H L(w) (n . w) dw of the 8-band light is computed here independently, by a
// product Gauss-Legendre x uniform-angle quadrature of the hemisphere about n (exact for this polynomial).
// The standard coefficients can only use 3 bands of the light; the optimal fit c.Y = max(0, n.w) on H,
// shaded with all 8 (l . A_n^(8 x 3) c), gives E almost exactly.
TEST(Render, FullBandShadingOfAnOptimalBakeGivesTheExactIrradiance) {
  const prt::Scene scene = planeScene();
  const prt::ShLight light = skyLight(8);
  double exact[3];
  exactIrradianceUp(light, exact);
  prt::BakeSettings bs;
  bs.samples = 1024;
  double worst[3] = {0, 0, 0};  // standard (3 bands), optimal truncated to 3 bands, optimal full band
  for (int k = 0; k < 3; ++k) {
    bs.projection = k == 0 ? prt::Projection::Standard : prt::Projection::Optimal;
    const prt::StoredBake bake = testutil::bakeStored(scene, bs);
    const int bands = k == 2 ? 8 : 3;
    EXPECT_EQ(prt::shadingBands(bake, &light, prt::RenderShow::Shaded, false), bs.projection == prt::Projection::Optimal ? 8 : 3);
    const std::vector<double> b = prt::renderTransfer(scene, bake, false, bands);
    const int n = bands * bands;
    for (size_t v = 0; v < bake.result.vertices; ++v)
      for (int c = 0; c < 3; ++c) {
        double e = 0;
        for (int i = 0; i < n; ++i) e += light.rgb[size_t(i)][size_t(c)] * b[v * size_t(n) + size_t(i)];
        worst[k] = std::max(worst[k], std::abs(e / exact[c] - 1));
      }
  }
  std::printf("irradiance error of an unoccluded plane: standard 3 bands %.4f, optimal at 3 bands %.4f, optimal full band %.5f\n", worst[0],
              worst[1], worst[2]);
  EXPECT_GT(worst[0], 0.02);              // what truncation to the bake's 3 bands costs
  EXPECT_NEAR(worst[1], worst[0], 0.01);  // the same at the bake's own bands
  EXPECT_LT(worst[2], 0.005);             // full band: essentially exact
  EXPECT_LT(worst[2] * 10, worst[0]);
}

// `prtbake shade`: the irradiance of every vertex, written as LIT.json and LIT.bin ([vertex][rgb] float32), is
// the exact irradiance for an unoccluded plane shaded full band (optimal bake); bad input writes nothing.
TEST(RenderCli, ShadeWritesEachVertexsIrradiance) {
  testutil::TempDir dir;
  prt::GltfDocument doc;
  doc.meshes = {{prt::grid({0, 0, 0}, {0, 0, 2}, {2, 0, 0}, 4, 4)}};
  doc.nodes = {{"plane", 0, {}, {}, {}, {}, {}}};
  doc.scenes = {{0}};
  const std::string in = dir.file("plane.glb"), bake = dir.file("plane.json"), sky = dir.file("sky.exr"), light = dir.file("light.json");
  std::string error;
  ASSERT_TRUE(prt::writeGltfFile(doc, in, &error)) << error;
  ASSERT_EQ(run({kExe, "bake", in, "-o", bake, "-q"}).status, 0);
  ASSERT_EQ(run({kExe, "sky", "-o", sky, "--width", "128", "--height", "64", "--sun-radius", "5"}).status, 0);
  ASSERT_EQ(run({kExe, "light", sky, "-o", light, "--bands", "8"}).status, 0);
  const std::string lit = dir.file("lit.json");
  const std::vector<std::string> shade = {kExe, "shade", bake, "--scene", in};
  const auto r = run(concat(shade, {"--light", light, "-o", lit}));
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(testutil::readAll(lit));
  EXPECT_EQ(j["format"], "prtbake-shading");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["shadingBands"], 8);
  EXPECT_EQ(j["bake"]["projection"], "optimal");
  const std::string bin = testutil::readAll(dir.file("lit.bin"));
  const size_t vertices = j["vertices"].get<size_t>();
  ASSERT_EQ(bin.size(), vertices * 3 * sizeof(float));
  prt::ShLight l;
  ASSERT_TRUE(prt::readLight(light, &l, &error)) << error;
  double exact[3];
  exactIrradianceUp(l, exact);
  for (size_t v = 0; v < vertices; ++v)
    for (int c = 0; c < 3; ++c) {
      float e;
      std::memcpy(&e, bin.data() + (v * 3 + size_t(c)) * sizeof(float), sizeof(float));
      ASSERT_NEAR(e / exact[c], 1.0, 0.005) << "vertex " << v << " channel " << c;
    }
  // Bad input: a missing light (1), an output over the bake (2); nothing written, the previous output kept.
  const std::string before = testutil::readAll(lit);
  auto bad = run(concat(shade, {"--light", dir.file("none.json"), "-o", lit}));
  EXPECT_EQ(bad.status, 1) << bad.output;
  EXPECT_NE(bad.output.find("none.json"), std::string::npos) << bad.output;
  EXPECT_EQ(testutil::readAll(lit), before);
  bad = run(concat(shade, {"--light", light, "-o", bake}));
  EXPECT_EQ(bad.status, 2) << bad.output;
}

// Full-band shading against the Funk-Hecke closed form, for lights of 1..8 bands: an unoccluded vertex with
// normal n under light l has E = sum_l A_l sum_m l_lm Y_lm(n), A_l = sqrt(4 pi / (2l + 1)) z_l with z_l the
// clamped cosine's zonal coefficients (sh.h). The optimal bake (3 bands) shaded full band matches it to the
// bake's Monte Carlo error at every light band count; the standard bake equals its first min(L, 3) bands.
TEST(Render, FullBandShadingMatchesFunkHeckeForEveryLightBandCount) {
  const prt::Scene scene = planeScene();
  const prt::ShLight sky = skyLight(8);
  prt::BakeSettings bs;
  bs.samples = 1024;
  const prt::StoredBake optimal = testutil::bakeStored(scene, bs);
  bs.projection = prt::Projection::Standard;
  const prt::StoredBake standard = testutil::bakeStored(scene, bs);
  double y[prt::kMaxCoefficients];
  prt::shEvaluate(8, 0.0, 1.0, 0.0, y);  // n = +y
  for (int L = 1; L <= 8; ++L) {
    prt::ShLight light = sky;
    light.bands = L;
    light.rgb.resize(size_t(L * L));
    auto funkHecke = [&](int bands, int c) {
      double e = 0;
      for (int l = 0; l < bands; ++l)
        for (int m = -l; m <= l; ++m)
          e += std::sqrt(4 * kPi / (2 * l + 1)) * prt::clampedCosineZonal(l) * light.rgb[size_t(l * (l + 1) + m)][size_t(c)] *
               y[l * (l + 1) + m];
      return e;
    };
    const auto eo = prt::vertexIrradiance(scene, optimal, light), es = prt::vertexIrradiance(scene, standard, light);
    double worstOpt = 0, worstStd = 0;
    for (size_t v = 0; v < eo.size(); ++v)
      for (int c = 0; c < 3; ++c) {
        worstOpt = std::max(worstOpt, std::abs(eo[v][size_t(c)] / funkHecke(L, c) - 1));
        worstStd = std::max(worstStd, std::abs(es[v][size_t(c)] / funkHecke(std::min(L, 3), c) - 1));
      }
    std::printf("light bands %d: optimal full band %.5f, standard vs its %d bands %.5f\n", L, worstOpt, std::min(L, 3), worstStd);
    EXPECT_LT(worstOpt, 0.005) << L;
    EXPECT_LT(worstStd, 0.005) << L;
  }
}

// `prtbake error --light`: the shading error of the three projections at equal storage against a reference of
// many more rays. Under an 8-band sky the full-band optimal shading of a 3-band bake is closer to the
// reference than the standard coefficients on sphere_on_plane (measured: 0.039 against 0.053, README); a bake
// with bounces is refused.
TEST(RenderCli, ErrorReportsTheShadingErrorUnderALight) {
  testutil::TempDir dir;
  const std::string in = std::string(PRTBAKE_ASSETS) + "/sphere_on_plane.glb";
  const std::string bake = dir.file("b.json"), light = dir.file("l.json");
  ASSERT_EQ(run({kExe, "bake", in, "-o", bake, "--samples", "256", "-q"}).status, 0);
  ASSERT_EQ(run({kExe, "sky", "-o", dir.file("s.exr"), "--width", "128", "--height", "64"}).status, 0);
  ASSERT_EQ(run({kExe, "light", dir.file("s.exr"), "-o", light, "--bands", "8"}).status, 0);
  const auto r = run({kExe, "error", bake, "--scene", in, "--light", light, "--reference-samples", "2048"});
  ASSERT_EQ(r.status, 0) << r.output;
  const size_t at = r.output.find("shading error under");
  ASSERT_NE(at, std::string::npos) << r.output;
  const size_t overall = r.output.find("overall", at);
  ASSERT_NE(overall, std::string::npos) << r.output;
  std::istringstream row(r.output.substr(overall));
  std::string name;
  size_t vertices;
  double standard, optimal, regularized;
  row >> name >> vertices >> standard >> optimal >> regularized;
  EXPECT_GT(standard, 0.0);
  EXPECT_LT(optimal, 0.9 * standard) << r.output;
  EXPECT_LT(regularized, standard) << r.output;
  // The same per vertex: render's error view of the shading error.
  const auto view = run({kExe, "render", bake, "--scene", in, "--light", light, "--show", "error", "--width", "32", "--height", "24", "-o",
                         dir.file("e.png")});
  ASSERT_EQ(view.status, 0) << view.output;
  EXPECT_NE(view.output.find("relative shading error of the stored optimal projection"), std::string::npos) << view.output;
  EXPECT_TRUE(std::filesystem::exists(dir.file("e.png")));
  ASSERT_EQ(run({kExe, "bake", in, "-o", dir.file("bb.json"), "--samples", "16", "--bounces", "1", "-q"}).status, 0);
  const auto bad = run({kExe, "error", dir.file("bb.json"), "--scene", in, "--light", light});
  EXPECT_EQ(bad.status, 1) << bad.output;
  EXPECT_NE(bad.output.find("bounce"), std::string::npos) << bad.output;
}

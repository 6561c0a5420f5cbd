// Least-squares vertex values (vertex_fit.h): exact where the answer is in the hat space, better than point
// sampling at equal rays near a resting object, deterministic, recorded, refused where it cannot apply.
#include "test_util.h"

#include "prt/bake/engine_transfer.h"
#include "prt/bake/vertex_fit.h"
#include "prt/files/output.h"
#include "prt/testing/procedural.h"

using namespace testutil;

namespace {

prt::BakeSettings leastSquares(int samples) {
  prt::BakeSettings s;
  s.projection = prt::Projection::Standard;
  s.samples = samples;
  s.fit = prt::Fit::LeastSquares;
  return s;
}

// Relative RMS over the kept points of the interpolated vertex values' first `use` coefficients against the
// reference transfer traced at those points.
double surfaceError(const prt::Scene& scene, const prt::BakeResult& r, size_t inst, const std::vector<prt::SurfacePointOf>& pts,
                    const std::vector<float>& ref, const std::vector<uint8_t>& kept, size_t use) {
  const prt::Primitive& prim = scene.primitives[size_t(scene.instances[inst].primitive)];
  const size_t nc = size_t(r.coefficientCount);
  double e = 0, n = 0;
  for (size_t j = 0; j < pts.size(); ++j) {
    if (!kept[j]) continue;
    const uint32_t* t = &prim.triangles[3 * size_t(pts[j].first)];
    for (size_t i = 0; i < use; ++i) {
      double f = 0;
      for (int k = 0; k < 3; ++k) f += pts[j].second[size_t(k)] * r.coefficients[(r.instances[inst].firstVertex + t[k]) * nc + i];
      e += (f - ref[j * nc + i]) * (f - ref[j * nc + i]);
      n += ref[j * nc + i] * ref[j * nc + i];
    }
  }
  return std::sqrt(e / n);
}

// The reference the tests measure against: the transfer traced (standard projection, `samples` rays) at `count`
// points spread over instance 0.
struct Reference {
  std::vector<prt::SurfacePointOf> points;
  std::vector<float> values;
  std::vector<uint8_t> kept;
};
Reference reference(const prt::Scene& scene, int samples, size_t count, uint64_t seed) {
  prt::BakeSettings ref;
  ref.projection = prt::Projection::Standard;
  ref.samples = samples;
  Reference r;
  r.points = prt::surfacePoints(scene, 0, count, seed);
  std::string err;
  EXPECT_TRUE(prt::surfaceTransfer(scene, ref, 0, r.points, &r.values, &r.kept, &err)) << err;
  return r;
}

// Point sampling at `samples` rays a vertex, the standard projection.
prt::BakeSettings pointSampling(int samples) {
  prt::BakeSettings s;
  s.projection = prt::Projection::Standard;
  s.samples = samples;
  s.fit = prt::Fit::Point;
  return s;
}

}  // namespace

TEST(Fit, ConstantTransferIsReproducedExactly) {
  // An unoccluded plane: every traced point has t_0 = sqrt(pi)/2 exactly (all its rays escape), which the hat
  // space holds, so the fit returns it at every vertex (the edge term vanishes on constants).
  prt::Scene scene;
  addInstance(scene, prt::grid({-1, 0, 1}, {2, 0, 0}, {0, 0, -2}, 3, 3));
  const prt::BakeResult r = bakeScene(scene, leastSquares(64));
  EXPECT_EQ(r.unbakeableVertices, 0u);
  for (size_t v = 0; v < r.vertices; ++v) EXPECT_NEAR(r.coefficients[v * 9] / (std::sqrt(kPi) / 2), 1.0, 1e-6) << v;
  // The optimal projection stores c with A_n c = the fitted b.
  prt::BakeSettings o = leastSquares(64);
  o.projection = prt::Projection::Optimal;
  const prt::BakeResult c = bakeScene(scene, o);
  const std::vector<double> b =
      prt::engineCoefficients(scene, c.instances, c.bands, 1, prt::Projection::Optimal, prt::Frame::Mesh, c.coefficients);
  for (size_t i = 0; i < b.size(); ++i) EXPECT_NEAR(b[i], r.coefficients[i], 1e-5) << i;
}

TEST(Fit, BeatsPointSamplingNearARestingObjectAtEqualRays) {
  // A coarse floor (5 x 5 quads: two vertex rows under the block) with a block resting on it. Point sampling
  // bakes the vertices under the block black and interpolates that into the lit floor around it; the fit
  // leaves out the buried points and fits the lit ones. Equal rays: 1024 per vertex against 4 points of 256.
  prt::Scene scene;
  addInstance(scene, prt::grid({-4, 0, 4}, {8, 0, 0}, {0, 0, -8}, 5, 5));
  addInstance(scene, prt::box({-1, 0, -1}, {1, 2, 1}, 2, false));
  const Reference ref = reference(scene, 8192, 4000, 99);
  const auto& pts = ref.points;
  const auto& rv = ref.values;
  const auto& kept = ref.kept;
  const prt::BakeSettings point = pointSampling(1024);
  prt::BakeSettings ls = leastSquares(256), filled = point;
  filled.fit = prt::Fit::Filled;
  const prt::BakeResult a = bakeScene(scene, point), b = bakeScene(scene, ls), c = bakeScene(scene, filled);
  EXPECT_EQ(a.rays, b.rays);
  EXPECT_EQ(a.rays, c.rays);
  EXPECT_EQ(c.filledVertices, 4u);  // the floor vertices under the block
  const double ep = surfaceError(scene, a, 0, pts, rv, kept, 1), el = surfaceError(scene, b, 0, pts, rv, kept, 1);
  const double ep9 = surfaceError(scene, a, 0, pts, rv, kept, 9), el9 = surfaceError(scene, b, 0, pts, rv, kept, 9);
  const double ef = surfaceError(scene, c, 0, pts, rv, kept, 1), ef9 = surfaceError(scene, c, 0, pts, rv, kept, 9);
  std::printf("floor's surface error, t0: point %.4f, least squares %.4f, filled %.4f; all 9 coefficients: %.4f, %.4f, %.4f\n", ep, el, ef,
              ep9, el9, ef9);
  EXPECT_LT(el, 0.75 * ep);  // measured 0.030 against 0.156
  EXPECT_LT(el9, 0.75 * ep9);
  EXPECT_LT(ef, 0.75 * ep);
  EXPECT_LT(ef9, 0.75 * ep9);
}

TEST(Fit, FilledNeverLosesToPointSamplingOnAFineMesh) {
  // A finely tessellated floor (40 x 40 quads) with the block resting on it, equal rays: the filled fit changes
  // only the buried vertices under the block's edges, so its error is at most point sampling's, and every
  // other vertex is point sampling's bit for bit.
  prt::Scene scene;
  addInstance(scene, prt::grid({-4, 0, 4}, {8, 0, 0}, {0, 0, -8}, 40, 40));
  addInstance(scene, prt::box({-1.05, 0, -1.05}, {1.05, 2, 1.05}, 2, false));
  const Reference ref = reference(scene, 2048, 6000, 7);
  const auto& pts = ref.points;
  const auto& rv = ref.values;
  const auto& kept = ref.kept;
  const prt::BakeSettings point = pointSampling(256);
  prt::BakeSettings filled = point;
  filled.fit = prt::Fit::Filled;
  const prt::BakeResult a = bakeScene(scene, point), c = bakeScene(scene, filled);
  EXPECT_GT(c.filledVertices, 0u);
  size_t changed = 0;
  for (size_t v = 0; v < a.vertices; ++v) {
    bool same = true;
    for (size_t i = 0; i < 9; ++i) same = same && a.coefficients[v * 9 + i] == c.coefficients[v * 9 + i];
    if (!same) {
      ++changed;
      for (size_t i = 0; i < 9; ++i) EXPECT_EQ(a.coefficients[v * 9 + i], 0.0f) << v;  // only buried (zero) ones change
    }
  }
  EXPECT_EQ(changed, c.filledVertices);
  const double ep = surfaceError(scene, a, 0, pts, rv, kept, 9), ef = surfaceError(scene, c, 0, pts, rv, kept, 9);
  std::printf("fine floor's surface error, 9 coefficients: point %.4f, filled %.4f\n", ep, ef);
  EXPECT_LE(ef, ep);
}

TEST(Fit, DeterministicAndRecordedAndRefusedWhereItCannotApply) {
  prt::Scene scene;
  addInstance(scene, prt::grid({-4, 0, 4}, {8, 0, 0}, {0, 0, -8}, 3, 3));
  addInstance(scene, prt::uvSphere({0, 1, 0}, 1, 6, 12));
  prt::BakeSettings s = leastSquares(64);
  s.threads = 1;
  const prt::BakeResult one = bakeScene(scene, s);
  s.threads = 2;
  EXPECT_EQ(bakeScene(scene, s).coefficients, one.coefficients);
  prt::BakeSettings bad = s;
  bad.shards = 2;
  EXPECT_NE(prt::settingsProblem(bad).find("--shard"), std::string::npos);
  bad = s;
  bad.surfaceSamples = 0;
  EXPECT_NE(prt::settingsProblem(bad).find("--surface-samples"), std::string::npos);
  // Through the CLI: the manifest records the fit, readers check the rays against it; misused options exit 2.
  TempDir dir;
  const std::string in = std::string(PRTBAKE_ASSETS) + "/sphere_on_plane.glb", out = dir.file("f.json");
  auto r = run({kExe, "bake", in, "-o", out, "--fit", "least-squares", "--surface-samples", "2", "--samples", "16", "-q"});
  ASSERT_EQ(r.status, 0) << r.output;
  prt::StoredBake f;
  std::string error;
  ASSERT_TRUE(prt::readBake(out, &f, &error)) << error;
  EXPECT_EQ(f.settings.fit, prt::Fit::LeastSquares);
  EXPECT_EQ(f.settings.surfaceSamples, 2);
  EXPECT_EQ(f.result.rays, uint64_t(f.result.vertices) * 2 * 16);
  // `error` measures the projections at the vertices and says the stored values are a fit (no false alarm).
  r = run({kExe, "error", out, "--scene", in});
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("least-squares fit (not compared)"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("differ from the re-trace"), std::string::npos) << r.output;
  // Each refused for what its message names (after "prtbake: error: "), nothing written.
  for (const auto& [opts, named] : std::vector<std::pair<std::vector<std::string>, std::string>>{
           {{"--surface-samples", "2"}, "--surface-samples applies to --fit least-squares or --lightmap-fit least-squares only"},
           {{"--fit", "least-squares", "--surface-samples", "0"}, "--surface-samples: "},
           {{"--fit", "least-squares", "--shard", "0/2"}, "--fit least-squares needs the whole scene"},
           {{"--fit", "sideways"}, "--fit: sideways"}}) {
    r = run(concat(concat({kExe, "bake", in, "-o", dir.file("x.json")}, opts), {"-q"}));
    EXPECT_EQ(r.status, 2) << commandLine(opts) << "\n" << r.output;
    EXPECT_NE(r.output.find("prtbake: error: " + named), std::string::npos) << commandLine(opts) << "\n" << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir.file("x.json"))) << commandLine(opts);
  }
}

TEST(Fit, FilledIsTheDefaultRecordedAndReadBack) {
  // The default records fit.method "filled" and the vertices it filled; `error` re-traces the same fill (the
  // stored values equal the re-trace). --fit point records no fit (as every bake before the filled fit did),
  // and a manifest without it reads as point sampling.
  TempDir dir;
  const std::string in = std::string(PRTBAKE_ASSETS) + "/sphere_on_plane.glb";
  auto r = run({kExe, "bake", in, "-o", dir.file("d.json"), "--samples", "64"});
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("buried: filled"), std::string::npos) << r.output;
  prt::StoredBake f;
  std::string error;
  ASSERT_TRUE(prt::readBake(dir.file("d.json"), &f, &error)) << error;
  EXPECT_EQ(f.settings.fit, prt::Fit::Filled);
  EXPECT_GT(f.result.filledVertices, 0u);
  EXPECT_NE(readAll(dir.file("d.json")).find("\"method\": \"filled\""), std::string::npos);
  r = run({kExe, "error", dir.file("d.json"), "--scene", in});
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("max |difference| = 0\n"), std::string::npos) << r.output;
  r = run({kExe, "bake", in, "-o", dir.file("p.json"), "--samples", "64", "--fit", "point", "-q"});
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(readAll(dir.file("p.json")).find("\"fit\""), std::string::npos);
  ASSERT_TRUE(prt::readBake(dir.file("p.json"), &f, &error)) << error;
  EXPECT_EQ(f.settings.fit, prt::Fit::Point);
  EXPECT_EQ(f.result.filledVertices, 0u);
}

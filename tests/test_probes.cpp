// Probes (probes.h): transfer matrices at points in space against closed forms: the identity far from all
// geometry, the upper hemisphere's Gram matrix above a floor, zero and invalid inside a closed box, a rotated
// scene's T' = M T M^T, the cavity's centre with bounces; deterministic for any thread count and shard split;
// invalid grid probes filled; the command, `info` and `shade --probes`, and damaged files refused.
#include "test_util.h"

#include <nlohmann/json.hpp>
#include <cstring>
#include <limits>
#include <tuple>

#include "prt/bake/probes.h"
#include "prt/files/probe_files.h"
#include "prt/shade/light.h"
#include "prt/math/hemisphere.h"
#include "prt/testing/procedural.h"

using namespace testutil;

namespace {

prt::ProbeResult bakeAt(const prt::Scene& scene, const prt::ProbeSettings& s, const std::vector<std::array<double, 3>>& points,
                        const prt::ProbeGrid* grid = nullptr) {
  prt::ProbeResult r;
  std::string error;
  EXPECT_TRUE(prt::bakeProbes(scene, s, points, grid, &r, &error)) << error;
  return r;
}

// T_ij of probe k, channel 0.
double at(const prt::ProbeResult& r, size_t k, int i, int j) {
  const size_t ni = size_t(r.bands * r.bands), nj = size_t(r.lightBands * r.lightBands);
  return r.matrices[k * size_t(r.channels) * ni * nj + size_t(i) * nj + size_t(j)];
}

}  // namespace

TEST(Probes, FarFromGeometryTheMatrixIsTheIdentityOnTheSharedBands) {
  prt::Scene scene;
  addInstance(scene, prt::grid({1000, 1000, 1000}, {1, 0, 0}, {0, 1, 0}, 1, 1));  // a speck, far away
  prt::ProbeSettings s;
  s.bands = 3;
  s.lightBands = 4;
  s.samples = 16384;
  const prt::ProbeResult r = bakeAt(scene, s, {{0, 0, 0}});
  ASSERT_EQ(r.probes, 1u);
  EXPECT_EQ(r.valid[0], 1);
  double worst = 0;
  for (int i = 0; i < 9; ++i)
    for (int j = 0; j < 16; ++j) worst = std::max(worst, std::abs(at(r, 0, i, j) - (i == j ? 1.0 : 0.0)));
  std::printf("far probe: max |T - I| = %.2e\n", worst);
  EXPECT_LT(worst, 1e-3);  // the Sobol estimate of orthonormality at 16384 directions (measured 1.0e-4)
}

TEST(Probes, AboveAFloorTheMatrixIsTheUpperHemispheresGramMatrix) {
  // A floor facing +z, 2000 x 2000 around a probe 0.01 above it: the lower hemisphere is occluded (below the
  // horizon's 5e-6 rad), T = integral over z > 0 of Y_i Y_j = hemisphereGram, computed independently (exactly).
  prt::Scene scene;
  addInstance(scene, prt::grid({-1000, -1000, 0}, {2000, 0, 0}, {0, 2000, 0}, 4, 4));
  prt::ProbeSettings s;
  s.bands = 4;
  s.samples = 16384;
  const prt::ProbeResult r = bakeAt(scene, s, {{0.3, -0.2, 0.01}});
  EXPECT_EQ(r.valid[0], 1);  // the floor's front faces it
  const prt::DenseMatrix a = prt::hemisphereGram(4);
  double worst = 0;
  for (int i = 0; i < 16; ++i)
    for (int j = 0; j < 16; ++j) worst = std::max(worst, std::abs(at(r, 0, i, j) - a(i, j)));
  std::printf("probe above a floor: max |T - A| = %.2e\n", worst);
  EXPECT_LT(worst, 3e-3);  // measured 1.1e-3
}

TEST(Probes, InsideAClosedBoxTheMatrixIsZeroAndInsideItsWallsInvalid) {
  // A closed room (inward faces) holds no sky: T = 0, valid. Inside a closed solid box (outward faces) the
  // rays meet back faces: invalid.
  prt::Scene room, solid;
  addInstance(room, prt::box({-1, -1, -1}, {1, 1, 1}, 2, true));
  addInstance(solid, prt::box({-1, -1, -1}, {1, 1, 1}, 2, false));
  prt::ProbeSettings s;
  s.samples = 1024;
  for (const prt::Scene* scene : {&room, &solid}) {
    const prt::ProbeResult r = bakeAt(*scene, s, {{0.1, 0.2, -0.3}});
    for (float x : r.matrices) EXPECT_EQ(x, 0.0f);
    EXPECT_EQ(r.valid[0], scene == &room ? 1 : 0);
    EXPECT_EQ(r.invalidProbes, scene == &room ? 0u : 1u);
  }
}

TEST(Probes, RotatingTheSceneAboutAProbeRotatesItsMatrix) {
  // T' = M(R) T M(R)^T: for any light l, the rotated scene under the rotated light gives the rotated radiance.
  prt::Scene a, b;
  double r[3][3];
  std::mt19937_64 rng(5);
  randomRotation(rng, r);
  prt::Mat4 m = prt::Mat4::identity();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = r[i][j];
  for (const auto& mesh : {prt::box({0.5, -0.4, -0.3}, {1.2, 0.6, 0.4}, 2, false), prt::uvSphere({-0.8, 0.3, 0.2}, 0.5, 12, 24),
                           prt::grid({-3, -3, -1}, {6, 0, 0}, {0, 6, 0}, 2, 2)}) {
    addInstance(a, mesh);
    addInstance(b, mesh, m);
  }
  prt::ProbeSettings s;
  s.bands = 3;
  s.samples = 65536;
  const prt::ProbeResult ta = bakeAt(a, s, {{0, 0, 0}}), tb = bakeAt(b, s, {{0, 0, 0}});
  double worst = 0;
  for (int trial = 0; trial < 4; ++trial) {
    double l[9], ml[9], tl[9], mtl[9], tml[9] = {};
    for (double& x : l) x = std::normal_distribution<double>()(rng);
    prt::shRotate(3, r, l, ml);
    for (int i = 0; i < 9; ++i) {
      tl[i] = 0;
      for (int j = 0; j < 9; ++j) tl[i] += at(ta, 0, i, j) * l[j], tml[i] += at(tb, 0, i, j) * ml[j];
    }
    prt::shRotate(3, r, tl, mtl);
    for (int i = 0; i < 9; ++i) worst = std::max(worst, std::abs(tml[i] - mtl[i]));
  }
  std::printf("rotated scene: max |T' M l - M T l| = %.2e\n", worst);
  EXPECT_LT(worst, 0.01);                           // measured 1.2e-3: the two bakes' direction sets are turned alike, not rotated
  EXPECT_GT(std::abs(at(ta, 0, 1, 1) - 1.0), 0.1);  // the objects occlude a good part of the sphere
}

TEST(Probes, DeterministicForAnyThreadCountAndShardSplitAndInvalidGridProbesFilled) {
  // A 4 x 3 x 3 grid over a floor with a solid block: the probes inside the block are invalid, and filled with
  // their valid face neighbours' mean; the same with 1 and 2 threads, and shards concatenate to the whole.
  prt::Scene scene;
  addInstance(scene, prt::grid({-3, -3, 0}, {6, 0, 0}, {0, 6, 0}, 6, 6));
  addInstance(scene, prt::box({-0.7, -0.7, 0}, {0.7, 0.7, 1.2}, 2, false));
  prt::ProbeGrid grid;
  grid.lo = {-1.5, -1.0, 0.5};
  grid.hi = {1.5, 1.0, 2.5};
  grid.n = {4, 3, 3};
  const auto points = prt::gridPoints(grid);
  ASSERT_EQ(points.size(), 36u);
  prt::ProbeSettings s;
  s.samples = 256;
  s.threads = 1;
  const prt::ProbeResult one = bakeAt(scene, s, points, &grid);
  s.threads = 2;
  const prt::ProbeResult two = bakeAt(scene, s, points, &grid);
  EXPECT_EQ(one.matrices, two.matrices);
  EXPECT_EQ(one.valid, two.valid);
  std::vector<float> merged;
  std::vector<uint8_t> valid;
  for (int k = 0; k < 3; ++k) {
    s.shard = k;
    s.shards = 3;
    const prt::ProbeResult part = bakeAt(scene, s, points, &grid);
    merged.insert(merged.end(), part.matrices.begin(), part.matrices.end());
    valid.insert(valid.end(), part.valid.begin(), part.valid.end());
  }
  EXPECT_EQ(merged, one.matrices);
  EXPECT_EQ(valid, one.valid);
  // The probes at (+-0.5, 0, 0.5) are inside the block; each has valid face neighbours.
  size_t invalid = 0;
  for (size_t k = 0; k < points.size(); ++k) {
    if (one.valid[k]) continue;
    ++invalid;
    const auto& p = points[k];
    EXPECT_TRUE(std::abs(std::abs(p[0]) - 0.5) < 1e-9 && std::abs(p[1]) < 1e-9 && std::abs(p[2] - 0.5) < 1e-9) << k;
    EXPECT_EQ(one.filled[k], 1) << k;
  }
  EXPECT_EQ(invalid, 2u);
  EXPECT_EQ(one.invalidProbes, invalid);
  EXPECT_EQ(one.filledProbes, invalid);
}

TEST(Probes, AtTheCentreOfTheSphericalCavityTheBouncesMatchTheClosedForm) {
  // The cavity of radius 1 with a cap of 60 degrees removed (procedural.h), albedo rho: from its centre the
  // opening fills (1 - cos 60) / 2 = 1/4 of the sphere and the wall 3/4; from a wall point too (the sphere's
  // uniform form factor), so the wall's exit radiance under a uniform sky of radiance 1 after up to N
  // reflections is L_w = rho (1/4) sum_{k<N} (3 rho / 4)^k. Under that sky (l_0 = sqrt(4 pi)) the incident
  // radiance's l_0 is sqrt(4 pi) (1/4 + 3/4 L_w): T_00 = 1/4 + 3/4 L_w.
  const double kCap = kPi / 3.0, rho = 0.8;
  prt::Scene scene;
  prt::GltfPrimitiveData d = prt::sphericalCavity({0, 0, 0}, 1.0, kCap, 24, 48);
  d.material = 0;
  addInstance(scene, d);
  prt::Material m;
  m.baseColorFactor = {float(rho), float(rho), float(rho), 1.0f};
  m.metallicFactor = 0.0f;
  scene.materials.push_back(m);
  for (int bounces : {0, 1, 3}) {
    prt::ProbeSettings s;
    s.samples = 16384;
    s.bounces = bounces;
    const prt::ProbeResult r = bakeAt(scene, s, {{0, 0, 0}});
    double lw = 0, term = rho * 0.25;
    for (int k = 0; k < bounces; ++k, term *= 0.75 * rho) lw += term;
    const double expected = 0.25 + 0.75 * lw;
    std::printf("cavity centre, %d bounce(s): T_00 %.5f, closed form %.5f\n", bounces, at(r, 0, 0, 0), expected);
    EXPECT_EQ(r.valid[0], 1);
    EXPECT_EQ(r.channels, 1);  // a grey albedo
    EXPECT_NEAR(at(r, 0, 0, 0) / expected, 1.0, 0.01) << bounces;
  }
}

TEST(Probes, TheCommandWritesTheManifestAndBufferAndRefusesBadInput) {
  TempDir dir;
  const std::string in = kAssets + "/cornell_box.glb", out = dir.file("p.json");
  auto r = run({kExe, "probes", in, "-o", out, "--grid", "3", "2", "2", "--samples", "256", "--bands", "2", "--light-bands", "3", "-q"});
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(readAll(out));
  EXPECT_EQ(j["format"], "prtbake-probes");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["probes"], 12);
  EXPECT_EQ(j["bands"], 2);
  EXPECT_EQ(j["lightBands"], 3);
  EXPECT_EQ(j["channels"], 1);
  EXPECT_EQ(j["positions"].size(), 12u);
  EXPECT_EQ(j["valid"].size(), 12u);
  EXPECT_EQ(j["grid"]["count"], nlohmann::json::array({3, 2, 2}));
  EXPECT_EQ(readAll(dir.file("p.bin")).size(), 12u * 4 * 9 * 4);
  EXPECT_EQ(j["buffer"]["byteLength"], 12 * 4 * 9 * 4);
  // The same command again gives the same bytes (any thread count).
  const std::string first = readAll(dir.file("p.bin"));
  r = run({kExe, "probes", in, "-o", dir.file("q.json"), "--grid", "3", "2", "2", "--samples", "256", "--bands", "2", "--light-bands", "3",
           "--threads", "1", "-q"});
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(readAll(dir.file("q.bin")), first);
  // Command-line errors exit 2, input errors 1; neither writes anything nor touches the previous output.
  const std::string pts = dir.file("pts.json");
  { std::ofstream(pts) << "[[0, 1, 0], [0, 1], [1, 1, 1]]"; }
  for (const auto& [args, status, named] : std::vector<std::tuple<std::vector<std::string>, int, std::string>>{
           {{}, 2, "give the probes' places"},
           {{"--grid", "2", "2", "2", "--spacing", "1"}, 2, "--grid and --spacing"},
           {{"--grid", "0", "2", "2"}, 2, "--grid: each count"},
           {{"--points", pts, "--bounds", "0", "0", "0", "1", "1", "1"}, 2, "--bounds applies to a grid"},
           {{"--grid", "2", "2", "2", "--bands", "9"}, 2, "--bands must be between 1 and 8"},
           {{"--points", pts}, 1, "point 1 is not [x, y, z]"},
           {{"--spacing", "1e-9"}, 1, "more than 4096 probes along an axis"}}) {
    r = run(concat({kExe, "probes", in, "-o", out, "-q"}, args));
    EXPECT_EQ(r.status, status) << commandLine(args) << "\n" << r.output;
    EXPECT_NE(r.output.find(named), std::string::npos) << commandLine(args) << "\n" << r.output;
    EXPECT_EQ(readAll(dir.file("p.bin")), first) << commandLine(args);
  }
}

TEST(Probes, ShadeLightsThemInfoSummarisesThemAndDamageIsRefused) {
  // In the open T = I, so the lit probes' radiance is the light's own coefficients (RGB); `info` reads the
  // manifest back; a damaged manifest or buffer is refused naming the file (exit 1), nothing written.
  TempDir dir;
  prt::Scene scene;
  addInstance(scene, prt::grid({1000, 1000, 1000}, {1, 0, 0}, {0, 1, 0}, 1, 1));
  prt::ProbeSettings s;
  s.samples = 16384;
  prt::ProbeGrid grid;
  grid.lo = {-1, -1, -1};
  grid.hi = {1, 1, 1};
  grid.n = {2, 1, 2};
  const auto points = prt::gridPoints(grid);
  const prt::ProbeResult r = bakeAt(scene, s, points, &grid);
  std::string error;
  ASSERT_TRUE(prt::writeProbes(dir.file("p.json"), "speck.glb", s, r, points, &grid, {}, &error)) << error;
  prt::ShLight light;
  light.bands = 4;  // one band more than the probes take: dropped
  for (int i = 0; i < 16; ++i) light.rgb.push_back({0.1 * i + 1, -0.05 * i, 0.3});
  ASSERT_TRUE(prt::writeLight(dir.file("light.json"), light, &error)) << error;
  auto c = run({kExe, "shade", "--probes", dir.file("p.json"), "--light", dir.file("light.json"), "-o", dir.file("lit.json")});
  ASSERT_EQ(c.status, 0) << c.output;
  const std::string bin = readAll(dir.file("lit.bin"));
  ASSERT_EQ(bin.size(), 4u * 9 * 3 * 4);
  std::vector<float> lit(bin.size() / 4);
  std::memcpy(lit.data(), bin.data(), bin.size());
  double worst = 0;
  for (size_t k = 0; k < 4; ++k)
    for (size_t i = 0; i < 9; ++i)
      for (size_t ch = 0; ch < 3; ++ch) worst = std::max(worst, std::abs(double(lit[(k * 9 + i) * 3 + ch]) - light.rgb[i][ch]));
  EXPECT_LT(worst, 5e-3);
  const nlohmann::json j = nlohmann::json::parse(readAll(dir.file("lit.json")));
  EXPECT_EQ(j["format"], "prtbake-lit-probes");
  EXPECT_EQ(j["count"], 4);
  EXPECT_EQ(j["bands"], 3);
  c = run({kExe, "info", dir.file("p.json")});
  EXPECT_EQ(c.status, 0) << c.output;
  EXPECT_NE(c.output.find("probes:       4 (4 valid, 0 invalid, 0 of them filled)"), std::string::npos) << c.output;
  EXPECT_NE(c.output.find("grid:         2 x 1 x 2"), std::string::npos) << c.output;
  // Damage: a short buffer, a flag array of the wrong length, a NaN.
  const std::string good = readAll(dir.file("p.json")), goodBin = readAll(dir.file("p.bin"));
  const auto write = [&](const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; };
  std::string nan = goodBin;
  const float q = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&nan[40], &q, 4);
  nlohmann::json shortValid = nlohmann::json::parse(good);
  shortValid["valid"].erase(0);
  for (const auto& [manifest, buffer, named] :
       std::vector<std::tuple<std::string, std::string, std::string>>{{good, goodBin.substr(0, 100), "bytes, not"},
                                                                      {shortValid.dump(), goodBin, "valid must be an array of 4"},
                                                                      {good, nan, "non-finite"}}) {
    write(dir.file("d.bin"), buffer);
    nlohmann::json jm = nlohmann::json::parse(manifest);
    jm["buffer"]["uri"] = "d.bin";
    write(dir.file("d.json"), jm.dump());
    c = run({kExe, "info", dir.file("d.json")});
    EXPECT_EQ(c.status, 1) << named << "\n" << c.output;
    EXPECT_NE(c.output.find(named), std::string::npos) << c.output;
    c = run({kExe, "shade", "--probes", dir.file("d.json"), "--light", dir.file("light.json"), "-o", dir.file("x.json")});
    EXPECT_EQ(c.status, 1) << c.output;
    EXPECT_FALSE(std::filesystem::exists(dir.file("x.json")));
  }
}

TEST(Probes, TrilinearInterpolationMatchesAProbeBakedAtTheCellCentre) {
  // A smooth scene (a floor and a sphere away from the grid): the grid interpolated at a cell's centre against a
  // probe baked there, and exactly the probe at a grid point. The error is second order in the cell size:
  // measured 1.19% for a cell of 1, 0.30% for 0.5 (this one), against 0.93% for the nearest probe.
  prt::Scene scene;
  addInstance(scene, prt::grid({-50, -50, 0}, {100, 0, 0}, {0, 100, 0}, 8, 8));
  addInstance(scene, prt::uvSphere({3, 0, 2}, 1.0, 24, 48));
  prt::ProbeGrid grid;
  grid.lo = {-0.75, -0.75, 1.25};
  grid.hi = {-0.25, -0.25, 1.75};
  grid.n = {2, 2, 2};
  prt::ProbeSettings s;
  s.samples = 65536;
  const prt::ProbeResult r = bakeAt(scene, s, prt::gridPoints(grid), &grid);
  const prt::ProbeResult centre = bakeAt(scene, s, {{-0.5, -0.5, 1.5}});
  std::vector<float> m(81), corner(81);
  prt::sampleProbeGrid(grid, r, {-0.5, -0.5, 1.5}, m.data());
  double err = 0, norm = 0;
  for (size_t x = 0; x < 81; ++x) {
    err += (m[x] - centre.matrices[x]) * (m[x] - centre.matrices[x]);
    norm += centre.matrices[x] * centre.matrices[x];
  }
  // Against the nearest probe (a corner of the cell) as the estimate: trilinear removes most of that error.
  double errCorner = 0;
  for (size_t x = 0; x < 81; ++x) errCorner += (r.matrices[x] - centre.matrices[x]) * (r.matrices[x] - centre.matrices[x]);
  std::printf("at the cell centre, relative error: trilinear %.4f, a corner probe %.4f\n", std::sqrt(err / norm),
              std::sqrt(errCorner / norm));
  EXPECT_LT(std::sqrt(err / norm), 0.01);
  EXPECT_LT(err, 0.25 * errCorner);                                    // under half the corner's error
  prt::sampleProbeGrid(grid, r, {-0.25, -0.75, 1.75}, corner.data());  // probe (1, 0, 1): index 1 + 0 * 2 + 1 * 4 = 5
  for (size_t x = 0; x < 81; ++x) EXPECT_EQ(corner[x], r.matrices[5 * 81 + x]);
  // The sphere makes the field vary across the cell: the interpolation is not just a constant.
  EXPECT_GT(std::abs(r.matrices[0 * 81 + 4] - r.matrices[1 * 81 + 4]) + std::abs(r.matrices[0 * 81 + 1] - r.matrices[1 * 81 + 1]), 1e-3);
}

TEST(Probes, ShardsMergeToTheWholeBakeAndCompareProbeWise) {
  TempDir dir;
  const std::string in = kAssets + "/cornell_box.glb";
  const std::vector<std::string> opts = {"--grid", "4", "3", "3", "--samples", "128", "-q"};
  auto r = run(concat({kExe, "probes", in, "-o", dir.file("whole.json")}, opts));
  ASSERT_EQ(r.status, 0) << r.output;
  std::vector<std::string> merge = {kExe, "merge", dir.file("merged.json")};
  for (int i = 2; i >= 0; --i) {  // any order
    const std::string s = dir.file("s" + std::to_string(i) + ".json");
    r = run(concat(concat({kExe, "probes", in, "-o", s}, opts), {"--shard", std::to_string(i) + "/3"}));
    ASSERT_EQ(r.status, 0) << r.output;
    merge.push_back(s);
  }
  r = run(merge);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(readAll(dir.file("merged.bin")), readAll(dir.file("whole.bin")));
  nlohmann::json a = nlohmann::json::parse(readAll(dir.file("merged.json"))), b = nlohmann::json::parse(readAll(dir.file("whole.json")));
  for (nlohmann::json* j : {&a, &b}) {
    (*j)["stats"].erase("seconds");
    (*j)["buffer"].erase("uri");
  }
  EXPECT_EQ(a, b);
  r = run({kExe, "compare", dir.file("whole.json"), dir.file("merged.json")});
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("PASS"), std::string::npos) << r.output;
  r = run(concat({kExe, "probes", in, "-o", dir.file("other.json"), "--seed", "7"}, opts));
  ASSERT_EQ(r.status, 0) << r.output;
  r = run({kExe, "compare", dir.file("whole.json"), dir.file("other.json")});
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("FAIL"), std::string::npos) << r.output;
  r = run({kExe, "compare", dir.file("whole.json"), dir.file("other.json"), "--format", "json", "--max-abs", "10", "--rms", "10"});
  EXPECT_EQ(r.status, 0) << r.output;
  const nlohmann::json cj = nlohmann::json::parse(r.output.substr(0, r.output.rfind('}') + 1));
  EXPECT_EQ(cj["pass"], true);
  EXPECT_GT(cj["maxAbs"].get<double>(), 0.0);
  // A missing shard, or shards of other settings, are refused naming them; nothing written.
  r = run({kExe, "merge", dir.file("m2.json"), dir.file("s0.json"), dir.file("s2.json")});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("shard 1 of 3 is missing"), std::string::npos) << r.output;
  r = run(concat(concat({kExe, "probes", in, "-o", dir.file("t1.json")}, opts), {"--shard", "1/3", "--seed", "7"}));
  ASSERT_EQ(r.status, 0) << r.output;
  r = run({kExe, "merge", dir.file("m2.json"), dir.file("s0.json"), dir.file("t1.json"), dir.file("s2.json")});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("samples or seed differ"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("m2.json")));
}

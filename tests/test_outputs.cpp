// Outputs for CI: sharded bakes and merge (byte-identical to one bake), compare and info, and the goldens.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <functional>
#include <limits>
#include <filesystem>
#include <set>
#include <thread>
#include <nlohmann/json.hpp>

#include "prt/app/compare.h"
#include "prt/files/output.h"
#include "prt/app/pipeline.h"
#include "prt/app/shard.h"
#include "test_util.h"

using testutil::commandLine;
using testutil::concat;
using testutil::run;

namespace {
using testutil::kAssets;
using testutil::kExe;
const std::string kGoldens = PRTBAKE_GOLDENS;

std::vector<std::string> bundledAssets() { return testutil::gltfFilesIn(kAssets); }

// The manifest without its stats.seconds line (the only field that differs between identical bakes).
std::string withoutSeconds(const std::string& manifestPath) {
  std::istringstream in(testutil::readAll(manifestPath));
  std::string line, out;
  while (std::getline(in, line))
    if (line.find("\"seconds\"") == std::string::npos) out += line + "\n";
  return out;
}

// The environment of a command run under strace: ASAN_OPTIONS with detect_leaks=0 added (LeakSanitizer
// cannot run under ptrace: off for the traced process of the sanitizer build).
testutil::RunOptions withoutLeakCheck() {
  const char* asan = std::getenv("ASAN_OPTIONS");
  testutil::RunOptions o;
  o.env = {"ASAN_OPTIONS=" + (asan && *asan ? std::string(asan) + ":" : std::string()) + "detect_leaks=0"};
  return o;
}
}  // namespace

TEST(Shard, RangesCoverTheVerticesOnceAndAreBalanced) {
  for (size_t v : {0u, 1u, 5u, 7u, 1000u, 1201u}) {
    for (int n : {1, 2, 3, 7, 64}) {
      size_t next = 0, lo = SIZE_MAX, hi = 0;
      for (int i = 0; i < n; ++i) {
        const prt::VertexRange r = prt::shardRange(v, i, n);
        EXPECT_EQ(r.first, next) << v << " " << i << "/" << n;
        next += r.count;
        lo = std::min(lo, r.count);
        hi = std::max(hi, r.count);
      }
      EXPECT_EQ(next, v);
      EXPECT_LE(hi - lo, 1u) << v << " vertices in " << n << " shards";
    }
  }
  EXPECT_EQ(prt::shardRange(10, 3, 3).count, 0u);  // invalid: empty
}

TEST(Shard, ParsesIndexOverCount) {
  int i = -1, n = -1;
  std::string error;
  EXPECT_TRUE(prt::parseShard("0/1", &i, &n, &error));
  EXPECT_TRUE(prt::parseShard("3/4", &i, &n, &error));
  EXPECT_EQ(i, 3);
  EXPECT_EQ(n, 4);
  for (const char* bad : {"", "4/4", "1", "/2", "1/", "-1/2", "1/0", "a/b", "1/2/3", " 1/2"}) {
    EXPECT_FALSE(prt::parseShard(bad, &i, &n, &error)) << bad;
    EXPECT_NE(error.find("I/N"), std::string::npos);
  }
}

TEST(Shard, MergedShardsAreByteIdenticalToOneBake) {
  size_t filled = 0;  // the default fit fills buried vertices from their edges: shard-local too (buried.h)
  for (const std::string& asset : bundledAssets()) {
    SCOPED_TRACE(asset);
    testutil::TempDir dir;
    const auto full = testutil::bakeFileShard(asset, dir.file("full.json"), 32);
    ASSERT_TRUE(full.ok) << full.error;
    filled += full.bake.filledVertices;
    for (int n : {2, 5}) {
      std::vector<std::string> shards;
      for (int i = n - 1; i >= 0; --i) {  // any order
        const std::string s = dir.file("s" + std::to_string(i) + "of" + std::to_string(n) + ".json");
        const auto r = testutil::bakeFileShard(asset, s, 32, i, n);
        ASSERT_TRUE(r.ok) << r.error;
        EXPECT_EQ(r.bake.vertices, prt::shardRange(full.bake.vertices, i, n).count);
        prt::StoredBake f;
        std::string error;
        ASSERT_TRUE(prt::readBake(s, &f, &error)) << error;
        EXPECT_TRUE(f.sharded);
        EXPECT_EQ(f.shard.index, i);
        EXPECT_EQ(f.shard.count, n);
        EXPECT_EQ(f.shard.sceneVertices, full.bake.vertices);
        shards.push_back(s);
      }
      const std::string merged = dir.file("merged" + std::to_string(n) + ".json");
      std::string error;
      ASSERT_EQ(prt::mergeShards(merged, shards, &error), prt::MergeStatus::Ok) << error;
      EXPECT_EQ(testutil::readAll(prt::bufferPathFor(merged)), testutil::readAll(dir.file("full.bin")));
      // The manifests differ only in buffer.uri (the file's own name) and stats.seconds.
      std::string a = withoutSeconds(merged), b = withoutSeconds(dir.file("full.json"));
      const std::string uri = "merged" + std::to_string(n) + ".bin";
      a.replace(a.find(uri), uri.size(), "full.bin");
      EXPECT_EQ(a, b);
    }
  }
  EXPECT_GT(filled, 0u);
}

TEST(Shard, CliShardsAndMerge) {
  testutil::TempDir dir;
  const std::string asset = kAssets + "/instanced.gltf";
  const std::vector<std::string> base = {kExe, "bake", asset, "--samples", "16", "--quiet"};
  ASSERT_EQ(run(concat(base, {"-o", dir.file("full.json")})).status, 0);
  for (int i = 0; i < 3; ++i)
    ASSERT_EQ(run(concat(base, {"-o", dir.file("s" + std::to_string(i) + ".json"), "--shard", std::to_string(i) + "/3"})).status, 0);
  const std::string s0 = dir.file("s0.json"), s1 = dir.file("s1.json"), s2 = dir.file("s2.json");
  const std::vector<std::string> merge = {kExe, "merge", dir.file("m.json")};
  auto ok = run(concat(merge, {s0, s1, s2}));
  ASSERT_EQ(ok.status, 0) << ok.output;
  EXPECT_EQ(testutil::readAll(dir.file("m.bin")), testutil::readAll(dir.file("full.bin")));
  const std::string good = testutil::readAll(dir.file("m.json"));

  // Inconsistent shard sets: exit 2, a clear message, and the previous output untouched.
  ASSERT_EQ(run(concat(base, {"-o", dir.file("seed.json"), "--shard", "2/3", "--seed", "7"})).status, 0);
  ASSERT_EQ(run(concat(base, {"-o", dir.file("bands.json"), "--shard", "2/3", "--bands", "2"})).status, 0);
  ASSERT_EQ(run(concat(base, {"-o", dir.file("of4.json"), "--shard", "2/4"})).status, 0);
  ASSERT_EQ(
      run({kExe, "bake", kAssets + "/box_room.glb", "--samples", "16", "--quiet", "-o", dir.file("other.json"), "--shard", "2/3"}).status,
      0);
  const std::vector<std::pair<std::vector<std::string>, std::string>> bad = {
      {{s0, s1}, "missing shard(s) 2 of 3"},
      {{s0, s1, s1, s2}, "duplicate shard 1/3"},
      {{s0, s1, dir.file("seed.json")}, "seed 7 differs from 0"},
      {{s0, s1, dir.file("bands.json")}, "bands 2 differs from 3"},
      {{s0, s1, dir.file("of4.json")}, "shard count 4 differs from 3"},
      {{s0, s1, dir.file("other.json")}, "differs"},
      {{s0, s1, dir.file("full.json")}, "not a shard"},
      {{s0, s1, dir.file("nothing.json")}, "nothing.json: cannot open"},
  };
  for (const auto& [args, message] : bad) {
    auto r = run(concat(merge, args));
    EXPECT_EQ(r.status, 1) << commandLine(args) << "\n" << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << commandLine(args) << "\n" << r.output;
    EXPECT_EQ(testutil::readAll(dir.file("m.json")), good);
  }
  // Every setting that changes the coefficients must agree across the shards, and so must the geometry (the
  // scene digest covers the world matrices: the same meshes with one node moved are another bake).
  std::filesystem::create_directory(dir.file("moved"));
  {
    nlohmann::json moved = nlohmann::json::parse(testutil::readAll(asset));
    moved["nodes"][2]["translation"] = {-1.25, 0.0, 0.0};
    testutil::writeAll(dir.file("moved/instanced.gltf"), moved.dump());
  }
  const std::vector<std::pair<std::vector<std::string>, std::string>> settings = {
      {{"--samples", "8"}, "samples 8 differs from 16"},
      {{"--samples", "16", "--origin-offset", "0.001"}, "originOffset 0.001 differs from 1e-05"},
      {{"--samples", "16", "--sampler", "random"}, "sampler random differs from sobol"},
      {{"--samples", "16", "--coherent"}, "coherent true differs from false"},
      {{"--samples", "16", "--regularization", "0.01"}, "regularization 0.01 differs from 0"},
      {{"--samples", "16", "--projection", "standard"}, "projection standard differs from optimal"},
      {{"--samples", "16", "--frame", "world"}, "frame world differs from mesh"},
  };
  for (const auto& [flags, message] : settings) {
    ASSERT_EQ(run(concat({kExe, "bake", asset, "--quiet", "-o", dir.file("v.json"), "--shard", "2/3"}, flags)).status, 0)
        << commandLine(flags);
    auto r = run(concat(merge, {s0, s1, dir.file("v.json")}));
    EXPECT_EQ(r.status, 1) << commandLine(flags) << "\n" << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << commandLine(flags) << "\n" << r.output;
  }
  ASSERT_EQ(run({kExe, "bake", dir.file("moved/instanced.gltf"), "--samples", "16", "--quiet", "-o", dir.file("v.json"), "--shard", "2/3"})
                .status,
            0);
  auto moved = run(concat(merge, {s0, s1, dir.file("v.json")}));
  EXPECT_EQ(moved.status, 1) << moved.output;
  EXPECT_NE(moved.output.find("the input's geometry differs (shard.sceneDigest)"), std::string::npos) << moved.output;
  moved = run(concat(merge, {s0, s1, s2, "--gltf", dir.file("m.glb"), "--input", dir.file("moved/instanced.gltf")}));
  EXPECT_EQ(moved.status, 1) << moved.output;
  EXPECT_NE(moved.output.find("moved/instanced.gltf"), std::string::npos) << moved.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("m.glb")));
  EXPECT_EQ(testutil::readAll(dir.file("m.json")), good);
  auto badShard = run(concat(base, {"-o", dir.file("x.json"), "--shard", "3/3"}));
  EXPECT_EQ(badShard.status, 2) << badShard.output;
  EXPECT_NE(badShard.output.find("prtbake: error: --shard 3/3: expected I/N"), std::string::npos) << badShard.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("x.json")));
}

TEST(Compare, IdenticalPerturbedAndMismatchedBakes) {
  testutil::TempDir dir;
  const std::string asset = kAssets + "/instanced.gltf";
  const std::string a = dir.file("a.json"), b = dir.file("b.json");
  ASSERT_TRUE(testutil::bakeFileShard(asset, a, 16).ok);
  ASSERT_TRUE(testutil::bakeFileShard(asset, b, 16).ok);
  prt::StoredBake fa, fb;
  std::string error;
  ASSERT_TRUE(prt::readBake(a, &fa, &error) && prt::readBake(b, &fb, &error)) << error;
  prt::CompareSettings s;
  prt::CompareReport r = prt::compareBakes(fa, fb, s);
  EXPECT_TRUE(r.mismatch.empty());
  EXPECT_TRUE(r.withinTolerance);
  EXPECT_EQ(r.maxAbs, 0.0);
  EXPECT_EQ(r.rms, 0.0);
  EXPECT_TRUE(r.worst.empty());
  ASSERT_EQ(r.instances.size(), fa.result.instances.size());

  // Perturb one coefficient of vertex 700 (instance 1) and another of vertex 10.
  const size_t nc = size_t(fa.result.coefficientCount);
  fb.result.coefficients[700 * nc + 4] += 0.25f;
  fb.result.coefficients[10 * nc + 0] -= 0.001f;
  r = prt::compareBakes(fa, fb, s);
  EXPECT_FALSE(r.withinTolerance);
  EXPECT_NEAR(r.maxAbs, 0.25, 1e-6);
  ASSERT_EQ(r.worst.size(), 2u);
  EXPECT_EQ(r.worst[0].vertex, 700u);
  EXPECT_EQ(r.worst[0].instance, 1u);
  EXPECT_EQ(r.worst[0].localVertex, 700u - fa.result.instances[1].firstVertex);
  EXPECT_EQ(r.worst[0].coefficient, 4);
  EXPECT_EQ(r.worst[1].vertex, 10u);
  EXPECT_EQ(r.instances[0].maxAbs > 0, true);
  EXPECT_NEAR(r.instances[1].maxAbs, 0.25, 1e-6);
  EXPECT_EQ(r.instances[2].maxAbs, 0.0);
  const double values = double(fa.result.coefficients.size());
  EXPECT_NEAR(r.rms, std::sqrt((0.25 * 0.25 + 0.001 * 0.001) / values), 1e-6);
  s.maxAbs = 0.3;
  s.rms = 1.0;
  EXPECT_TRUE(prt::compareBakes(fa, fb, s).withinTolerance);
  fb.result.coefficients[3] = NAN;
  EXPECT_FALSE(prt::compareBakes(fa, fb, s).withinTolerance);
  // Each tolerance on its own fails the comparison (both must hold): one coefficient off by 2e-5 is past
  // the default max-abs 1e-5 but its RMS over the bake (2e-5 / sqrt(values), about 3e-8) is inside 1e-6;
  // 600 coefficients off by 5e-6 are inside max-abs and past RMS 1e-7.
  s = prt::CompareSettings();
  fb = fa;
  fb.result.coefficients[5] += 2e-5f;
  r = prt::compareBakes(fa, fb, s);
  EXPECT_GT(r.maxAbs, s.maxAbs);
  EXPECT_LT(r.rms, s.rms);
  EXPECT_FALSE(r.withinTolerance);
  fb = fa;
  for (size_t k = 0; k < 600; ++k) fb.result.coefficients[k * 7] += 5e-6f;
  s.rms = 1e-7;
  r = prt::compareBakes(fa, fb, s);
  EXPECT_LT(r.maxAbs, s.maxAbs);
  EXPECT_GT(r.rms, s.rms);
  EXPECT_FALSE(r.withinTolerance);
  s = prt::CompareSettings();
  s.maxAbs = 0.3;
  s.rms = 1.0;

  // Not comparable: different bands, frame, projection, instances.
  prt::StoredBake fc = fa;
  fc.settings.frame = prt::Frame::World;
  EXPECT_NE(prt::compareBakes(fa, fc, s).mismatch.find("different frame: mesh vs world"), std::string::npos);
  fc = fa;
  fc.settings.projection = prt::Projection::Standard;
  EXPECT_EQ(prt::compareBakes(fa, fc, s).mismatch, "different projection: optimal vs standard");
  fc = fa;
  fc.result.instances[1].node = 9;
  EXPECT_NE(prt::compareBakes(fa, fc, s).mismatch.find("instance 1"), std::string::npos);
  fc = fa;
  fc.settings.samples = 99;  // a different sample count is comparable, with a note
  EXPECT_FALSE(prt::compareBakes(fa, fc, s).notes.empty());
  EXPECT_TRUE(prt::compareBakes(fa, fc, s).mismatch.empty());
}

TEST(Compare, CliExitCodesAndJson) {
  testutil::TempDir dir;
  const std::string asset = kAssets + "/box_room.glb";
  const std::vector<std::string> base = {kExe, "bake", asset, "--quiet", "--samples", "16", "-o"};
  ASSERT_EQ(run(concat(base, {dir.file("a.json")})).status, 0);
  ASSERT_EQ(run(concat(base, {dir.file("b.json"), "--seed", "3"})).status, 0);
  ASSERT_EQ(run(concat(base, {dir.file("c.json"), "--bands", "2"})).status, 0);
  const std::vector<std::string> cmp = {kExe, "compare", dir.file("a.json")};
  auto same = run(concat(cmp, {dir.file("a.json")}));
  EXPECT_EQ(same.status, 0) << same.output;
  EXPECT_NE(same.output.find("PASS"), std::string::npos);
  auto diff = run(concat(cmp, {dir.file("b.json")}));  // another seed: a different estimate
  EXPECT_EQ(diff.status, 1) << diff.output;
  EXPECT_NE(diff.output.find("worst vertices"), std::string::npos);
  EXPECT_NE(diff.output.find("seed differs: 0 vs 3"), std::string::npos) << diff.output;
  EXPECT_EQ(run(concat(cmp, {dir.file("b.json"), "--max-abs", "100", "--rms", "100"})).status, 0);
  auto mismatch = run(concat(cmp, {dir.file("c.json")}));
  EXPECT_EQ(mismatch.status, 1);
  EXPECT_NE(mismatch.output.find("different bands: 3 vs 2"), std::string::npos) << mismatch.output;
  ASSERT_EQ(run(concat(base, {dir.file("s.json"), "--projection", "standard"})).status, 0);
  mismatch = run(concat(cmp, {dir.file("s.json")}));
  EXPECT_EQ(mismatch.status, 1);
  EXPECT_NE(mismatch.output.find("different projection: optimal vs standard"), std::string::npos) << mismatch.output;
  auto missing = run(concat(cmp, {dir.file("none.json")}));
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.output.find("none.json: cannot open"), std::string::npos) << missing.output;

  testutil::RunOptions stdoutOnly;  // the JSON alone: the report's notes on stderr are dropped
  stdoutOnly.discardStderr = true;
  auto js = run(concat(cmp, {dir.file("b.json"), "--format", "json", "--worst", "3"}), stdoutOnly);
  EXPECT_EQ(js.status, 1);
  const nlohmann::json j = nlohmann::json::parse(js.output);
  EXPECT_EQ(j["comparable"], true);
  EXPECT_EQ(j["pass"], false);
  EXPECT_GT(j["maxAbs"].get<double>(), 0.0);
  EXPECT_EQ(j["worstVertices"].size(), 3u);
  EXPECT_EQ(j["instances"].size(), 2u);
}

TEST(Info, SummarisesABakeAndAShard) {
  testutil::TempDir dir;
  const std::string asset = kAssets + "/instanced.gltf";
  ASSERT_TRUE(testutil::bakeFileShard(asset, dir.file("a.json"), 16).ok);
  auto r = run({kExe, "info", dir.file("a.json")});
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* s : {"instanced.gltf", "3 instances", "1201 vertices", "9 coefficients", "condon-shortley", "projection optimal",
                        "frame mesh", "samples 16"})
    EXPECT_NE(r.output.find(s), std::string::npos) << s << "\n" << r.output;
  ASSERT_TRUE(testutil::bakeFileShard(asset, dir.file("s.json"), 16, 1, 2).ok);
  auto s = run({kExe, "info", dir.file("s.json")});
  EXPECT_EQ(s.status, 0);
  EXPECT_NE(s.output.find("shard:        1/2"), std::string::npos) << s.output;
  EXPECT_EQ(run({kExe, "info", dir.file("none.json")}).status, 1);
}

// The goldens (tests/goldens, regenerated by tools/update_goldens.sh): a fresh bake with each golden's own
// settings must match it within the default compare tolerance. Bakes are deterministic, so any difference
// means the sampler, the tracer or the method changed.
TEST(Goldens, FreshBakesMatchTheGoldens) {
  std::set<std::string> covered;
  for (const auto& e : std::filesystem::directory_iterator(kGoldens)) {
    if (e.path().extension() != ".json") continue;
    SCOPED_TRACE(e.path().string());
    prt::StoredBake golden;
    std::string error;
    ASSERT_TRUE(prt::readBake(e.path().string(), &golden, &error)) << error;
    prt::PipelineOptions o;
    o.input = kAssets + "/" + golden.input;
    testutil::TempDir dir;
    o.output = dir.file("fresh.json");
    o.settings = golden.settings;  // the stored bake as it is: every setting it records
    const auto r = prt::runBakePipeline(o);
    ASSERT_TRUE(r.ok) << r.error;
    // The project's own samples are clean: nothing to warn about (the sphere had two unused pole vertices).
    EXPECT_EQ(r.warnings, std::vector<std::string>()) << golden.input;
    EXPECT_EQ(r.bake.unbakeableVertices, 0u) << golden.input;
    prt::StoredBake fresh;
    ASSERT_TRUE(prt::readBake(o.output, &fresh, &error)) << error;
    const prt::CompareSettings tolerance;  // the CLI's defaults
    const prt::CompareReport rep = prt::compareBakes(golden, fresh, tolerance);
    EXPECT_TRUE(rep.mismatch.empty()) << rep.mismatch;
    EXPECT_TRUE(rep.withinTolerance) << prt::compareText(rep, tolerance, e.path().string(), "fresh bake")
                                     << "if the change is intended, regenerate with tools/update_goldens.sh";
    covered.insert(golden.input);
  }
  for (const std::string& a : bundledAssets())
    EXPECT_TRUE(covered.count(std::filesystem::path(a).filename().string())) << a << " has no golden";
}

TEST(Shard, MergeWritesTheSameBakedGltfAsOneBake) {
  testutil::TempDir dir;
  const std::string asset = kAssets + "/instanced.gltf";
  const std::vector<std::string> base = {kExe, "bake", asset, "--samples", "16", "--quiet"};
  ASSERT_EQ(run(concat(base, {"-o", dir.file("full.json"), "--gltf", dir.file("full.glb")})).status, 0);
  for (int i = 0; i < 2; ++i)
    ASSERT_EQ(run(concat(base, {"-o", dir.file("s" + std::to_string(i) + ".json"), "--shard", std::to_string(i) + "/2"})).status, 0);
  const std::vector<std::string> merge = {kExe, "merge", dir.file("m.json"), dir.file("s1.json"), dir.file("s0.json")};
  auto ok = run(concat(merge, {"--gltf", dir.file("m.glb"), "--input", asset}));
  ASSERT_EQ(ok.status, 0) << ok.output;
  EXPECT_EQ(testutil::readAll(dir.file("m.glb")), testutil::readAll(dir.file("full.glb")));
  EXPECT_EQ(testutil::readAll(dir.file("m.bin")), testutil::readAll(dir.file("full.bin")));
  const std::string good = testutil::readAll(dir.file("m.json"));

  auto noInput = run(concat(merge, {"--gltf", dir.file("m2.glb")}));
  EXPECT_EQ(noInput.status, 2);
  EXPECT_NE(noInput.output.find("--input"), std::string::npos) << noInput.output;
  auto wrong = run(concat(merge, {"--gltf", dir.file("m2.glb"), "--input", kAssets + "/box_room.glb"}));
  EXPECT_EQ(wrong.status, 1);
  EXPECT_NE(wrong.output.find("box_room.glb: not the input of the shards"), std::string::npos) << wrong.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("m2.glb")));
  EXPECT_EQ(testutil::readAll(dir.file("m.json")), good);
}

TEST(Cli, HelpListsTheOutputCommands) {
  const auto h = run({kExe, "--help"});
  EXPECT_EQ(h.status, 0);
  for (const char* c : {"compare", "info", "merge"}) EXPECT_NE(h.output.find(c), std::string::npos) << c;
  const auto b = run({kExe, "bake", "--help"});
  for (const char* o : {"--gltf", "--shard"}) EXPECT_NE(b.output.find(o), std::string::npos) << o;
  const auto m = run({kExe, "merge", "--help"});
  for (const char* o : {"--gltf", "--input"}) EXPECT_NE(m.output.find(o), std::string::npos) << o;
  const auto c = run({kExe, "compare", "--help"});
  for (const char* o : {"--max-abs", "--rms", "--format", "--worst"}) EXPECT_NE(c.output.find(o), std::string::npos) << o;
}

// A .gltf whose buffer is the very common NAME.bin beside it: `bake NAME.gltf -o NAME.json` would write the
// coefficients over its own input. Refused, as is any output that is one of the files read.
TEST(Outputs, NeverOverwriteTheirInputs) {
  testutil::TempDir dir;
  // sphere_on_plane with its buffer moved out beside it, as scene.gltf + scene.bin (the baked glTF writer
  // gives a .glb; a .gltf with an external buffer is written by hand from its content).
  const std::string glb = kAssets + "/sphere_on_plane.glb";
  const std::string data = testutil::readAll(glb);
  uint32_t jsonLength;
  std::memcpy(&jsonLength, data.data() + 12, 4);
  nlohmann::json j = nlohmann::json::parse(data.substr(20, jsonLength));
  uint32_t binLength;
  std::memcpy(&binLength, data.data() + 20 + jsonLength, 4);
  const std::string bin = data.substr(20 + jsonLength + 8, binLength);
  j["buffers"][0]["uri"] = "scene.bin";
  j["buffers"][0]["byteLength"] = bin.size();
  testutil::writeAll(dir.file("scene.gltf"), j.dump());
  testutil::writeAll(dir.file("scene.bin"), bin);
  ASSERT_TRUE(testutil::bakeFileShard(dir.file("scene.gltf"), dir.file("ok.json"), 4).ok);

  // status: 2 where the command line names the file as input and as output, 1 where the input refers to it.
  const auto check = [&](const std::vector<std::string>& args, const std::string& message, int status) {
    SCOPED_TRACE(commandLine(args));
    const std::string before = testutil::readAll(dir.file("scene.bin")) + testutil::readAll(dir.file("scene.gltf"));
    const auto r = run(concat(concat({kExe}, args), {"--samples", "4", "--quiet"}));
    EXPECT_EQ(r.status, status) << r.output;
    EXPECT_NE(r.output.find("prtbake: error: " + message), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("refusing to overwrite it"), std::string::npos) << r.output;
    EXPECT_EQ(testutil::readAll(dir.file("scene.bin")) + testutil::readAll(dir.file("scene.gltf")), before);
  };
  const std::string in = dir.file("scene.gltf");
  check({"bake", in, "-o", dir.file("scene.json")}, dir.file("scene.bin") + ": is one of the files this command reads",
        1);  // OUT.bin = its buffer
  check({"bake", in, "-o", dir.file("scene.gltf")}, in + ": is one of the files this command reads", 2);
  check({"bake", in, "-o", dir.file("o.json"), "--gltf", in}, in + ": is one of the files this command reads", 2);
  // The same file by another name (a hard link) is the same file.
  std::filesystem::create_hard_link(dir.file("scene.bin"), dir.file("link.bin"));
  check({"bake", in, "-o", dir.file("link.json")},
        dir.file("link.bin") + ": is one of the files this command reads (" + dir.file("scene.bin") + ")", 1);
  // A merge may not write over one of its shards.
  ASSERT_TRUE(testutil::bakeFileShard(dir.file("scene.gltf"), dir.file("s0.json"), 4, 0, 2).ok);
  ASSERT_TRUE(testutil::bakeFileShard(dir.file("scene.gltf"), dir.file("s1.json"), 4, 1, 2).ok);
  const std::string s0 = testutil::readAll(dir.file("s0.json")), b0 = testutil::readAll(dir.file("s0.bin"));
  const auto m = run({kExe, "merge", dir.file("s0.json"), dir.file("s0.json"), dir.file("s1.json")});
  EXPECT_EQ(m.status, 2);
  EXPECT_NE(m.output.find("s0.json: is one of the files this command reads"), std::string::npos) << m.output;
  EXPECT_EQ(testutil::readAll(dir.file("s0.json")), s0);
  EXPECT_EQ(testutil::readAll(dir.file("s0.bin")), b0);
  // Nor over a file of the input it loads for --gltf: `merge scene.json ... --input scene.gltf` would write
  // scene.bin, the input's own buffer.
  const std::string before = testutil::readAll(dir.file("scene.bin"));
  const auto g =
      run({kExe, "merge", dir.file("scene.json"), dir.file("s0.json"), dir.file("s1.json"), "--gltf", dir.file("m.glb"), "--input", in});
  EXPECT_EQ(g.status, 1);
  EXPECT_NE(g.output.find("scene.bin: is one of the files this command reads"), std::string::npos) << g.output;
  EXPECT_EQ(testutil::readAll(dir.file("scene.bin")), before);
  EXPECT_FALSE(std::filesystem::exists(dir.file("m.glb")));
}

// A destination that is a directory fails the whole write before anything is renamed: the previous
// OUT.json/OUT.bin stay byte for byte (before, OUT.bin was already replaced when the rename of the
// baked glTF failed, leaving a mismatched pair) and nothing is left behind.
TEST(Outputs, ADirectoryInTheWayChangesNothing) {
  testutil::TempDir dir;
  const std::vector<std::string> base = {kExe, "bake", kAssets + "/torus_knot.glb", "--samples", "4", "--quiet"};
  ASSERT_EQ(run(concat(base, {"-o", dir.file("o.json")})).status, 0);
  const std::string manifest = testutil::readAll(dir.file("o.json")), buffer = testutil::readAll(dir.file("o.bin"));
  std::filesystem::create_directory(dir.file("o.glb"));
  auto r = run(concat(base, {"-o", dir.file("o.json"), "--gltf", dir.file("o.glb"), "--seed", "1"}));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("prtbake: error: " + dir.file("o.glb") + ": cannot write the output: it is a directory"), std::string::npos)
      << r.output;
  EXPECT_EQ(testutil::readAll(dir.file("o.json")), manifest);
  EXPECT_EQ(testutil::readAll(dir.file("o.bin")), buffer);
  std::filesystem::create_directory(dir.file("adir"));
  r = run(concat(base, {"-o", dir.file("adir")}));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("prtbake: error: " + dir.file("adir") + ": cannot write the output: it is a directory"), std::string::npos)
      << r.output;
  r = run(concat(base, {"-o", ""}));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("prtbake: error: -o: empty file name"), std::string::npos) << r.output;
  // The bake finds these before it starts (outputsWritableProblem); the write checks again, for a directory
  // made while the bake ran: here the second of two files, with the first file's previous content kept.
  testutil::writeAll(dir.file("first.bin"), "previous");
  const std::string data = "new";
  std::string error;
  EXPECT_FALSE(
      prt::writeFilesAtomically({prt::FileContent(dir.file("first.bin"), data), prt::FileContent(dir.file("adir"), data)}, &error));
  EXPECT_NE(error.find("adir: cannot write the output: it is a directory"), std::string::npos) << error;
  EXPECT_EQ(testutil::readAll(dir.file("first.bin")), "previous");
  std::filesystem::remove(dir.file("first.bin"));
  std::set<std::string> names = testutil::fileNames(dir.path);
  EXPECT_EQ(names, (std::set<std::string>{"o.json", "o.bin", "o.glb", "adir"}));
  // The previous output is replaced (hard-linked aside, then dropped) and nothing else is left.
  ASSERT_EQ(run(concat(base, {"-o", dir.file("o.json"), "--seed", "2"})).status, 0);
  EXPECT_NE(testutil::readAll(dir.file("o.bin")), buffer);
  names = testutil::fileNames(dir.path);
  EXPECT_EQ(names, (std::set<std::string>{"o.json", "o.bin", "o.glb", "adir"}));
}

// Sizes in a manifest that would wrap 64 bits (info then looped for ever, compare and merge crashed).
TEST(Outputs, ManifestsWithAbsurdCountsAreRefused) {
  testutil::TempDir dir;
  ASSERT_TRUE(testutil::bakeFileShard(kAssets + "/box_room.glb", dir.file("good.json"), 4).ok);
  const nlohmann::json good = nlohmann::json::parse(testutil::readAll(dir.file("good.json")));
  auto variant = [&](const std::string& name, auto&& damage) {
    nlohmann::json j = good;
    damage(j);
    testutil::writeAll(dir.file(name), j.dump());
    return dir.file(name);
  };
  const std::vector<std::pair<std::string, std::string>> cases = {
      {variant("wrap.json",
               [](nlohmann::json& j) {
                 j["instances"][0]["vertexCount"] = uint64_t(1) << 62;
                 j["stats"]["vertices"] = uint64_t(1) << 62;
                 j["buffer"]["byteLength"] = 0;
               }),
       "instances[0].vertexCount 4611686018427387904 is not an integer in [0, 281474976710656]"},
      {variant("sum.json",
               [](nlohmann::json& j) {
                 j["instances"] = nlohmann::json::array();
                 for (int k = 0; k < 3; ++k)
                   j["instances"].push_back({{"node", 0},
                                             {"mesh", 0},
                                             {"primitive", 0},
                                             {"firstVertex", (uint64_t(1) << 47) * uint64_t(k)},
                                             {"vertexCount", uint64_t(1) << 47}});
               }),
       "add up to more than 2^48"},
      {variant("dir.json", [](nlohmann::json& j) { j["buffer"]["uri"] = "."; }), "is not a file"},
  };
  for (const auto& [path, message] : cases) {
    for (const std::vector<std::string>& cmd :
         std::vector<std::vector<std::string>>{{"info", path}, {"compare", path, dir.file("good.json")}}) {
      const auto r = run(concat({"timeout", "20", kExe}, cmd));
      EXPECT_EQ(r.status, 1) << commandLine(cmd) << "\n" << r.output;
      EXPECT_NE(r.output.find(message), std::string::npos) << commandLine(cmd) << "\n" << r.output;
    }
  }
  const auto r = run({kExe, "info", dir.path.string()});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("is a directory"), std::string::npos) << r.output;
}

// Manifest fields of the wrong JSON type or outside what this version writes are refused, naming the field:
// before, nlohmann's conversions read bands true as 1, 3.9 as 3 and 2^32 + 3 as 3, seed -1 as 2^64 - 1,
// and unknown projections, frames and channel counts were carried on (merge wrote "projection": "Standard"
// as optimal and a 2-channel shard as a corrupt 1-channel bake, exit 0); a NUL in buffer.uri cut the name
// short, a NaN in the buffer made `error` report a difference of 0, and a FIFO as the manifest hung.
TEST(Outputs, ManifestFieldsOfTheWrongTypeOrValueAreRefused) {
  testutil::TempDir dir;
  ASSERT_TRUE(testutil::bakeFileShard(kAssets + "/box_room.glb", dir.file("good.json"), 4).ok);
  const nlohmann::json good = nlohmann::json::parse(testutil::readAll(dir.file("good.json")));
  const std::string bin = testutil::readAll(dir.file("good.bin"));
  using nlohmann::json;
  const std::vector<std::pair<std::function<void(json&)>, std::string>> cases = {
      {[](json& j) { j["bands"] = true; }, "bands true is not an integer in [1, 8]"},
      {[](json& j) { j["bands"] = 3.9; }, "bands 3.9 is not an integer"},
      {[](json& j) { j["bands"] = (uint64_t(1) << 32) + 3; }, "bands 4294967299 is not an integer"},
      {[](json& j) { j["version"] = true; }, "version true is not an integer"},
      {[](json& j) { j["samples"] = -5; }, "samples -5 is not an integer in [1, 1048576]"},
      // The lower bounds of non-negative values (nlohmann stores them unsigned): bands 0 crashed info.
      {[](json& j) { j["bands"] = 0; }, "bands 0 is not an integer in [1, 8]"},
      {[](json& j) { j["samples"] = 0; }, "samples 0 is not an integer in [1, 1048576]"},
      {[](json& j) { j["channels"] = 0; }, "channels 0 is not an integer in [1, 3]"},
      {[](json& j) { j["coefficients"] = 0; }, "coefficients 0 is not an integer in [1, 64]"},
      {[](json& j) { j["originOffset"] = -3; }, "originOffset -3 is not a number >= 0"},
      {[](json& j) { j["seed"] = -1; }, "seed -1 is not an integer in [0, 18446744073709551615]"},
      {[](json& j) { j["instances"][0]["firstVertex"] = 0.5; }, "instances[0].firstVertex 0.5 is not an integer"},
      {[](json& j) { j["stats"]["vertices"] = 995.5; }, "stats.vertices 995.5 is not an integer"},
      {[](json& j) { j["stats"]["rays"] = 5; }, "stats.rays 5 is not stats.texelRays + stats.vertices x samples (995 x 4)"},
      {[](json& j) { j["buffer"]["byteLength"] = 35820.9; }, "buffer.byteLength 35820.9 is not an integer"},
      {[](json& j) { j["instances"] = json::object(); }, "instances is not an array"},
      {[](json& j) { j["warnings"] = "none"; }, "warnings is not an array of strings"},
      {[](json& j) { j["coherent"] = 0; }, "coherent 0 is not true or false"},
      {[](json& j) { j["channels"] = 2; }, "channels must be 1 or 3"},
      {[](json& j) { j["projection"] = "Standard"; }, "projection \"Standard\" is not \"optimal\" or \"standard\""},
      {[](json& j) { j["frame"] = "World"; }, "frame \"World\" is not \"mesh\" or \"world\""},
      {[](json& j) { j["quantity"] = "irradiance"; }, "quantity \"irradiance\" is not \"shadowed-diffuse-transfer\""},
      {[](json& j) { j["basis"]["phase"] = "none"; }, "basis.phase \"none\" is not \"condon-shortley\""},
      {[](json& j) { j.erase("stats"); }, "stats is missing"},
      {[](json& j) { j["quantity"] = "interreflected-diffuse-transfer"; },
       "quantity interreflected-diffuse-transfer and bounces 0 are inconsistent"},
      {[](json& j) {
         j["bounces"] = 2;
         j["albedo"] = {{"source", "material"}};
       },
       "quantity shadowed-diffuse-transfer and bounces 2 are inconsistent"},
      {[](json& j) { j["bounces"] = 17; }, "bounces 17 is not an integer in [0, 16]"},
      {[](json& j) { j["channels"] = 3; }, "3 channels without bounces"},
      {[](json& j) {
         j["quantity"] = "interreflected-diffuse-transfer";
         j["bounces"] = 1;
       },
       "albedo.source is missing"},
      {[](json& j) {
         j["quantity"] = "interreflected-diffuse-transfer";
         j["bounces"] = 1;
         j["albedo"] = {{"source", "material"}};
       },
       "bounces with the optimal projection"},
      {[](json& j) { j["buffer"]["uri"] = std::string("good.bin\0evil", 13); }, "buffer.uri must be a file name beside the manifest"},
  };
  for (size_t c = 0; c < cases.size(); ++c) {
    json j = good;
    cases[c].first(j);
    const std::string path = dir.file("m" + std::to_string(c) + ".json");
    testutil::writeAll(path, j.dump());
    for (const std::vector<std::string>& cmd : std::vector<std::vector<std::string>>{
             {"info", path}, {"compare", path, dir.file("good.json")}, {"merge", dir.file("merged.json"), path}}) {
      const auto r = run(concat({"timeout", "20", kExe}, cmd));
      EXPECT_EQ(r.status, 1) << commandLine(cmd) << "\n" << r.output;
      EXPECT_NE(r.output.find(path + ": "), std::string::npos) << commandLine(cmd) << "\n" << r.output;
      EXPECT_NE(r.output.find(cases[c].second), std::string::npos) << commandLine(cmd) << "\n" << r.output;
    }
  }
  EXPECT_FALSE(std::filesystem::exists(dir.file("merged.json")));
  // A NaN in the buffer: float 46 is vertex 5's coefficient 1 at 3 bands.
  std::string nan = bin;
  const float q = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&nan[46 * 4], &q, 4);
  std::filesystem::create_directory(dir.file("n"));
  testutil::writeAll(dir.file("n/good.json"), good.dump());
  testutil::writeAll(dir.file("n/good.bin"), nan);
  auto r = run({kExe, "info", dir.file("n/good.json")});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("holds a non-finite coefficient (nan at vertex 5, coefficient 1)"), std::string::npos) << r.output;
  // A FIFO as the manifest.
  ASSERT_EQ(::mkfifo(dir.file("fifo.json").c_str(), 0600), 0);
  r = run({"timeout", "20", kExe, "info", dir.file("fifo.json")});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("fifo.json: not a regular file"), std::string::npos) << r.output;
}

TEST(Shard, CountLimitsOneShardAndLongMissingLists) {
  testutil::TempDir dir;
  const std::vector<std::string> base = {kExe, "bake", kAssets + "/box_room.glb", "--samples", "4", "--quiet"};
  // --shard 0/1 (a one-completion indexed job) writes a shard that merges into the whole bake.
  ASSERT_EQ(run(concat(base, {"-o", dir.file("full.json")})).status, 0);
  ASSERT_EQ(run(concat(base, {"-o", dir.file("one.json"), "--shard", "0/1"})).status, 0);
  const auto m = run({kExe, "merge", dir.file("m.json"), dir.file("one.json")});
  ASSERT_EQ(m.status, 0) << m.output;
  EXPECT_EQ(testutil::readAll(dir.file("m.bin")), testutil::readAll(dir.file("full.bin")));
  // The shard count is bounded (a merge allocates per index), and a long list of missing shards is cut.
  auto r = run(concat(base, {"-o", dir.file("x.json"), "--shard", "0/" + std::to_string(prt::kMaxShards + 1)}));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("prtbake: error: --shard 0/65537: at most 65536 shards"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("x.json")));
  ASSERT_EQ(run(concat(base, {"-o", dir.file("s.json"), "--shard", "0/100"})).status, 0);
  r = run({kExe, "merge", dir.file("m.json"), dir.file("s.json")});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(
      r.output.find("missing shard(s) 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, ... (99 missing) of 100"),
      std::string::npos)
      << r.output;
  nlohmann::json j = nlohmann::json::parse(testutil::readAll(dir.file("s.json")));
  j["shard"]["count"] = 250000000;
  testutil::writeAll(dir.file("big.json"), j.dump());
  r = run({kExe, "merge", dir.file("m.json"), dir.file("big.json")});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("shard count 250000000 is over the limit of 65536"), std::string::npos) << r.output;
  EXPECT_EQ(testutil::readAll(dir.file("m.bin")), testutil::readAll(dir.file("full.bin")));
}

// A rename failing halfway, forced with strace's fault injection (strace is installed by tools/common.sh):
// OUT.bin is already replaced when the baked glTF's rename fails. It is put back from its hard-link copy;
// and if that fails too, the copy is kept and named in the message, never deleted.
TEST(Outputs, AFailedRenameRestoresOrKeepsThePreviousFiles) {
  testutil::TempDir dir;
  const std::vector<std::string> bake = {
      kExe, "bake", kAssets + "/box_room.glb", "-o", dir.file("o.json"), "--gltf", dir.file("o.glb"), "--samples", "4", "--quiet"};
  ASSERT_EQ(run(bake).status, 0);
  const std::string json = testutil::readAll(dir.file("o.json")), bin = testutil::readAll(dir.file("o.bin")),
                    glb = testutil::readAll(dir.file("o.glb"));
  auto names = [&] { return testutil::fileNames(dir.path); };
  // The bake with its renames failing from the `when`th on (strace's rename syscall numbering).
  const auto renamesFailing = [&](const std::string& when) {
    return concat({"strace", "-f", "-o", "/dev/null", "-e", "trace=rename", "-e", "inject=rename:error=EACCES:when=" + when},
                  concat(bake, {"--seed", "3"}));
  };
  // The second rename (o.glb, after o.bin) fails: o.bin is restored, nothing is left behind.
  auto r = run(renamesFailing("2"), withoutLeakCheck());
  ASSERT_EQ(r.output.find("strace:"), std::string::npos) << r.output;
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("o.glb: cannot rename the finished file into place (Permission denied)"), std::string::npos) << r.output;
  EXPECT_EQ(testutil::readAll(dir.file("o.json")), json);
  EXPECT_EQ(testutil::readAll(dir.file("o.bin")), bin);
  EXPECT_EQ(testutil::readAll(dir.file("o.glb")), glb);
  EXPECT_EQ(names(), (std::set<std::string>{"o.json", "o.bin", "o.glb"}));
  // Every rename from the second on fails, the restore too: the previous o.bin survives as o.bin.prev-PID.
  r = run(renamesFailing("2+"), withoutLeakCheck());
  EXPECT_EQ(r.status, 1) << r.output;
  const size_t at = r.output.find("kept as ");
  ASSERT_NE(at, std::string::npos) << r.output;
  const std::string kept = r.output.substr(at + 8, r.output.find(' ', at + 8) - at - 8);
  EXPECT_NE(kept.find("o.bin.prev-"), std::string::npos) << kept;
  EXPECT_EQ(testutil::readAll(kept), bin);
  EXPECT_EQ(testutil::readAll(dir.file("o.json")), json);
}

// An output that cannot be written (its folder missing or a file, the output a directory) is an error before
// the input is even read, so that a long bake does not run to fail at its end: here the input is broken,
// and the error is the output's. Exit status 1, as for a write that fails; nothing is written.
TEST(Outputs, AnUnwritableOutputFailsBeforeTheWork) {
  testutil::TempDir dir;
  testutil::writeAll(dir.file("broken.glb"), "not a glb");
  testutil::writeAll(dir.file("file"), "x");
  std::filesystem::create_directory(dir.file("o.glb"));
  const std::vector<std::string> bake = {kExe, "bake", dir.file("broken.glb"), "--quiet"};
  struct Case {
    std::vector<std::string> options;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"-o", dir.file("missing/o.json")},
       "missing/o.json: cannot write into the folder " + dir.file("missing/") + " (No such file or directory)"},
      {{"-o", dir.file("file/o.json")}, "file/o.json: cannot write into the folder " + dir.file("file/") + " (Not a directory)"},
      {{"-o", dir.file("o.json"), "--gltf", dir.file("missing/o.glb")}, "missing/o.glb: cannot write into the folder"},
      {{"-o", dir.file("o.json"), "--gltf", dir.file("o.glb")}, "o.glb: cannot write the output: it is a directory"},
  };
  for (const Case& c : cases) {
    const auto r = run(concat(bake, c.options));
    EXPECT_EQ(r.status, 1) << commandLine(c.options);
    EXPECT_NE(r.output.find(c.message), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("broken.glb"), std::string::npos) << r.output;
  }
  // The check uses the effective ids and capabilities, as the write does: a process of another user with
  // CAP_DAC_OVERRIDE may write into root's folder (access(2), which uses the real ones, refused it).
  // (Only where the tests run as root, setpriv can switch to nobody, and nobody can run the baker and read the
  // asset: a checkout in a private folder cannot be.)
  const std::vector<std::string> nobody = {"setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"};
  std::filesystem::permissions(dir.path, std::filesystem::perms::owner_all | std::filesystem::perms::group_read |
                                             std::filesystem::perms::group_exec | std::filesystem::perms::others_read |
                                             std::filesystem::perms::others_exec);
  if (::geteuid() == 0 && run(concat(nobody, {"test", "-x", kExe, "-a", "-r", kAssets + "/box_room.glb"})).status == 0) {
    std::filesystem::create_directory(dir.file("rootonly"));
    const std::vector<std::string> args = {kExe,      "bake", kAssets + "/box_room.glb",  "--samples", "4",
                                           "--quiet", "-o",   dir.file("rootonly/n.json")};
    auto x = run(concat(nobody, args));
    EXPECT_EQ(x.status, 1);
    EXPECT_NE(x.output.find("rootonly/n.json: cannot write into the folder " + dir.file("rootonly/") + " (Permission denied)"),
              std::string::npos)
        << x.output;
    x = run(concat(concat(nobody, {"--inh-caps=+dac_override", "--ambient-caps=+dac_override"}), args));
    EXPECT_EQ(x.status, 0) << x.output;
    EXPECT_TRUE(std::filesystem::exists(dir.file("rootonly/n.bin")));
    std::filesystem::remove_all(dir.file("rootonly"));
  }
  // render, merge, light and sky too, before they read or make anything (light's input is the broken file).
  for (const std::vector<std::string>& cmd : std::vector<std::vector<std::string>>{
           {"light", dir.file("broken.glb"), "-o", dir.file("missing/l.json")}, {"sky", "-o", dir.file("missing/s.exr")}}) {
    const auto x = run(concat({kExe}, cmd));
    EXPECT_EQ(x.status, 1) << commandLine(cmd);
    EXPECT_NE(x.output.find(": cannot write into the folder " + dir.file("missing/")), std::string::npos) << x.output;
  }
  auto r = run({kExe, "render", dir.file("none.json"), "--scene", dir.file("broken.glb"), "--show", "ao", "-o", dir.file("missing/i.png")});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("missing/i.png: cannot write into the folder"), std::string::npos) << r.output;
  ASSERT_EQ(run({kExe, "bake", kAssets + "/box_room.glb", "--samples", "4", "--quiet", "--shard", "0/1", "-o", dir.file("s.json")}).status,
            0);
  r = run({kExe, "merge", dir.file("missing/m.json"), dir.file("s.json")});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("missing/m.json: cannot write into the folder"), std::string::npos) << r.output;
  // Merge's outputs named twice: refused before the shards are read (here a broken one), as bake refuses them.
  r = run({kExe, "merge", dir.file("o2.glb"), dir.file("broken.glb"), "--gltf", dir.file("o2.glb"), "--input", kAssets + "/box_room.glb"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("o2.glb: two outputs would be written to this one file"), std::string::npos) << r.output;
  // Where the effective-id check is unavailable (a kernel before faccessat2, or a seccomp filter refusing it:
  // strace's fault injection), creating a file decides: a writable folder is not refused.
  const auto faccessat2Failing = [&](const std::string& error) {
    return std::vector<std::string>{"strace",
                                    "-f",
                                    "-o",
                                    "/dev/null",
                                    "-e",
                                    "trace=faccessat2",
                                    "-e",
                                    "inject=faccessat2:error=" + error,
                                    kExe,
                                    "bake",
                                    kAssets + "/box_room.glb",
                                    "--samples",
                                    "4",
                                    "--quiet",
                                    "-o",
                                    dir.file("probe/p.json")};
  };
  r = run(faccessat2Failing("EPERM"), withoutLeakCheck());
  EXPECT_EQ(r.status, 1);  // the folder is missing: that is still found
  EXPECT_NE(r.output.find("probe/p.json: cannot write into the folder"), std::string::npos) << r.output;
  std::filesystem::create_directory(dir.file("probe"));
  for (const char* e : {"EPERM", "ENOSYS", "EACCES"}) {
    r = run(faccessat2Failing(e), withoutLeakCheck());
    EXPECT_EQ(r.status, 0) << e << ": " << r.output;
  }
  std::set<std::string> probed = testutil::fileNames(dir.file("probe"));
  EXPECT_EQ(probed, (std::set<std::string>{"p.json", "p.bin"}));
  std::filesystem::remove_all(dir.file("probe"));
  std::set<std::string> names = testutil::fileNames(dir.path);
  EXPECT_EQ(names, (std::set<std::string>{"broken.glb", "file", "o.glb", "s.json", "s.bin"}));
}

// A stale backup in the way (a file named as this process's backup of o.bin, as a killed writer of the same
// pid leaves it): the real backup replaces it (it is what a failed rename would restore), and the write
// removes it with the other backups. (The file is made between the baker's fork and its exec: exec keeps the pid.)
TEST(Outputs, AStaleBackupIsReplacedNotTrusted) {
  testutil::TempDir dir;
  const std::vector<std::string> bake = {
      kExe, "bake", kAssets + "/box_room.glb", "-o", dir.file("o.json"), "--gltf", dir.file("o.glb"), "--samples", "4", "--quiet"};
  ASSERT_EQ(run(bake).status, 0);
  const std::string bin = testutil::readAll(dir.file("o.bin"));
  // run(command) with the stale file BUFFER.prev-PID made first, PID the command's own.
  auto withStale = [&](const std::vector<std::string>& command, const std::string& buffer) {
    testutil::RunOptions o;
    o.beforeExec = [&](pid_t pid) {
      const std::string stale = buffer + ".prev-" + std::to_string(pid);
      testutil::writeAll(stale, "stale\n");
      EXPECT_TRUE(std::filesystem::exists(stale));
    };
    return run(command, o);
  };
  const auto r = withStale(concat(bake, {"--seed", "3"}), dir.file("o.bin"));
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(testutil::readAll(dir.file("o.bin")), bin);
  // And when there is no previous output to back up (a new output name): the stale file goes too.
  EXPECT_EQ(
      withStale({kExe, "bake", kAssets + "/box_room.glb", "-o", dir.file("n.json"), "--samples", "4", "--quiet"}, dir.file("n.bin")).status,
      0);
  std::set<std::string> names = testutil::fileNames(dir.path);
  EXPECT_EQ(names, (std::set<std::string>{"o.json", "o.bin", "o.glb", "n.json", "n.bin"}));
}

// Two bakes writing one output at once: the first is held for 3 s between its two renames (strace's delay
// injection), the second bakes and writes in that time. The renames are serialised (a flock on the
// output's folder), so the result is one complete bake, the second's; before, it was the second's OUT.bin
// with the first's OUT.json, which info and compare accept.
TEST(Outputs, ConcurrentWritersLeaveOneCompleteBake) {
  testutil::TempDir dir;
  const std::vector<std::string> bake = {kExe, "bake", kAssets + "/box_room.glb", "--samples", "4", "--quiet"};
  ASSERT_EQ(run(concat(bake, {"-o", dir.file("ref1.json"), "--seed", "1"})).status, 0);
  ASSERT_EQ(run(concat(bake, {"-o", dir.file("ref2.json"), "--seed", "2"})).status, 0);
  const std::string out = dir.file("o.json");
  // The second writer starts once the first has renamed its OUT.bin (and sleeps 3 s in that rename's exit),
  // so the order does not depend on how fast either starts.
  testutil::Started first =
      testutil::start(concat({"strace", "-f", "-o", "/dev/null", "-e", "trace=rename", "-e", "inject=rename:delay_exit=3000000:when=1"},
                             concat(bake, {"-o", out, "--seed", "1"})),
                      withoutLeakCheck());
  for (int i = 0; i < 400 && !std::filesystem::exists(dir.file("o.bin")); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const auto second = run(concat(bake, {"-o", out, "--seed", "2"}));
  const auto r = testutil::finish(first);
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_EQ(second.status, 0) << second.output;
  const nlohmann::json j = nlohmann::json::parse(testutil::readAll(dir.file("o.json")));
  const std::string bin = testutil::readAll(dir.file("o.bin"));
  const std::string ref = testutil::readAll(dir.file(j["seed"] == 1 ? "ref1.bin" : "ref2.bin"));
  EXPECT_EQ(bin, ref) << "o.json has seed " << j["seed"] << " but o.bin is the other bake's";
  EXPECT_EQ(j["seed"], 2) << "the second writer waits for the first and replaces its set";
}

// Output names up to the file system's limit on a name (NAME_MAX, 255 bytes): the temporaries, and the
// previous files' links beside them, are cut short to fit. Before, NAME.tmp-PID passed the limit and a bake
// to a 255-byte name failed ("File name too long"); an image's .NAME.tmpN.EXT did too.
TEST(Outputs, NamesUpToTheFileSystemLimitAreWritten) {
  testutil::TempDir dir;
  const std::string stem(250, 'n');
  const std::string json = dir.file(stem + ".json"), bin = dir.file(stem + ".bin");  // 255 and 254 bytes
  const std::vector<std::string> bake = {kExe, "bake", kAssets + "/box_room.glb", "-o", json, "--samples", "4", "--quiet"};
  auto r = run(bake);
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string first = testutil::readAll(bin);
  // A re-bake replaces both (its backup links are cut short too) and leaves nothing else behind.
  r = run(concat(bake, {"--seed", "3"}));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(testutil::readAll(bin), first);
  EXPECT_EQ(testutil::readAll(bin).size(), first.size());
  const std::string png = dir.file(std::string(251, 'p') + ".png");
  r = run({kExe, "render", json, "--scene", kAssets + "/box_room.glb", "--width", "8", "--height", "8", "--show", "ao", "-o", png});
  ASSERT_EQ(r.status, 0) << r.output;
  std::set<std::string> names = testutil::fileNames(dir.path);
  EXPECT_EQ(names, (std::set<std::string>{stem + ".json", stem + ".bin", std::string(251, 'p') + ".png"}));
}

// File names need not be UTF-8 (Linux names are bytes), but JSON text must be: the manifest, the light
// file and compare's JSON record an input's name with U+FFFD for the bytes that are not UTF-8. Before, the
// JSON writer threw (type_error.316) and bake, light and compare --format json aborted. A manifest must
// name its buffer exactly, so an output whose buffer name is not UTF-8 is refused before the bake.
TEST(Outputs, FileNamesThatAreNotUtf8) {
  testutil::TempDir dir;
  const std::string scene = dir.file("room\xff.glb");
  std::filesystem::copy_file(kAssets + "/box_room.glb", scene);
  auto r = run({kExe, "bake", scene, "-o", dir.file("b.json"), "--samples", "4", "--quiet"});
  ASSERT_EQ(r.status, 0) << r.output;
  prt::StoredBake b;
  std::string err;
  ASSERT_TRUE(prt::readBake(dir.file("b.json"), &b, &err)) << err;
  EXPECT_EQ(b.input, "room\xef\xbf\xbd.glb");
  std::filesystem::copy_file(dir.file("b.json"), dir.file("c\xfe.json"));
  std::filesystem::copy_file(dir.file("b.bin"), dir.file("c\xfe.bin"));
  r = run({kExe, "compare", dir.file("c\xfe.json"), dir.file("b.json"), "--format", "json"});
  ASSERT_EQ(r.status, 0) << r.output;
  nlohmann::json parsed;
  EXPECT_NO_THROW(parsed = nlohmann::json::parse(r.output.substr(r.output.find('{')))) << r.output;
  EXPECT_TRUE(parsed.is_object());
  r = run({kExe, "bake", scene, "-o", dir.file("o\xfe.json"), "--samples", "4", "--quiet"});
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("prtbake: error: " + dir.file("o\xfe.json") + ": the buffer's name o\xfe.bin is not UTF-8"), std::string::npos)
      << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("o\xfe.bin")));
  ASSERT_EQ(run({kExe, "sky", "-o", dir.file("s\xff.exr"), "--width", "16", "--height", "8"}).status, 0);
  r = run({kExe, "light", dir.file("s\xff.exr"), "-o", dir.file("l.json")});
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(testutil::readAll(dir.file("l.json")).find("s\xef\xbf\xbd.exr"), std::string::npos);
}

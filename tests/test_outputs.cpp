// Outputs for CI: sharded bakes and merge (byte-identical to one bake), compare and info, and the goldens.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cstring>
#include <functional>
#include <limits>
#include <filesystem>
#include <set>
#include <nlohmann/json.hpp>

#include "prt/app/compare.h"
#include "prt/files/output.h"
#include "prt/app/pipeline.h"
#include "prt/app/shard.h"
#include "test_util.h"

using testutil::quote;
using testutil::run;

namespace {
using testutil::kExe;
const std::string kAssets = PRTBAKE_ASSETS;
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

prt::PipelineResult bakeTo(const std::string& input, const std::string& output, int samples, int shard = 0, int shards = 1,
                           uint64_t seed = 0) {
  prt::BakeSettings s;
  s.samples = samples;
  s.shard = shard;
  s.shards = shards;
  s.seed = seed;
  return testutil::bakeFile(input, output, s);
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
  for (const std::string& asset : bundledAssets()) {
    SCOPED_TRACE(asset);
    testutil::TempDir dir;
    const auto full = bakeTo(asset, dir.file("full.json"), 32);
    ASSERT_TRUE(full.ok) << full.error;
    for (int n : {2, 5}) {
      std::vector<std::string> shards;
      for (int i = n - 1; i >= 0; --i) {  // any order
        const std::string s = dir.file("s" + std::to_string(i) + "of" + std::to_string(n) + ".json");
        const auto r = bakeTo(asset, s, 32, i, n);
        ASSERT_TRUE(r.ok) << r.error;
        EXPECT_EQ(r.bake.vertices, prt::shardRange(full.bake.vertices, i, n).count);
        prt::BakeFiles f;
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
}

TEST(Shard, CliShardsAndMerge) {
  testutil::TempDir dir;
  const std::string asset = kAssets + "/instanced.gltf";
  const std::string base = quote(kExe) + " bake " + quote(asset) + " --samples 16 --quiet";
  ASSERT_EQ(run(base + " -o " + quote(dir.file("full.json"))).status, 0);
  for (int i = 0; i < 3; ++i)
    ASSERT_EQ(run(base + " -o " + quote(dir.file("s" + std::to_string(i) + ".json")) + " --shard " + std::to_string(i) + "/3").status, 0);
  const std::string s0 = quote(dir.file("s0.json")), s1 = quote(dir.file("s1.json")), s2 = quote(dir.file("s2.json"));
  const std::string merge = quote(kExe) + " merge " + quote(dir.file("m.json")) + " ";
  auto ok = run(merge + s0 + " " + s1 + " " + s2);
  ASSERT_EQ(ok.status, 0) << ok.output;
  EXPECT_EQ(testutil::readAll(dir.file("m.bin")), testutil::readAll(dir.file("full.bin")));
  const std::string good = testutil::readAll(dir.file("m.json"));

  // Inconsistent shard sets: exit 2, a clear message, and the previous output untouched.
  ASSERT_EQ(run(base + " -o " + quote(dir.file("seed.json")) + " --shard 2/3 --seed 7").status, 0);
  ASSERT_EQ(run(base + " -o " + quote(dir.file("bands.json")) + " --shard 2/3 --bands 2").status, 0);
  ASSERT_EQ(run(base + " -o " + quote(dir.file("of4.json")) + " --shard 2/4").status, 0);
  ASSERT_EQ(run(quote(kExe) + " bake " + quote(kAssets + "/box_room.glb") + " --samples 16 --quiet -o " + quote(dir.file("other.json")) +
                " --shard 2/3")
                .status,
            0);
  const std::vector<std::pair<std::string, std::string>> bad = {
      {s0 + " " + s1, "missing shard(s) 2 of 3"},
      {s0 + " " + s1 + " " + s1 + " " + s2, "duplicate shard 1/3"},
      {s0 + " " + s1 + " " + quote(dir.file("seed.json")), "seed 7 differs from 0"},
      {s0 + " " + s1 + " " + quote(dir.file("bands.json")), "bands 2 differs from 3"},
      {s0 + " " + s1 + " " + quote(dir.file("of4.json")), "shard count 4 differs from 3"},
      {s0 + " " + s1 + " " + quote(dir.file("other.json")), "differs"},
      {s0 + " " + s1 + " " + quote(dir.file("full.json")), "not a shard"},
      {s0 + " " + s1 + " " + quote(dir.file("nothing.json")), "nothing.json: cannot open"},
  };
  for (const auto& [args, message] : bad) {
    auto r = run(merge + args);
    EXPECT_EQ(r.status, 1) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << args << "\n" << r.output;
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
  const std::vector<std::pair<std::string, std::string>> settings = {
      {" --samples 8", "samples 8 differs from 16"},
      {" --samples 16 --origin-offset 0.001", "originOffset differs"},
      {" --samples 16 --sampler random", "sampler random differs from sobol"},
      {" --samples 16 --coherent", "coherent differs"},
      {" --samples 16 --regularization 0.01", "regularization differs"},
      {" --samples 16 --projection standard", "projection standard differs from optimal"},
      {" --samples 16 --frame world", "frame world differs from mesh"},
  };
  for (const auto& [flags, message] : settings) {
    ASSERT_EQ(run(quote(kExe) + " bake " + quote(asset) + " --quiet -o " + quote(dir.file("v.json")) + " --shard 2/3" + flags).status, 0)
        << flags;
    auto r = run(merge + s0 + " " + s1 + " " + quote(dir.file("v.json")));
    EXPECT_EQ(r.status, 1) << flags << "\n" << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << flags << "\n" << r.output;
  }
  ASSERT_EQ(run(quote(kExe) + " bake " + quote(dir.file("moved/instanced.gltf")) + " --samples 16 --quiet -o " + quote(dir.file("v.json")) +
                " --shard 2/3")
                .status,
            0);
  auto moved = run(merge + s0 + " " + s1 + " " + quote(dir.file("v.json")));
  EXPECT_EQ(moved.status, 1) << moved.output;
  EXPECT_NE(moved.output.find("the input's geometry differs (shard.sceneDigest)"), std::string::npos) << moved.output;
  moved =
      run(merge + s0 + " " + s1 + " " + s2 + " --gltf " + quote(dir.file("m.glb")) + " --input " + quote(dir.file("moved/instanced.gltf")));
  EXPECT_EQ(moved.status, 1) << moved.output;
  EXPECT_NE(moved.output.find("moved/instanced.gltf"), std::string::npos) << moved.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("m.glb")));
  EXPECT_EQ(testutil::readAll(dir.file("m.json")), good);
  auto badShard = run(base + " -o " + quote(dir.file("x.json")) + " --shard 3/3");
  EXPECT_NE(badShard.status, 0);
  EXPECT_NE(badShard.output.find("--shard 3/3"), std::string::npos) << badShard.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("x.json")));
}

TEST(Compare, IdenticalPerturbedAndMismatchedBakes) {
  testutil::TempDir dir;
  const std::string asset = kAssets + "/instanced.gltf";
  const std::string a = dir.file("a.json"), b = dir.file("b.json");
  ASSERT_TRUE(bakeTo(asset, a, 16).ok);
  ASSERT_TRUE(bakeTo(asset, b, 16).ok);
  prt::BakeFiles fa, fb;
  std::string error;
  ASSERT_TRUE(prt::readBake(a, &fa, &error) && prt::readBake(b, &fb, &error)) << error;
  prt::CompareSettings s;
  prt::CompareReport r = prt::compareBakes(fa, fb, s);
  EXPECT_TRUE(r.mismatch.empty());
  EXPECT_TRUE(r.withinTolerance);
  EXPECT_EQ(r.maxAbs, 0.0);
  EXPECT_EQ(r.rms, 0.0);
  EXPECT_TRUE(r.worst.empty());
  ASSERT_EQ(r.instances.size(), fa.instances.size());

  // Perturb one coefficient of vertex 700 (instance 1) and another of vertex 10.
  const size_t nc = size_t(fa.coefficientCount);
  fb.coefficients[700 * nc + 4] += 0.25f;
  fb.coefficients[10 * nc + 0] -= 0.001f;
  r = prt::compareBakes(fa, fb, s);
  EXPECT_FALSE(r.withinTolerance);
  EXPECT_NEAR(r.maxAbs, 0.25, 1e-6);
  ASSERT_EQ(r.worst.size(), 2u);
  EXPECT_EQ(r.worst[0].vertex, 700u);
  EXPECT_EQ(r.worst[0].instance, 1u);
  EXPECT_EQ(r.worst[0].localVertex, 700u - fa.instances[1].firstVertex);
  EXPECT_EQ(r.worst[0].coefficient, 4);
  EXPECT_EQ(r.worst[1].vertex, 10u);
  EXPECT_EQ(r.instances[0].maxAbs > 0, true);
  EXPECT_NEAR(r.instances[1].maxAbs, 0.25, 1e-6);
  EXPECT_EQ(r.instances[2].maxAbs, 0.0);
  const double values = double(fa.coefficients.size());
  EXPECT_NEAR(r.rms, std::sqrt((0.25 * 0.25 + 0.001 * 0.001) / values), 1e-6);
  s.maxAbs = 0.3;
  s.rms = 1.0;
  EXPECT_TRUE(prt::compareBakes(fa, fb, s).withinTolerance);
  fb.coefficients[3] = NAN;
  EXPECT_FALSE(prt::compareBakes(fa, fb, s).withinTolerance);
  // Each tolerance on its own fails the comparison (both must hold): one coefficient off by 2e-5 is past
  // the default max-abs 1e-5 but its RMS over the bake (2e-5 / sqrt(values), about 3e-8) is inside 1e-6;
  // 600 coefficients off by 5e-6 are inside max-abs and past RMS 1e-7.
  s = prt::CompareSettings();
  fb = fa;
  fb.coefficients[5] += 2e-5f;
  r = prt::compareBakes(fa, fb, s);
  EXPECT_GT(r.maxAbs, s.maxAbs);
  EXPECT_LT(r.rms, s.rms);
  EXPECT_FALSE(r.withinTolerance);
  fb = fa;
  for (size_t k = 0; k < 600; ++k) fb.coefficients[k * 7] += 5e-6f;
  s.rms = 1e-7;
  r = prt::compareBakes(fa, fb, s);
  EXPECT_LT(r.maxAbs, s.maxAbs);
  EXPECT_GT(r.rms, s.rms);
  EXPECT_FALSE(r.withinTolerance);
  s = prt::CompareSettings();
  s.maxAbs = 0.3;
  s.rms = 1.0;

  // Not comparable: different bands, frame, projection, instances.
  prt::BakeFiles fc = fa;
  fc.frame = prt::Frame::World;
  EXPECT_NE(prt::compareBakes(fa, fc, s).mismatch.find("frames"), std::string::npos);
  fc = fa;
  fc.projection = prt::Projection::Standard;
  EXPECT_EQ(prt::compareBakes(fa, fc, s).mismatch, "different projections: optimal vs standard");
  fc = fa;
  fc.instances[1].node = 9;
  EXPECT_NE(prt::compareBakes(fa, fc, s).mismatch.find("instance 1"), std::string::npos);
  fc = fa;
  fc.samples = 99;  // a different sample count is comparable, with a note
  EXPECT_FALSE(prt::compareBakes(fa, fc, s).notes.empty());
  EXPECT_TRUE(prt::compareBakes(fa, fc, s).mismatch.empty());
}

TEST(Compare, CliExitCodesAndJson) {
  testutil::TempDir dir;
  const std::string asset = kAssets + "/box_room.glb";
  const std::string base = quote(kExe) + " bake " + quote(asset) + " --quiet --samples 16 -o ";
  ASSERT_EQ(run(base + quote(dir.file("a.json"))).status, 0);
  ASSERT_EQ(run(base + quote(dir.file("b.json")) + " --seed 3").status, 0);
  ASSERT_EQ(run(base + quote(dir.file("c.json")) + " --bands 2").status, 0);
  const std::string cmp = quote(kExe) + " compare " + quote(dir.file("a.json")) + " ";
  auto same = run(cmp + quote(dir.file("a.json")));
  EXPECT_EQ(same.status, 0) << same.output;
  EXPECT_NE(same.output.find("PASS"), std::string::npos);
  auto diff = run(cmp + quote(dir.file("b.json")));  // another seed: a different estimate
  EXPECT_EQ(diff.status, 1) << diff.output;
  EXPECT_NE(diff.output.find("worst vertices"), std::string::npos);
  EXPECT_NE(diff.output.find("seeds differ"), std::string::npos);
  EXPECT_EQ(run(cmp + quote(dir.file("b.json")) + " --max-abs 100 --rms 100").status, 0);
  auto mismatch = run(cmp + quote(dir.file("c.json")));
  EXPECT_EQ(mismatch.status, 1);
  EXPECT_NE(mismatch.output.find("band counts"), std::string::npos) << mismatch.output;
  ASSERT_EQ(run(base + quote(dir.file("s.json")) + " --projection standard").status, 0);
  mismatch = run(cmp + quote(dir.file("s.json")));
  EXPECT_EQ(mismatch.status, 1);
  EXPECT_NE(mismatch.output.find("different projections: optimal vs standard"), std::string::npos) << mismatch.output;
  auto missing = run(cmp + quote(dir.file("none.json")));
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.output.find("none.json: cannot open"), std::string::npos) << missing.output;

  auto js = run(cmp + quote(dir.file("b.json")) + " --format json --worst 3 2>/dev/null");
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
  ASSERT_TRUE(bakeTo(asset, dir.file("a.json"), 16).ok);
  auto r = run(quote(kExe) + " info " + quote(dir.file("a.json")));
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* s :
       {"instanced.gltf", "3 instances", "1201 vertices", "9 coefficients", "condon-shortley", "optimal", "mesh", "16 rays per vertex"})
    EXPECT_NE(r.output.find(s), std::string::npos) << s << "\n" << r.output;
  ASSERT_TRUE(bakeTo(asset, dir.file("s.json"), 16, 1, 2).ok);
  auto s = run(quote(kExe) + " info " + quote(dir.file("s.json")));
  EXPECT_EQ(s.status, 0);
  EXPECT_NE(s.output.find("shard:        1/2"), std::string::npos) << s.output;
  EXPECT_EQ(run(quote(kExe) + " info " + quote(dir.file("none.json"))).status, 1);
}

// The goldens (tests/goldens, regenerated by tools/update_goldens.sh): a fresh bake with each golden's own
// settings must match it within the default compare tolerance. Bakes are deterministic, so any difference
// means the sampler, the tracer or the method changed.
TEST(Goldens, FreshBakesMatchTheGoldens) {
  std::set<std::string> covered;
  for (const auto& e : std::filesystem::directory_iterator(kGoldens)) {
    if (e.path().extension() != ".json") continue;
    SCOPED_TRACE(e.path().string());
    prt::BakeFiles golden;
    std::string error;
    ASSERT_TRUE(prt::readBake(e.path().string(), &golden, &error)) << error;
    prt::PipelineOptions o;
    o.input = kAssets + "/" + golden.input;
    testutil::TempDir dir;
    o.output = dir.file("fresh.json");
    o.settings.bands = golden.bands;
    o.settings.samples = golden.samples;
    o.settings.seed = golden.seed;
    o.settings.originOffset = golden.originOffset;
    o.settings.projection = golden.projection;
    o.settings.frame = golden.frame;
    o.settings.sampler = golden.sampler;
    o.settings.coherent = golden.coherent;
    o.settings.regularization = golden.regularization;
    o.settings.bounces = golden.bounces;
    o.settings.albedo = golden.albedo;
    o.settings.fit = golden.fit;
    o.settings.surfaceSamples = golden.surfaceSamples;
    o.settings.smoothness = golden.smoothness;
    o.settings.lightmap = golden.lightmap;
    const auto r = prt::runBakePipeline(o);
    ASSERT_TRUE(r.ok) << r.error;
    // The project's own samples are clean: nothing to warn about (the sphere had two unused pole vertices).
    EXPECT_EQ(r.warnings, std::vector<std::string>()) << golden.input;
    EXPECT_EQ(r.bake.unbakeableVertices, 0u) << golden.input;
    prt::BakeFiles fresh;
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
  const std::string base = quote(kExe) + " bake " + quote(asset) + " --samples 16 --quiet";
  ASSERT_EQ(run(base + " -o " + quote(dir.file("full.json")) + " --gltf " + quote(dir.file("full.glb"))).status, 0);
  for (int i = 0; i < 2; ++i)
    ASSERT_EQ(run(base + " -o " + quote(dir.file("s" + std::to_string(i) + ".json")) + " --shard " + std::to_string(i) + "/2").status, 0);
  const std::string merge =
      quote(kExe) + " merge " + quote(dir.file("m.json")) + " " + quote(dir.file("s1.json")) + " " + quote(dir.file("s0.json"));
  auto ok = run(merge + " --gltf " + quote(dir.file("m.glb")) + " --input " + quote(asset));
  ASSERT_EQ(ok.status, 0) << ok.output;
  EXPECT_EQ(testutil::readAll(dir.file("m.glb")), testutil::readAll(dir.file("full.glb")));
  EXPECT_EQ(testutil::readAll(dir.file("m.bin")), testutil::readAll(dir.file("full.bin")));
  const std::string good = testutil::readAll(dir.file("m.json"));

  auto noInput = run(merge + " --gltf " + quote(dir.file("m2.glb")));
  EXPECT_EQ(noInput.status, 2);
  EXPECT_NE(noInput.output.find("--input"), std::string::npos) << noInput.output;
  auto wrong = run(merge + " --gltf " + quote(dir.file("m2.glb")) + " --input " + quote(kAssets + "/box_room.glb"));
  EXPECT_EQ(wrong.status, 1);
  EXPECT_NE(wrong.output.find("box_room.glb: not the input of the shards"), std::string::npos) << wrong.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("m2.glb")));
  EXPECT_EQ(testutil::readAll(dir.file("m.json")), good);
}

TEST(Cli, HelpListsTheOutputCommands) {
  const auto h = run(quote(kExe) + " --help");
  EXPECT_EQ(h.status, 0);
  for (const char* c : {"compare", "info", "merge"}) EXPECT_NE(h.output.find(c), std::string::npos) << c;
  const auto b = run(quote(kExe) + " bake --help");
  for (const char* o : {"--gltf", "--shard"}) EXPECT_NE(b.output.find(o), std::string::npos) << o;
  const auto m = run(quote(kExe) + " merge --help");
  for (const char* o : {"--gltf", "--input"}) EXPECT_NE(m.output.find(o), std::string::npos) << o;
  const auto c = run(quote(kExe) + " compare --help");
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
  ASSERT_TRUE(bakeTo(dir.file("scene.gltf"), dir.file("ok.json"), 4).ok);

  const auto check = [&](const std::string& args, const std::string& message) {
    SCOPED_TRACE(args);
    const std::string before = testutil::readAll(dir.file("scene.bin")) + testutil::readAll(dir.file("scene.gltf"));
    const auto r = run(quote(kExe) + " " + args + " --samples 4 --quiet");
    EXPECT_NE(r.status, 0);
    EXPECT_NE(r.output.find(message), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("refusing to overwrite it"), std::string::npos) << r.output;
    EXPECT_EQ(testutil::readAll(dir.file("scene.bin")) + testutil::readAll(dir.file("scene.gltf")), before);
  };
  const std::string in = quote(dir.file("scene.gltf"));
  check("bake " + in + " -o " + quote(dir.file("scene.json")),
        "scene.bin: is one of the files this command reads");  // OUT.bin = its buffer
  check("bake " + in + " -o " + quote(dir.file("scene.gltf")), "scene.gltf: is one of the files this command reads");
  check("bake " + in + " -o " + quote(dir.file("o.json")) + " --gltf " + in, "scene.gltf: is one of the files this command reads");
  // The same file by another name (a hard link) is the same file.
  std::filesystem::create_hard_link(dir.file("scene.bin"), dir.file("link.bin"));
  check("bake " + in + " -o " + quote(dir.file("link.json")),
        "link.bin: is one of the files this command reads (" + dir.file("scene.bin") + ")");
  // A merge may not write over one of its shards.
  ASSERT_TRUE(bakeTo(dir.file("scene.gltf"), dir.file("s0.json"), 4, 0, 2).ok);
  ASSERT_TRUE(bakeTo(dir.file("scene.gltf"), dir.file("s1.json"), 4, 1, 2).ok);
  const std::string s0 = testutil::readAll(dir.file("s0.json")), b0 = testutil::readAll(dir.file("s0.bin"));
  const auto m =
      run(quote(kExe) + " merge " + quote(dir.file("s0.json")) + " " + quote(dir.file("s0.json")) + " " + quote(dir.file("s1.json")));
  EXPECT_EQ(m.status, 2);
  EXPECT_NE(m.output.find("s0.json: is one of the files this command reads"), std::string::npos) << m.output;
  EXPECT_EQ(testutil::readAll(dir.file("s0.json")), s0);
  EXPECT_EQ(testutil::readAll(dir.file("s0.bin")), b0);
  // Nor over a file of the input it loads for --gltf: `merge scene.json ... --input scene.gltf` would write
  // scene.bin, the input's own buffer.
  const std::string before = testutil::readAll(dir.file("scene.bin"));
  const auto g = run(quote(kExe) + " merge " + quote(dir.file("scene.json")) + " " + quote(dir.file("s0.json")) + " " +
                     quote(dir.file("s1.json")) + " --gltf " + quote(dir.file("m.glb")) + " --input " + in);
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
  const std::string asset = quote(kAssets + "/torus_knot.glb");
  const std::string base = quote(kExe) + " bake " + asset + " --samples 4 --quiet";
  ASSERT_EQ(run(base + " -o " + quote(dir.file("o.json"))).status, 0);
  const std::string manifest = testutil::readAll(dir.file("o.json")), buffer = testutil::readAll(dir.file("o.bin"));
  std::filesystem::create_directory(dir.file("o.glb"));
  auto r = run(base + " -o " + quote(dir.file("o.json")) + " --gltf " + quote(dir.file("o.glb")) + " --seed 1");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("o.glb: cannot write the output: it is a directory"), std::string::npos) << r.output;
  EXPECT_EQ(testutil::readAll(dir.file("o.json")), manifest);
  EXPECT_EQ(testutil::readAll(dir.file("o.bin")), buffer);
  std::filesystem::create_directory(dir.file("adir"));
  r = run(base + " -o " + quote(dir.file("adir")));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("adir: cannot write the output: it is a directory"), std::string::npos) << r.output;
  r = run(base + " -o ''");
  EXPECT_NE(r.status, 0);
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
  ASSERT_EQ(run(base + " -o " + quote(dir.file("o.json")) + " --seed 2").status, 0);
  EXPECT_NE(testutil::readAll(dir.file("o.bin")), buffer);
  names = testutil::fileNames(dir.path);
  EXPECT_EQ(names, (std::set<std::string>{"o.json", "o.bin", "o.glb", "adir"}));
}

// Sizes in a manifest that would wrap 64 bits (info then looped for ever, compare and merge crashed).
TEST(Outputs, ManifestsWithAbsurdCountsAreRefused) {
  testutil::TempDir dir;
  ASSERT_TRUE(bakeTo(kAssets + "/box_room.glb", dir.file("good.json"), 4).ok);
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
    for (const std::string& cmd : {" info " + quote(path), " compare " + quote(path) + " " + quote(dir.file("good.json"))}) {
      const auto r = run("timeout 20 " + quote(kExe) + cmd);
      EXPECT_EQ(r.status, 1) << cmd << "\n" << r.output;
      EXPECT_NE(r.output.find(message), std::string::npos) << cmd << "\n" << r.output;
    }
  }
  const auto r = run(quote(kExe) + " info " + quote(dir.path.string()));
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
  ASSERT_TRUE(bakeTo(kAssets + "/box_room.glb", dir.file("good.json"), 4).ok);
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
      {[](json& j) { j["bounces"] = 2; }, "quantity shadowed-diffuse-transfer and bounces 2 are inconsistent"},
      {[](json& j) { j["bounces"] = 17; }, "bounces 17 is not an integer in [1, 16]"},
      {[](json& j) { j["channels"] = 3; }, "3 channels without bounces"},
      {[](json& j) {
         j["quantity"] = "interreflected-diffuse-transfer";
         j["bounces"] = 1;
       },
       "albedo is missing"},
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
    for (const std::string& cmd : {" info " + quote(path), " compare " + quote(path) + " " + quote(dir.file("good.json")),
                                   " merge " + quote(dir.file("merged.json")) + " " + quote(path)}) {
      const auto r = run("timeout 20 " + quote(kExe) + cmd);
      EXPECT_EQ(r.status, 1) << cmd << "\n" << r.output;
      EXPECT_NE(r.output.find(path + ": "), std::string::npos) << cmd << "\n" << r.output;
      EXPECT_NE(r.output.find(cases[c].second), std::string::npos) << cmd << "\n" << r.output;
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
  auto r = run(quote(kExe) + " info " + quote(dir.file("n/good.json")));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("holds a non-finite coefficient (nan at vertex 5, coefficient 1)"), std::string::npos) << r.output;
  // A FIFO as the manifest.
  ASSERT_EQ(::mkfifo(dir.file("fifo.json").c_str(), 0600), 0);
  r = run("timeout 20 " + quote(kExe) + " info " + quote(dir.file("fifo.json")));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("fifo.json: not a regular file"), std::string::npos) << r.output;
}

TEST(Shard, CountLimitsOneShardAndLongMissingLists) {
  testutil::TempDir dir;
  const std::string base = quote(kExe) + " bake " + quote(kAssets + "/box_room.glb") + " --samples 4 --quiet";
  // --shard 0/1 (a one-completion indexed job) writes a shard that merges into the whole bake.
  ASSERT_EQ(run(base + " -o " + quote(dir.file("full.json"))).status, 0);
  ASSERT_EQ(run(base + " -o " + quote(dir.file("one.json")) + " --shard 0/1").status, 0);
  const auto m = run(quote(kExe) + " merge " + quote(dir.file("m.json")) + " " + quote(dir.file("one.json")));
  ASSERT_EQ(m.status, 0) << m.output;
  EXPECT_EQ(testutil::readAll(dir.file("m.bin")), testutil::readAll(dir.file("full.bin")));
  // The shard count is bounded (a merge allocates per index), and a long list of missing shards is cut.
  auto r = run(base + " -o " + quote(dir.file("x.json")) + " --shard 0/" + std::to_string(prt::kMaxShards + 1));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("at most 65536 shards"), std::string::npos) << r.output;
  ASSERT_EQ(run(base + " -o " + quote(dir.file("s.json")) + " --shard 0/100").status, 0);
  r = run(quote(kExe) + " merge " + quote(dir.file("m.json")) + " " + quote(dir.file("s.json")));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(
      r.output.find("missing shard(s) 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, ... (99 missing) of 100"),
      std::string::npos)
      << r.output;
  nlohmann::json j = nlohmann::json::parse(testutil::readAll(dir.file("s.json")));
  j["shard"]["count"] = 250000000;
  testutil::writeAll(dir.file("big.json"), j.dump());
  r = run(quote(kExe) + " merge " + quote(dir.file("m.json")) + " " + quote(dir.file("big.json")));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("shard count 250000000 is over the limit of 65536"), std::string::npos) << r.output;
  EXPECT_EQ(testutil::readAll(dir.file("m.bin")), testutil::readAll(dir.file("full.bin")));
}

// A rename failing halfway, forced with strace's fault injection (strace is installed by tools/common.sh):
// OUT.bin is already replaced when the baked glTF's rename fails. It is put back from its hard-link copy;
// and if that fails too, the copy is kept and named in the message, never deleted.
TEST(Outputs, AFailedRenameRestoresOrKeepsThePreviousFiles) {
  testutil::TempDir dir;
  const std::string bake = quote(kExe) + " bake " + quote(kAssets + "/box_room.glb") + " -o " + quote(dir.file("o.json")) + " --gltf " +
                           quote(dir.file("o.glb")) + " --samples 4 --quiet";
  ASSERT_EQ(run(bake).status, 0);
  const std::string json = testutil::readAll(dir.file("o.json")), bin = testutil::readAll(dir.file("o.bin")),
                    glb = testutil::readAll(dir.file("o.glb"));
  auto names = [&] { return testutil::fileNames(dir.path); };
  // (LeakSanitizer cannot run under ptrace: off for the traced process of the sanitizer build.)
  const std::string strace =
      "ASAN_OPTIONS=\"${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0\" strace -f -o /dev/null -e trace=rename "
      "-e inject=rename:error=EACCES:when=";
  // The second rename (o.glb, after o.bin) fails: o.bin is restored, nothing is left behind.
  auto r = run(strace + "2 " + bake + " --seed 3");
  ASSERT_EQ(r.output.find("strace:"), std::string::npos) << r.output;
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("o.glb: cannot rename the finished file into place (Permission denied)"), std::string::npos) << r.output;
  EXPECT_EQ(testutil::readAll(dir.file("o.json")), json);
  EXPECT_EQ(testutil::readAll(dir.file("o.bin")), bin);
  EXPECT_EQ(testutil::readAll(dir.file("o.glb")), glb);
  EXPECT_EQ(names(), (std::set<std::string>{"o.json", "o.bin", "o.glb"}));
  // Every rename from the second on fails, the restore too: the previous o.bin survives as o.bin.prev-PID.
  r = run(strace + "2+ " + bake + " --seed 3");
  EXPECT_NE(r.status, 0);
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
  const std::string bake = quote(kExe) + " bake " + quote(dir.file("broken.glb")) + " --quiet";
  struct Case {
    std::string options, message;
  };
  const std::vector<Case> cases = {
      {" -o " + quote(dir.file("missing/o.json")),
       "missing/o.json: cannot write into the folder " + dir.file("missing/") + " (No such file or directory)"},
      {" -o " + quote(dir.file("file/o.json")), "file/o.json: cannot write into the folder " + dir.file("file/") + " (Not a directory)"},
      {" -o " + quote(dir.file("o.json")) + " --gltf " + quote(dir.file("missing/o.glb")), "missing/o.glb: cannot write into the folder"},
      {" -o " + quote(dir.file("o.json")) + " --gltf " + quote(dir.file("o.glb")), "o.glb: cannot write the output: it is a directory"},
  };
  for (const Case& c : cases) {
    const auto r = run(bake + c.options);
    EXPECT_EQ(r.status, 1) << c.options;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("broken.glb"), std::string::npos) << r.output;
  }
  // The check uses the effective ids and capabilities, as the write does: a process of another user with
  // CAP_DAC_OVERRIDE may write into root's folder (access(2), which uses the real ones, refused it).
  // (Only where the tests run as root, setpriv can switch to nobody, and nobody can run the baker and read the
  // asset: a checkout in a private folder cannot be.)
  const std::string nobody = "setpriv --reuid=65534 --regid=65534 --clear-groups ";
  std::filesystem::permissions(dir.path, std::filesystem::perms::owner_all | std::filesystem::perms::group_read |
                                             std::filesystem::perms::group_exec | std::filesystem::perms::others_read |
                                             std::filesystem::perms::others_exec);
  if (::geteuid() == 0 && run(nobody + "test -x " + quote(kExe) + " -a -r " + quote(kAssets + "/box_room.glb")).status == 0) {
    std::filesystem::create_directory(dir.file("rootonly"));
    const std::string args =
        quote(kExe) + " bake " + quote(kAssets + "/box_room.glb") + " --samples 4 --quiet -o " + quote(dir.file("rootonly/n.json"));
    auto x = run(nobody + args);
    EXPECT_EQ(x.status, 1);
    EXPECT_NE(x.output.find("rootonly/n.json: cannot write into the folder " + dir.file("rootonly/") + " (Permission denied)"),
              std::string::npos)
        << x.output;
    x = run(nobody + "--inh-caps=+dac_override --ambient-caps=+dac_override " + args);
    EXPECT_EQ(x.status, 0) << x.output;
    EXPECT_TRUE(std::filesystem::exists(dir.file("rootonly/n.bin")));
    std::filesystem::remove_all(dir.file("rootonly"));
  }
  // render, merge, light and sky too, before they read or make anything (light's input is the broken file).
  for (const std::string& cmd : {" light " + quote(dir.file("broken.glb")) + " -o " + quote(dir.file("missing/l.json")),
                                 std::string(" sky -o ") + quote(dir.file("missing/s.exr"))}) {
    const auto x = run(quote(kExe) + cmd);
    EXPECT_EQ(x.status, 1) << cmd;
    EXPECT_NE(x.output.find(": cannot write into the folder " + dir.file("missing/")), std::string::npos) << x.output;
  }
  auto r = run(quote(kExe) + " render " + quote(dir.file("none.json")) + " --scene " + quote(dir.file("broken.glb")) + " --show ao -o " +
               quote(dir.file("missing/i.png")));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("missing/i.png: cannot write into the folder"), std::string::npos) << r.output;
  ASSERT_EQ(
      run(quote(kExe) + " bake " + quote(kAssets + "/box_room.glb") + " --samples 4 --quiet --shard 0/1 -o " + quote(dir.file("s.json")))
          .status,
      0);
  r = run(quote(kExe) + " merge " + quote(dir.file("missing/m.json")) + " " + quote(dir.file("s.json")));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("missing/m.json: cannot write into the folder"), std::string::npos) << r.output;
  // Merge's outputs named twice: refused before the shards are read (here a broken one), as bake refuses them.
  r = run(quote(kExe) + " merge " + quote(dir.file("o2.glb")) + " " + quote(dir.file("broken.glb")) + " --gltf " +
          quote(dir.file("o2.glb")) + " --input " + quote(kAssets + "/box_room.glb"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("o2.glb: two outputs would be written to this one file"), std::string::npos) << r.output;
  // Where the effective-id check is unavailable (a kernel before faccessat2, or a seccomp filter refusing it:
  // strace's fault injection), creating a file decides: a writable folder is not refused.
  const std::string noLeakCheck = "ASAN_OPTIONS=\"${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0\" ";  // none under ptrace
  r = run(noLeakCheck + "strace -f -o /dev/null -e trace=faccessat2 -e inject=faccessat2:error=EPERM " + quote(kExe) + " bake " +
          quote(kAssets + "/box_room.glb") + " --samples 4 --quiet -o " + quote(dir.file("probe/p.json")));
  EXPECT_EQ(r.status, 1);  // the folder is missing: that is still found
  EXPECT_NE(r.output.find("probe/p.json: cannot write into the folder"), std::string::npos) << r.output;
  std::filesystem::create_directory(dir.file("probe"));
  for (const char* e : {"EPERM", "ENOSYS", "EACCES"}) {
    r = run(noLeakCheck + "strace -f -o /dev/null -e trace=faccessat2 -e inject=faccessat2:error=" + std::string(e) + " " + quote(kExe) +
            " bake " + quote(kAssets + "/box_room.glb") + " --samples 4 --quiet -o " + quote(dir.file("probe/p.json")));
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
// removes it with the other backups. (The shell's pid is the baker's: exec.)
TEST(Outputs, AStaleBackupIsReplacedNotTrusted) {
  testutil::TempDir dir;
  const std::string args = " bake " + quote(kAssets + "/box_room.glb") + " -o " + quote(dir.file("o.json")) + " --gltf " +
                           quote(dir.file("o.glb")) + " --samples 4 --quiet";
  ASSERT_EQ(run(quote(kExe) + args).status, 0);
  const std::string bin = testutil::readAll(dir.file("o.bin"));
  // run(script) with the stale file made first, in a script file (the arguments are quoted).
  auto withStale = [&](const std::string& command) {
    testutil::writeAll(dir.file("stale.sh"), "echo stale > " + quote(dir.file("o.bin")) + ".prev-$$\nexec " + command + "\n");
    auto r = run("sh " + quote(dir.file("stale.sh")));
    std::filesystem::remove(dir.file("stale.sh"));
    return r;
  };
  const auto r = withStale(quote(kExe) + args + " --seed 3");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(testutil::readAll(dir.file("o.bin")), bin);
  // And when there is no previous output to back up (a new output name): the stale file goes too.
  testutil::writeAll(dir.file("stale.sh"), "echo stale > " + quote(dir.file("n.bin")) + ".prev-$$\nexec " + quote(kExe) + " bake " +
                                               quote(kAssets + "/box_room.glb") + " -o " + quote(dir.file("n.json")) +
                                               " --samples 4 --quiet\n");
  EXPECT_EQ(run("sh " + quote(dir.file("stale.sh"))).status, 0);
  std::filesystem::remove(dir.file("stale.sh"));
  std::set<std::string> names = testutil::fileNames(dir.path);
  EXPECT_EQ(names, (std::set<std::string>{"o.json", "o.bin", "o.glb", "n.json", "n.bin"}));
}

// Two bakes writing one output at once: the first is held for 3 s between its two renames (strace's delay
// injection), the second bakes and writes in that time. The renames are serialised (a flock on the
// output's folder), so the result is one complete bake, the second's; before, it was the second's OUT.bin
// with the first's OUT.json, which info and compare accept.
TEST(Outputs, ConcurrentWritersLeaveOneCompleteBake) {
  testutil::TempDir dir;
  const std::string bake = quote(kExe) + " bake " + quote(kAssets + "/box_room.glb") + " --samples 4 --quiet";
  ASSERT_EQ(run(bake + " -o " + quote(dir.file("ref1.json")) + " --seed 1").status, 0);
  ASSERT_EQ(run(bake + " -o " + quote(dir.file("ref2.json")) + " --seed 2").status, 0);
  const std::string out = quote(dir.file("o.json"));
  // The second writer starts once the first has renamed its OUT.bin (and sleeps 3 s in that rename's exit),
  // so the order does not depend on how fast either starts.
  const auto r =
      run("ASAN_OPTIONS=\"${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0\" "
          "strace -f -o /dev/null -e trace=rename -e inject=rename:delay_exit=3000000:when=1 " +
          bake + " -o " + out + " --seed 1 & a=$!; for i in $(seq 400); do [ -e " + quote(dir.file("o.bin")) +
          " ] && break; sleep 0.05; done; " + bake + " -o " + out + " --seed 2; wait $a");
  ASSERT_EQ(r.status, 0) << r.output;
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
  const std::string bake = quote(kExe) + " bake " + quote(kAssets + "/box_room.glb") + " -o " + quote(json) + " --samples 4 --quiet";
  auto r = run(bake);
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string first = testutil::readAll(bin);
  // A re-bake replaces both (its backup links are cut short too) and leaves nothing else behind.
  r = run(bake + " --seed 3");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(testutil::readAll(bin), first);
  EXPECT_EQ(testutil::readAll(bin).size(), first.size());
  const std::string png = dir.file(std::string(251, 'p') + ".png");
  r = run(quote(kExe) + " render " + quote(json) + " --scene " + quote(kAssets + "/box_room.glb") + " --width 8 --height 8 --show ao -o " +
          quote(png));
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
  auto r = run(quote(kExe) + " bake " + quote(scene) + " -o " + quote(dir.file("b.json")) + " --samples 4 --quiet");
  ASSERT_EQ(r.status, 0) << r.output;
  prt::BakeFiles b;
  std::string err;
  ASSERT_TRUE(prt::readBake(dir.file("b.json"), &b, &err)) << err;
  EXPECT_EQ(b.input, "room\xef\xbf\xbd.glb");
  std::filesystem::copy_file(dir.file("b.json"), dir.file("c\xfe.json"));
  std::filesystem::copy_file(dir.file("b.bin"), dir.file("c\xfe.bin"));
  r = run(quote(kExe) + " compare " + quote(dir.file("c\xfe.json")) + " " + quote(dir.file("b.json")) + " --format json");
  ASSERT_EQ(r.status, 0) << r.output;
  nlohmann::json parsed;
  EXPECT_NO_THROW(parsed = nlohmann::json::parse(r.output.substr(r.output.find('{')))) << r.output;
  EXPECT_TRUE(parsed.is_object());
  r = run(quote(kExe) + " bake " + quote(scene) + " -o " + quote(dir.file("o\xfe.json")) + " --samples 4 --quiet");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("o\xfe.bin is not UTF-8"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("o\xfe.bin")));
  ASSERT_EQ(run(quote(kExe) + " sky -o " + quote(dir.file("s\xff.exr")) + " --width 16 --height 8").status, 0);
  r = run(quote(kExe) + " light " + quote(dir.file("s\xff.exr")) + " -o " + quote(dir.file("l.json")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(testutil::readAll(dir.file("l.json")).find("s\xef\xbf\xbd.exr"), std::string::npos);
}

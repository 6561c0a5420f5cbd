// Incremental re-bakes (app/bake_cache.h): a bake of some instances is those instances' part of the whole bake;
// through the cache, a scripted sequence of edits gives after each step the clean bake's files (the manifest up
// to the run's own figures) while re-tracing the instances the reach rule names; unsound entries are recomputed,
// concurrent bakes share a cache, the size limit drops the least recently used entries.
#include "test_util.h"

#include <nlohmann/json.hpp>

#include <atomic>

#include <sys/stat.h>
#include <utime.h>

#include "prt/app/bake_cache.h"
#include "prt/bake/trace.h"
#include "prt/testing/procedural.h"

using namespace testutil;
using json = nlohmann::json;

namespace {

// A 40 x 4 floor (instance 0) and `props` unit boxes resting on it 4 apart along x (the props' gaps, 3, are wider
// than the reach of 1 used below), every box with a material of its own; lightmap UVs on all.
struct Level {
  int props = 8;
  std::vector<std::array<double, 3>> at;  // each prop's translation
  std::vector<std::array<double, 4>> colour;
  Level() {
    for (int k = 0; k < props; ++k) {
      at.push_back({-14.0 + 4.0 * k, 0.0, 0.0});
      colour.push_back({0.8, 0.8, 0.8, 1.0});
    }
  }
  prt::GltfDocument document() const {
    prt::GltfDocument doc;
    prt::GltfPrimitiveData floor = prt::grid({-20, 0, 2}, {40, 0, 0}, {0, 0, -4}, 8, 2);
    prt::gridChartUvs(floor, 1, 8, 2, 16, 1.0);
    prt::GltfPrimitiveData box = prt::box({-0.5, 0, -0.5}, {0.5, 1, 0.5}, 1, false);
    prt::gridChartUvs(box, 6, 1, 1, 16, 1.0);
    doc.meshes.push_back({floor});
    doc.nodes.push_back(prt::GltfNodeData{});
    doc.nodes[0].mesh = 0;
    doc.scenes = {{0}};
    for (size_t k = 0; k < at.size(); ++k) {
      prt::GltfPrimitiveData b = box;
      b.material = int(k);
      doc.meshes.push_back({b});
      prt::GltfNodeData n;
      n.mesh = int(k) + 1;
      n.translation = at[k];
      doc.nodes.push_back(n);
      doc.scenes[0].push_back(int(k) + 1);
      prt::GltfMaterialData m;
      m.baseColorFactor = colour[k];
      doc.materials.push_back(m);
    }
    return doc;
  }
};

// The files of a bake in dir (all but the manifests byte for byte) and its manifests without the run's figures.
std::map<std::string, std::string> bakeFiles(const std::string& dir) {
  std::map<std::string, std::string> out;
  for (const std::string& name : fileNames(dir)) {
    std::string bytes = readAll(dir + "/" + name);
    if (name.size() > 5 && name.substr(name.size() - 5) == ".json") {
      json j = json::parse(bytes);
      j["stats"].erase("seconds");
      j["stats"].erase("cache");
      bytes = j.dump();
    }
    out[name] = bytes;
  }
  return out;
}

// Bakes level.glb in dir/clean and in dir/cached (through dir/cache) with `args`; expects the same files and
// returns how many instances the cached bake traced.
size_t bakeBoth(const TempDir& dir, const std::vector<std::string>& args) {
  for (const char* sub : {"clean", "cached"}) {
    std::filesystem::remove_all(dir.file(sub));
    std::filesystem::create_directories(dir.file(sub));
  }
  const std::vector<std::string> base = {kExe, "bake", dir.file("level.glb"), "--samples", "64", "-q"};
  const RunResult clean = run(concat(concat(base, {"-o", dir.file("clean/o.json"), "--gltf", dir.file("clean/o.glb")}), args));
  EXPECT_EQ(clean.status, 0) << clean.output;
  const RunResult cached =
      run(concat(concat(base, {"-o", dir.file("cached/o.json"), "--gltf", dir.file("cached/o.glb"), "--cache", dir.file("cache")}), args));
  EXPECT_EQ(cached.status, 0) << cached.output;
  EXPECT_EQ(bakeFiles(dir.file("clean")), bakeFiles(dir.file("cached")));
  const json m = json::parse(readAll(dir.file("cached/o.json")));
  EXPECT_EQ(m["stats"]["cache"]["reused"].get<size_t>() + m["stats"]["cache"]["traced"].get<size_t>(), m["instances"].size());
  return m["stats"]["cache"]["traced"].get<size_t>();
}

void writeLevel(const TempDir& dir, const Level& level) {
  std::string err;
  ASSERT_TRUE(prt::writeGltfFile(level.document(), dir.file("level.glb"), &err)) << err;
}

std::vector<std::string> entries(const std::string& cache) {
  std::vector<std::string> out;
  for (const std::string& name : fileNames(cache))  // (32 hex digits: not the scene and geometry records)
    if (name.size() == 37 && name.substr(32) == ".prtc") out.push_back(cache + "/" + name);
  return out;
}

}  // namespace

// bake()'s instance selection: the selected instances' values, lightmaps and counts are those of the whole bake,
// bit for bit; the others are zero. With bounces only all of them can be selected.
TEST(Cache, SelectedInstancesBakeAsInTheWholeBake) {
  Level level;
  const prt::GltfDocument doc = level.document();
  prt::Scene scene;
  for (size_t k = 0; k < doc.nodes.size(); ++k) {
    prt::Mat4 w = prt::Mat4::identity();
    if (doc.nodes[k].translation) w = prt::Mat4::translation((*doc.nodes[k].translation)[0], (*doc.nodes[k].translation)[1], 0);
    addInstance(scene, doc.meshes[size_t(doc.nodes[k].mesh)][0], w);
    scene.primitives.back().material = -1;  // (no materials in this scene)
  }
  std::vector<uint8_t> only(scene.instances.size(), 0);
  only[0] = only[3] = only[4] = 1;
  for (prt::Fit fit : {prt::Fit::Filled, prt::Fit::Point, prt::Fit::LeastSquares}) {
    prt::BakeSettings s;
    s.samples = 64;
    s.fit = fit;
    s.lightmap.width = s.lightmap.height = 16;
    const prt::BakeResult whole = bakeScene(scene, s);
    prt::BakeResult part;
    std::string err;
    ASSERT_TRUE(prt::bake(scene, s, &part, &err, nullptr, nullptr, &only)) << err;
    EXPECT_GT(whole.filledVertices + size_t(fit != prt::Fit::Filled), 0u) << "the floor under the boxes is buried";
    for (size_t i = 0; i < scene.instances.size(); ++i) {
      const prt::InstanceRange& r = whole.instances[i];
      const auto a = whole.coefficients.begin() + std::ptrdiff_t(r.firstVertex * 9);
      const auto b = part.coefficients.begin() + std::ptrdiff_t(r.firstVertex * 9);
      const std::vector<float> wv(a, a + std::ptrdiff_t(r.vertexCount * 9)), pv(b, b + std::ptrdiff_t(r.vertexCount * 9));
      if (only[i]) {
        EXPECT_EQ(wv, pv) << "instance " << i;
        EXPECT_EQ(whole.lightmaps[i].coefficients, part.lightmaps[i].coefficients) << i;
        EXPECT_EQ(whole.lightmaps[i].rays, part.lightmaps[i].rays) << i;
        EXPECT_EQ(whole.instanceFilled.empty() ? 0 : whole.instanceFilled[i], part.instanceFilled.empty() ? 0 : part.instanceFilled[i]);
      } else {
        EXPECT_EQ(pv, std::vector<float>(pv.size(), 0.0f)) << i;
        EXPECT_EQ(part.lightmaps[i].coveredTexels, 0u) << i;
      }
    }
  }
  prt::BakeSettings b;
  b.samples = 16;
  b.bounces = 1;
  prt::BakeResult r;
  std::string err;
  EXPECT_FALSE(prt::bake(scene, b, &r, &err, nullptr, nullptr, &only));
  EXPECT_NE(err.find("bounces bakes every instance"), std::string::npos) << err;
}

// The edit sequence: after each step the cached bake's files are the clean bake's, and it traced the instances the
// reach rule names (with --max-distance 1: an edited prop and the floor it rests on; without it, all).
TEST(Cache, EditSequenceReTracesWhatAnEditCanChange) {
  // 30 bakes through the CLI (22 s under ASan): the cache's code runs sanitized in the other Cache tests.
  if (kSanitized) GTEST_SKIP() << "left to the Release build";
  TempDir dir;
  Level level;
  const std::vector<std::string> local = {"--max-distance", "1", "--lightmap", "16"};
  const size_t all = size_t(level.props) + 1;
  writeLevel(dir, level);
  EXPECT_EQ(bakeBoth(dir, local), all);  // an empty cache
  EXPECT_EQ(bakeBoth(dir, local), 0u);   // nothing changed
  level.at[3][0] += 0.3;                 // a prop moved a little: it and the floor
  writeLevel(dir, level);
  EXPECT_EQ(bakeBoth(dir, local), 2u);
  level.at[3] = {0.0, 10.0, 0.0};  // moved far, off the floor: it and the floor (which no longer reaches it)
  writeLevel(dir, level);
  EXPECT_EQ(bakeBoth(dir, local), 2u);
  level.colour[5] = {0.2, 0.9, 0.1, 1.0};  // a colour, without bounces: nothing
  writeLevel(dir, level);
  EXPECT_EQ(bakeBoth(dir, local), 0u);
  const std::vector<std::string> bounced = concat(local, {"--bounces", "1"});
  EXPECT_EQ(bakeBoth(dir, bounced), all);  // with bounces: other keys
  EXPECT_EQ(bakeBoth(dir, bounced), 0u);
  level.colour[5] = {0.9, 0.2, 0.1, 1.0};  // a colour, with bounces: everything
  writeLevel(dir, level);
  EXPECT_EQ(bakeBoth(dir, bounced), all);
  level.at.push_back({17.5, 0.0, 0.0});  // an instance added at the end, on the floor: it and the floor
  level.colour.push_back({0.5, 0.5, 0.5, 1.0});
  ++level.props;
  writeLevel(dir, level);
  EXPECT_EQ(bakeBoth(dir, local), 2u);
  level.at.erase(level.at.begin() + 6);  // prop 6 deleted: the floor, and props 7 and 8 renumbered
  level.colour.erase(level.colour.begin() + 6);
  --level.props;
  writeLevel(dir, level);
  EXPECT_EQ(bakeBoth(dir, local), 3u);
  EXPECT_EQ(bakeBoth(dir, concat(local, {"--seed", "7"})), all);              // the seed: everything
  EXPECT_EQ(bakeBoth(dir, concat(local, {"--lightmap-padding", "3"})), all);  // a setting: everything
  // Without --max-distance the ray test decides: prop 0 moved a little re-traces it, the floor and prop 1, whose
  // values change (measured: clean bakes before and after differ there only), and prop 3 floating above, whose
  // rays down meet prop 0 before and after (both occluded: the test cannot tell); the props beyond prop 1 are kept.
  EXPECT_EQ(bakeBoth(dir, {"--lightmap", "16"}), all);
  level.at[0][0] += 0.3;
  writeLevel(dir, level);
  EXPECT_EQ(bakeBoth(dir, {"--lightmap", "16"}), 4u);
}

// Truncated, corrupt and foreign entries are reported, recomputed and rewritten; the bake is still the clean one.
TEST(Cache, UnsoundEntriesAreRecomputed) {
  TempDir dir;
  Level level;
  writeLevel(dir, level);
  const std::vector<std::string> args = {"--max-distance", "1"};
  bakeBoth(dir, args);
  std::vector<std::string> e = entries(dir.file("cache"));
  ASSERT_EQ(e.size(), size_t(level.props) + 1);
  const std::string intact = readAll(e[0]);
  writeAll(e[0], intact.substr(0, intact.size() / 2));  // truncated
  std::string flipped = readAll(e[1]);
  flipped[flipped.size() - 3] ^= 0x10;  // a bit of its payload
  writeAll(e[1], flipped);
  writeAll(e[2], readAll(e[3]));  // another key's entry
  writeAll(e[4], "not an entry");
  const RunResult r = run({kExe, "bake", dir.file("level.glb"), "--samples", "64", "-o", dir.file("cached/o.json"), "--cache",
                           dir.file("cache"), "--max-distance", "1"});
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* why : {"truncated", "checksum does not match", "the entry of another key", "not a prtbake cache entry"})
    EXPECT_NE(r.output.find(why), std::string::npos) << why << "\n" << r.output;
  EXPECT_NE(r.output.find("4 traced"), std::string::npos) << r.output;
  prt::CacheEntry out;
  std::string why;
  for (size_t k = 0; k < 5; ++k) {
    const std::string name = std::filesystem::path(e[k]).filename().string();
    EXPECT_TRUE(prt::decodeCacheEntry(name.substr(0, name.size() - 5), readAll(e[k]), &out, &why)) << e[k] << ": " << why;
  }
  EXPECT_EQ(bakeBoth(dir, args), 0u);  // and the outputs are the clean bake's
}

// Unsound records (the scene's, an occluder's geometry) are reported and never trusted: the entries that would be
// checked with them are re-traced, and the bake is still the clean one.
TEST(Cache, UnsoundRecordsMakeTheirEntriesReTrace) {
  TempDir dir;
  Level level;
  writeLevel(dir, level);
  const size_t all = size_t(level.props) + 1;
  EXPECT_EQ(bakeBoth(dir, {}), all);
  std::string sceneRecord;
  for (const std::string& name : fileNames(dir.file("cache")))
    if (name.rfind("scene-", 0) == 0) sceneRecord = dir.file("cache/" + name);
  ASSERT_FALSE(sceneRecord.empty());
  std::string bytes = readAll(sceneRecord);
  bytes[bytes.size() - 5] ^= 0x01;  // a bit of the occluder list
  writeAll(sceneRecord, bytes);
  level.at[2][0] += 0.3;  // an edit: every entry is checked against the (unsound) earlier scene
  writeLevel(dir, level);
  const RunResult r = run({kExe, "bake", dir.file("level.glb"), "--samples", "64", "-o", dir.file("x.json"), "--cache", dir.file("cache")});
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("checksum does not match"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(std::to_string(all) + " traced"), std::string::npos) << r.output;
  // A truncated geometry record of the moved prop's old place: the next edit's entries re-trace, with a warning.
  level.at[2][0] += 0.3;
  writeLevel(dir, level);
  for (const std::string& name : fileNames(dir.file("cache")))
    if (name.rfind("geometry-", 0) == 0) {
      const std::string bytes2 = readAll(dir.file("cache/" + name));
      writeAll(dir.file("cache/" + name), bytes2.substr(0, bytes2.size() - 1));  // every geometry record truncated
    }
  const RunResult t = run({kExe, "bake", dir.file("level.glb"), "--samples", "64", "-o", dir.file("x.json"), "--cache", dir.file("cache")});
  ASSERT_EQ(t.status, 0) << t.output;
  EXPECT_NE(t.output.find("truncated"), std::string::npos) << t.output;
  EXPECT_NE(t.output.find(std::to_string(all) + " traced"), std::string::npos) << t.output;
  EXPECT_EQ(bakeBoth(dir, {}), 0u);  // the clean bake, nothing left to trace
  // The unsound scene record, once read, was removed (the truncated geometry records not read yet are still there:
  // each goes when an edit reads it).
  for (const std::string& name : fileNames(dir.file("cache")))
    if (name.rfind("scene-", 0) == 0) {
      std::string payload, warning;
      EXPECT_TRUE(prt::BakeCache(dir.file("cache"), 0).readRecord(name.substr(0, name.size() - 5), &payload, &warning)) << warning;
    }
}

// Two bakes sharing an empty cache at once both write the clean bake, and leave sound entries.
TEST(Cache, ConcurrentBakesShareACache) {
  TempDir dir;
  Level level;
  writeLevel(dir, level);
  for (const char* sub : {"a", "b", "clean"}) std::filesystem::create_directories(dir.file(sub));
  const std::vector<std::string> base = {kExe, "bake", dir.file("level.glb"), "--samples", "256", "-q", "--lightmap", "16"};
  Started a = start(concat(base, {"-o", dir.file("a/o.json"), "--cache", dir.file("cache")}));
  Started b = start(concat(base, {"-o", dir.file("b/o.json"), "--cache", dir.file("cache")}));
  const RunResult ra = finish(a), rb = finish(b);
  ASSERT_EQ(ra.status, 0) << ra.output;
  ASSERT_EQ(rb.status, 0) << rb.output;
  ASSERT_EQ(run(concat(base, {"-o", dir.file("clean/o.json")})).status, 0);
  EXPECT_EQ(bakeFiles(dir.file("a")), bakeFiles(dir.file("clean")));
  EXPECT_EQ(bakeFiles(dir.file("b")), bakeFiles(dir.file("clean")));
  EXPECT_EQ(entries(dir.file("cache")).size(), size_t(level.props) + 1);
  for (const std::string& name : fileNames(dir.file("cache"))) EXPECT_EQ(name.find(".tmp"), std::string::npos) << name;
  // A killed bake's temporary file (two hours old) goes with the next bake; one being written (new) stays.
  writeAll(dir.file("cache/.0123.4242.deadbeef.tmp"), "half an entry");
  writeAll(dir.file("cache/.4567.4243.deadbeef.tmp"), "half an entry");
  struct utimbuf old {
    1000000000, 1000000000
  };
  ::utime(dir.file("cache/.0123.4242.deadbeef.tmp").c_str(), &old);
  const RunResult again = run(concat(base, {"-o", dir.file("a/o.json"), "--cache", dir.file("cache")}));
  EXPECT_FALSE(std::filesystem::exists(dir.file("cache/.0123.4242.deadbeef.tmp")));
  EXPECT_TRUE(std::filesystem::exists(dir.file("cache/.4567.4243.deadbeef.tmp")));
  EXPECT_EQ(bakeFiles(dir.file("a")), bakeFiles(dir.file("clean")));
  EXPECT_NE(json::parse(readAll(dir.file("a/o.json")))["stats"]["cache"]["traced"], nullptr);
  EXPECT_EQ(json::parse(readAll(dir.file("a/o.json")))["stats"]["cache"]["traced"].get<size_t>(), 0u);
}

// --cache-max-size: after a bake the entries fit, the least recently used gone first; info reports the cache.
TEST(Cache, SizeLimitKeepsTheMostRecentlyUsed) {
  TempDir dir;
  Level level;
  writeLevel(dir, level);
  const std::vector<std::string> base = {
      kExe,      "bake",           dir.file("level.glb"), "--samples", "64", "-q", "--max-distance", "1", "-o", dir.file("o.json"),
      "--cache", dir.file("cache")};
  ASSERT_EQ(run(base).status, 0);
  std::vector<std::string> e = entries(dir.file("cache"));
  ASSERT_EQ(e.size(), size_t(level.props) + 1);
  const auto files = [&] {  // entries and records (the scene's, each instance's geometry: bake_cache.h)
    std::vector<std::string> all;
    for (const std::string& name : fileNames(dir.file("cache"))) all.push_back(dir.file("cache/" + name));
    return all;
  };
  EXPECT_EQ(files().size(), e.size() + 1 + e.size());
  uint64_t total = 0, largest = 0;
  for (const std::string& p : files()) total += std::filesystem::file_size(p);
  for (const std::string& p : e) largest = std::max<uint64_t>(largest, std::filesystem::file_size(p));
  // Age every file, then use them again (a re-bake reads all: they become the most recent, in reading order),
  // then move prop 2: its new entry and the floor's are the newest.
  for (const std::string& p : files()) {
    struct utimbuf old {
      1000000000, 1000000000
    };
    ::utime(p.c_str(), &old);
  }
  level.at[2][0] += 0.25;
  writeLevel(dir, level);
  const uint64_t limit = total - largest;  // room for all but about one: some old entries must go
  const RunResult r = run(concat(base, {"--cache-max-size", std::to_string(limit)}));
  ASSERT_EQ(r.status, 0) << r.output;
  uint64_t left = 0;
  std::vector<std::string> now = entries(dir.file("cache"));
  for (const std::string& p : files()) left += std::filesystem::file_size(p);
  EXPECT_LE(left, limit);
  EXPECT_GE(now.size(), size_t(level.props) - 1);
  const std::vector<std::string> keys = prt::cacheKeys(
      [&] {
        prt::Scene s;
        std::string err;
        prt::LoadOptions lo;
        EXPECT_TRUE(prt::loadGltf(dir.file("level.glb"), lo, &s, &err)) << err;
        return s;
      }(),
      [] {
        prt::BakeSettings s;
        s.samples = 64;
        s.maxDistance = 1;
        return s;
      }());
  for (size_t i : {size_t(0), size_t(3)})  // the floor and moved prop 2 (instance 3): written last, kept
    EXPECT_TRUE(std::filesystem::exists(dir.file("cache/" + keys[i] + ".prtc"))) << i;
  const RunResult info = run({kExe, "info", dir.file("o.json")});
  EXPECT_NE(info.output.find("instances reused, 2 traced"), std::string::npos) << info.output;
  // Refused: a limit without a cache, a size that is not one, a cache with shards and bounces.
  EXPECT_EQ(run(concat(std::vector<std::string>(base.begin(), base.end() - 2), {"--cache-max-size", "1M"})).status, 2);
  EXPECT_EQ(run(concat(base, {"--cache-max-size", "lots"})).status, 2);
  const RunResult shard = run(concat(base, {"--shard", "0/2", "--bounces", "1"}));
  EXPECT_EQ(shard.status, 2);
  EXPECT_NE(shard.output.find("not with --bounces"), std::string::npos) << shard.output;
}

// Shards through the cache: each shard bakes the instances it needs whole through the cache and cuts its part,
// so every shard's files are the clean shard's and the merge is the clean bake; a shard reuses what another wrote.
TEST(Cache, ShardsThroughTheCacheAreTheCleanShards) {
  TempDir dir;
  Level level;
  writeLevel(dir, level);
  const std::vector<std::string> base = {kExe, "bake", dir.file("level.glb"), "--samples", "64", "-q", "--lightmap", "16"};
  // Shards `which` of `count`, clean and cached, compared; merged when all of them: the clean whole bake.
  const auto shards = [&](int count, const std::vector<int>& which) {
    size_t traced = 0;
    std::vector<std::string> merge = {kExe, "merge", dir.file("merged/o.json")};
    for (const char* sub : {"clean", "cached", "merged", "whole"}) {
      std::filesystem::remove_all(dir.file(sub));
      std::filesystem::create_directories(dir.file(sub));
    }
    for (int i : which) {
      const std::string name = "s" + std::to_string(i) + ".json", shard = std::to_string(i) + "/" + std::to_string(count);
      EXPECT_EQ(run(concat(base, {"-o", dir.file("clean/" + name), "--shard", shard})).status, 0);
      const RunResult r = run(concat(base, {"-o", dir.file("cached/" + name), "--shard", shard, "--cache", dir.file("cache")}));
      EXPECT_EQ(r.status, 0) << r.output;
      traced += json::parse(readAll(dir.file("cached/" + name)))["stats"]["cache"]["traced"].get<size_t>();
      merge.push_back(dir.file("cached/" + name));
    }
    EXPECT_EQ(bakeFiles(dir.file("clean")), bakeFiles(dir.file("cached")));
    if (which.size() < size_t(count)) return traced;
    const RunResult merged = run(merge);
    EXPECT_EQ(merged.status, 0) << merged.output;
    EXPECT_EQ(run(concat(base, {"-o", dir.file("whole/o.json")})).status, 0);
    EXPECT_EQ(readAll(dir.file("merged/o.bin")), readAll(dir.file("whole/o.bin")));
    return traced;
  };
  EXPECT_EQ(shards(3, {0, 1, 2}), size_t(level.props) + 1);  // each instance once: a shard reuses a split one
  // 14 shards cut the floor (27 vertices) after its 15th: of its two filled vertices (11 and 15, under props 1 and
  // 6) each shard counts its own, not the instance's.
  EXPECT_EQ(shards(14, {0, 1}), 0u);
  const json m = json::parse(readAll(dir.file("cached/s0.json")));
  EXPECT_EQ(m["stats"]["filledVertices"].get<size_t>(), 1u);
  const RunResult info = run({kExe, "info", dir.file("cached/s0.json")});  // the floor is all that shard needs
  EXPECT_NE(info.output.find("1 of 1 instances reused, 0 traced"), std::string::npos) << info.output;
  if (kSanitized) return;  // (the move: the ray test's code, which the other Cache tests run sanitized)
  level.at[3][0] += 0.3;
  writeLevel(dir, level);
  const size_t moved = shards(3, {0, 1, 2});
  EXPECT_GT(moved, 0u);
  EXPECT_LT(moved, size_t(level.props) + 1);
}

// The ray test's witness (trace.h): a query meets the change where its ray hits the changed geometry with no
// unchanged surface before; it answers as nothing there, or as the tracer it is told to.
TEST(Cache, WitnessSeesRaysThatMeetTheChange) {
  prt::Scene scene;  // instance 0: a wall across +x; 1: a box behind it; 2: a box across -x, nothing before it
  addInstance(scene, prt::box({1.9, -5, -5}, {2.1, 5, 5}, 1, false), prt::Mat4::identity());
  addInstance(scene, prt::box({3.5, -0.5, -0.5}, {4.5, 0.5, 0.5}, 1, false), prt::Mat4::identity());
  addInstance(scene, prt::box({-4.5, -0.5, -0.5}, {-3.5, 0.5, 0.5}, 1, false), prt::Mat4::identity());
  prt::Scene changed;  // the two boxes (as an edit moving or adding them)
  for (size_t i : {size_t(1), size_t(2)}) {
    changed.primitives.push_back(scene.primitives[i]);
    changed.instances.push_back({-1, int(changed.primitives.size()) - 1, prt::Mat4::identity()});
  }
  std::string err;
  const std::vector<uint8_t> wallOnly = {1, 0, 0};
  const auto truth = prt::Tracer::build(scene, 1, &err), unchanged = prt::Tracer::build(scene, 1, &err, &wallOnly);
  ASSERT_TRUE(truth && unchanged) << err;
  std::atomic<bool> met{false};
  const auto blind = prt::Tracer::witness(changed, *unchanged, nullptr, &met, 1, &err);
  const auto told = prt::Tracer::witness(changed, *unchanged, truth.get(), &met, 1, &err);
  ASSERT_TRUE(blind && told) << err;
  const auto meets = [&](const prt::Tracer& w, prt::Ray r) {
    met = false;
    w.occluded(&r, 1);
    return std::make_pair(bool(met), prt::Tracer::isOccluded(r));
  };
  EXPECT_EQ(meets(*blind, prt::rayFrom(0, 0, 0, 1, 0, 0)), std::make_pair(false, false));         // the wall first
  EXPECT_EQ(meets(*blind, prt::rayFrom(0, 0, 0, -1, 0, 0)), std::make_pair(true, false));         // the box, nothing before
  EXPECT_EQ(meets(*told, prt::rayFrom(0, 0, 0, -1, 0, 0)), std::make_pair(true, true));           // told: the truth's answer
  EXPECT_EQ(meets(*blind, prt::rayFrom(0, 0, 0, -1, 0, 0, 3.0f)), std::make_pair(false, false));  // ends before it
  EXPECT_EQ(meets(*told, prt::rayFrom(0, 0, 0, 0, 1, 0)), std::make_pair(false, false));          // up: nothing
  prt::Ray seg = prt::rayFrom(-3.4, 0, 0, -1, 0, 0, 0.2f);                                        // a contact segment into the box
  const uint32_t own[3] = {0, 0, 0};
  met = false;
  EXPECT_FALSE(blind->behindSurface(seg, 0, own));
  EXPECT_TRUE(met);
  prt::Ray rays[2] = {prt::rayFrom(0, 0, 0, 1, 0, 0), prt::rayFrom(0, 0, 0, 0, 0, 1)};
  prt::Tracer::Hit hits[2];
  met = false;
  told->intersect(rays, 2, hits);
  EXPECT_FALSE(met);
  EXPECT_EQ(hits[0].instance, 0);  // the truth's: the wall
  EXPECT_NEAR(hits[0].t, 1.9f, 1e-6f);
  EXPECT_EQ(hits[1].instance, -1);
  // The hemisphere cull: from the origin, the boxes (x in [3.5, 4.5] and [-4.5, -3.5]) lie on both sides of the
  // plane x = 0; in front of z = 3 facing down they are both behind it.
  const float origin[3] = {0, 0, 0}, high[3] = {0, 0, 3}, plusX[3] = {1, 0, 0}, down[3] = {0, 0, -1}, up[3] = {0, 0, 1};
  EXPECT_TRUE(blind->mayMeet(origin, plusX));
  EXPECT_FALSE(blind->mayMeet(high, up));
  EXPECT_TRUE(blind->mayMeet(high, down));
  EXPECT_TRUE(truth->mayMeet(high, up));  // (not a witness: every ray may)
}

namespace {

// Bakes probes of level.glb in dir/clean and in dir/cached (through dir/cache): a grid through the props' middles
// (8 probes inside the props, invalid, filled from their neighbours at z = -1 and 1); expects the same files (the
// manifest but for the run's figures) and returns how many probes the cached bake traced.
size_t probesBoth(const TempDir& dir, const std::vector<std::string>& args) {
  for (const char* sub : {"clean", "cached"}) {
    std::filesystem::remove_all(dir.file(sub));
    std::filesystem::create_directories(dir.file(sub));
  }
  const std::vector<std::string> base = {
      kExe,  "probes", dir.file("level.glb"), "--grid", "8", "1", "3", "--bounds", "-14", "0.5", "-1", "14",
      "0.5", "1",      "--samples",           "256",    "-q"};
  const RunResult clean = run(concat(concat(base, {"-o", dir.file("clean/o.json")}), args));
  EXPECT_EQ(clean.status, 0) << clean.output;
  const RunResult cached = run(concat(concat(base, {"-o", dir.file("cached/o.json"), "--cache", dir.file("cache")}), args));
  EXPECT_EQ(cached.status, 0) << cached.output;
  EXPECT_EQ(bakeFiles(dir.file("clean")), bakeFiles(dir.file("cached")));
  const json m = json::parse(readAll(dir.file("cached/o.json")));
  EXPECT_EQ(m["stats"]["invalidProbes"].get<size_t>(), 8u);
  EXPECT_EQ(m["stats"]["cache"]["reused"].get<size_t>() + m["stats"]["cache"]["traced"].get<size_t>(), 24u);
  return m["stats"]["cache"]["traced"].get<size_t>();
}

}  // namespace

// Probe bakes through the cache: after each edit the clean bake's files, re-tracing the probes whose rays meet it.
TEST(Cache, ProbesReTraceWhatTheirRaysMeet) {
  TempDir dir;
  Level level;
  writeLevel(dir, level);
  EXPECT_EQ(probesBoth(dir, {}), 24u);
  EXPECT_EQ(probesBoth(dir, {}), 0u);
  // Prop 3 (x = -2) moved a little: the probes with a ray that meets it at either place before anything else, 7
  // (measured), the one inside it among them; the others' 256 rays miss it or meet other props first (the probes
  // inside props 2 and 4 their own box).
  level.at[3][0] += 0.3;
  writeLevel(dir, level);
  EXPECT_EQ(probesBoth(dir, {}), 7u);
  level.colour[3] = {0.1, 0.2, 0.9, 1.0};  // a colour, without bounces: nothing; with them: everything, then nothing
  writeLevel(dir, level);
  EXPECT_EQ(probesBoth(dir, {}), 0u);
  EXPECT_EQ(probesBoth(dir, {"--bounces", "1", "--vertex-samples", "16"}), 24u);
  EXPECT_EQ(probesBoth(dir, {"--bounces", "1", "--vertex-samples", "16"}), 0u);
  // Refused: with shards; info reports the cache.
  const RunResult shard = run({kExe, "probes", dir.file("level.glb"), "--grid", "2", "2", "2", "-o", dir.file("s.json"), "--cache",
                               dir.file("cache"), "--shard", "0/2"});
  EXPECT_EQ(shard.status, 2);
  EXPECT_NE(shard.output.find("not with --shard"), std::string::npos) << shard.output;
  const RunResult info = run({kExe, "info", dir.file("cached/o.json")});
  EXPECT_NE(info.output.find("of 24 probes reused, 0 traced"), std::string::npos) << info.output;
}

// Every real glTF model in ../shared/gltf-samples (INDEX.md) through the whole pipeline, checked against
// expectations computed here from the file's own JSON (not by the loader); and the compressed variants
// (Draco, meshopt) against their uncompressed originals.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <regex>

#include "prt/gltf/draco.h"
#include "prt/gltf/gltf_loader.h"
#include "prt/files/output.h"
#include "prt/app/pipeline.h"
#include "test_util.h"

using nlohmann::json;

namespace {

const std::string kSamples = std::string(PRTBAKE_SHARED) + "/gltf-samples";

// The .gltf / .glb paths listed in INDEX.md (third column of the table), relative to kSamples.
std::vector<std::string> indexedModels() {
  std::vector<std::string> out;
  std::istringstream in(testutil::readAll(kSamples + "/INDEX.md"));
  std::string line;
  const std::regex cell("^\\|[^|]*\\|[^|]*\\| `([^`]+\\.(gltf|glb))` \\|");
  std::smatch m;
  while (std::getline(in, line))
    if (std::regex_search(line, m, cell)) out.push_back(m[1]);
  return out;
}

// The JSON of a .gltf, or of a .glb's first chunk.
json documentOf(const std::string& path) {
  const std::string bytes = testutil::readAll(path);
  if (bytes.size() >= 20 && std::memcmp(bytes.data(), "glTF", 4) == 0) {
    uint32_t len;
    std::memcpy(&len, bytes.data() + 12, 4);
    return json::parse(bytes.substr(20, len));
  }
  return json::parse(bytes);
}

struct ExpectedInstance {
  int node, mesh, primitive;
  size_t vertices;
};

// What the bake must contain, from the JSON alone: the default scene (else scene 0; no scenes: every root
// node) walked depth-first, children in order; every TRIANGLES / TRIANGLE_STRIP / TRIANGLE_FAN primitive of
// each node's mesh once per EXT_mesh_gpu_instancing instance (1 without it), with POSITION's accessor count.
std::vector<ExpectedInstance> expectedInstances(const json& doc) {
  std::vector<int> roots;
  const json& nodes = doc.value("nodes", json::array());
  if (doc.contains("scenes") && !doc["scenes"].empty()) {
    roots = doc["scenes"][doc.value("scene", 0)].value("nodes", std::vector<int>());
  } else {
    std::vector<bool> child(nodes.size(), false);
    for (const json& n : nodes)
      for (int c : n.value("children", std::vector<int>())) child[c] = true;
    for (size_t i = 0; i < nodes.size(); ++i)
      if (!child[i]) roots.push_back(int(i));
  }
  std::vector<ExpectedInstance> out;
  std::vector<int> stack(roots.rbegin(), roots.rend());
  while (!stack.empty()) {
    const int ni = stack.back();
    stack.pop_back();
    const json& node = nodes[ni];
    if (node.contains("mesh")) {
      const int mi = node["mesh"];
      size_t copies = 1;
      if (node.contains("extensions") && node["extensions"].contains("EXT_mesh_gpu_instancing")) {
        const json& attrs = node["extensions"]["EXT_mesh_gpu_instancing"]["attributes"];
        copies = doc["accessors"][int(attrs.begin().value())]["count"];
      }
      const json& prims = doc["meshes"][mi]["primitives"];
      for (size_t c = 0; c < copies; ++c)
        for (size_t p = 0; p < prims.size(); ++p) {
          const int mode = prims[p].value("mode", 4);
          if (mode < 4) continue;
          const size_t count = doc["accessors"][int(prims[p]["attributes"]["POSITION"])]["count"];
          out.push_back({ni, mi, int(p), count});
        }
    }
    const std::vector<int> children = node.value("children", std::vector<int>());
    for (auto c = children.rbegin(); c != children.rend(); ++c) stack.push_back(*c);
  }
  return out;
}

}  // namespace

TEST(Samples, EveryModelBakesOrFailsClearly) {
  const std::vector<std::string> models = indexedModels();
  ASSERT_GE(models.size(), 90u) << "INDEX.md lists fewer models than expected";
  const double maxDc = std::sqrt(testutil::kPi) / 2.0;
  size_t baked = 0, refused = 0, skipped = 0;
  for (const std::string& rel : models) {
    SCOPED_TRACE(rel);
    const std::string path = kSamples + "/" + rel;
    if (testutil::leftToTheReleaseBuild(path)) {
      ++skipped;
      continue;
    }
    const std::vector<ExpectedInstance> expected = expectedInstances(documentOf(path));
    testutil::TempDir dir;
    prt::PipelineOptions o;
    o.input = path;
    o.output = dir.file("out.json");
    o.settings.samples = 16;
    o.settings.bands = 2;
    o.settings.projection = prt::Projection::Standard;
    const prt::PipelineResult r = prt::runBakePipeline(o);
    if (expected.empty()) {
      // No triangles: a clear error naming the file, and nothing written.
      EXPECT_FALSE(r.ok);
      EXPECT_NE(r.error.find(path), std::string::npos) << r.error;
      EXPECT_NE(r.error.find("no triangle primitives"), std::string::npos) << r.error;
      EXPECT_TRUE(std::filesystem::is_empty(dir.path));
      ++refused;
      continue;
    }
    ASSERT_TRUE(r.ok) << r.error;
    ++baked;
    prt::StoredBake f;
    std::string error;
    ASSERT_TRUE(prt::readBake(o.output, &f, &error)) << error;
    ASSERT_EQ(f.result.instances.size(), expected.size());
    size_t vertices = 0;
    for (size_t i = 0; i < expected.size(); ++i) {
      EXPECT_EQ(f.result.instances[i].node, expected[i].node) << "instance " << i;
      EXPECT_EQ(f.result.instances[i].mesh, expected[i].mesh) << "instance " << i;
      EXPECT_EQ(f.result.instances[i].primitive, expected[i].primitive) << "instance " << i;
      EXPECT_EQ(f.result.instances[i].vertexCount, expected[i].vertices) << "instance " << i;
      EXPECT_EQ(f.result.instances[i].firstVertex, vertices) << "instance " << i;
      vertices += expected[i].vertices;
    }
    ASSERT_EQ(f.result.vertices, vertices);
    ASSERT_EQ(f.result.coefficients.size(), vertices * size_t(f.result.channels) * size_t(f.result.coefficientCount));
    size_t nonFinite = 0, dcOut = 0;
    double dcSum = 0;
    for (size_t v = 0; v < vertices * size_t(f.result.channels); ++v) {
      for (int c = 0; c < f.result.coefficientCount; ++c)
        if (!std::isfinite(f.result.coefficients[v * f.result.coefficientCount + c])) ++nonFinite;
      // Standard projection with cosine-weighted samples: t_0 = (pi/N) sum_k V_k Y_0 lies in
      // [0, pi * Y_0] = [0, sqrt(pi)/2] for any visibility (bake.h); rounding to float aside.
      const double dc = f.result.coefficients[v * f.result.coefficientCount];
      if (!(dc >= -1e-6 && dc <= maxDc + 1e-6)) ++dcOut;
      dcSum += dc;
    }
    EXPECT_EQ(nonFinite, 0u);
    EXPECT_EQ(dcOut, 0u);
    // Every model here is lit by at least part of the sky.
    EXPECT_GT(dcSum, 0.0);
  }
  // Counted independently from the JSON: the models whose default scene draws no triangle are exactly the
  // point and line ones of Mesh_PrimitiveMode (00-03, 07-10).
  EXPECT_EQ(refused, 8u);
  EXPECT_EQ(baked + refused + skipped, models.size());
  EXPECT_EQ(skipped, testutil::kSanitized ? 1u : 0u);
}

namespace {

struct WorldPoints {
  std::vector<prt::Vec3d> points;
  size_t triangles = 0;
  size_t instances = 0;
  double diagonal = 0;
};

WorldPoints load(const std::string& rel, std::vector<std::string>* warnings = nullptr) {
  prt::Scene s;
  std::string error;
  WorldPoints w;
  EXPECT_TRUE(prt::loadGltf(kSamples + "/" + rel, prt::LoadOptions(), &s, &error)) << error;
  for (const prt::Instance& in : s.instances) {
    const prt::Primitive& p = s.primitives[in.primitive];
    for (const prt::Vec3f& v : p.positions) w.points.push_back(in.world.transformPoint({v[0], v[1], v[2]}));
    w.triangles += p.triangles.size() / 3;
  }
  w.instances = s.instances.size();
  w.diagonal = prt::worldBounds(s).diagonal();
  if (warnings) *warnings = s.warnings;
  return w;
}

// The largest distance from a point of a to its nearest point of b.
double directedHausdorff(const WorldPoints& a, const WorldPoints& b) {
  double worst = 0;
  for (const prt::Vec3d& p : a.points) {
    double best = 1e300;
    for (const prt::Vec3d& q : b.points) {
      const double d = (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]);
      best = std::min(best, d);
    }
    worst = std::max(worst, std::sqrt(best));
  }
  return worst;
}

}  // namespace

TEST(Samples, DracoDecodesToTheUncompressedGeometry) {
  // Draco quantizes positions (these files use 11 to 14 bits), so decoded points lie within a small
  // fraction of the size of the model of the originals, and vice versa; faces are kept (none of these
  // meshes has degenerate faces, so the triangle counts match exactly).
  const std::pair<const char*, const char*> pairs[] = {
      {"Box/glTF-Draco/Box.gltf", "Box/glTF/Box.gltf"},
      {"Duck/glTF-Draco/Duck.gltf", "Duck/glTF/Duck.gltf"},
      {"CesiumMilkTruck/glTF-Draco/CesiumMilkTruck.gltf", "CesiumMilkTruck/glTF/CesiumMilkTruck.gltf"},
      {"RiggedSimple/glTF-Draco/RiggedSimple.gltf", "RiggedSimple/glTF/RiggedSimple.gltf"},
      {"RiggedFigure/glTF-Draco/RiggedFigure.gltf", "RiggedFigure/glTF/RiggedFigure.gltf"},
      {"MorphPrimitivesTest/glTF-Draco/MorphPrimitivesTest.gltf", "MorphPrimitivesTest/glTF/MorphPrimitivesTest.gltf"},
  };
  for (const auto& [draco, plain] : pairs) {
    SCOPED_TRACE(draco);
    const WorldPoints d = load(draco), p = load(plain);
    ASSERT_GT(p.points.size(), 0u);
    EXPECT_EQ(d.instances, p.instances);
    EXPECT_EQ(d.triangles, p.triangles);
    EXPECT_NEAR(d.diagonal, p.diagonal, 2e-3 * p.diagonal);
    EXPECT_LT(directedHausdorff(d, p), 2e-3 * p.diagonal);
    EXPECT_LT(directedHausdorff(p, d), 2e-3 * p.diagonal);
  }
}

// A Draco stream declares its vertex and face counts before its (entropy-coded, possibly tiny) data (the
// duck's edgebreaker stream: 2108 vertices, split into 2399 points at its texture seams): 34 KB
// of edgebreaker symbols declared 16.7 million vertices, and the library took 2.3 GB decoding them before the
// loader could compare them with the accessors. They are checked first now: against the POSITION accessor
// (the mesh cannot have more vertices), the indices accessor (exactly 3 per face), the element limit and
// the budget of decoded data.
TEST(Samples, DracoCountsAreCheckedBeforeDecoding) {
  testutil::TempDir dir;
  const std::string duck = kSamples + "/Duck/glTF-Draco/";
  for (const auto& e : std::filesystem::directory_iterator(duck)) std::filesystem::copy(e.path(), dir.path / e.path().filename());
  const json original = json::parse(testutil::readAll(duck + "Duck.gltf"));
  auto refusal = [&](const std::function<void(json&)>& change, const prt::LoadLimits& limits = prt::LoadLimits()) {
    json j = original;
    change(j);
    testutil::writeAll(dir.file("Duck.gltf"), j.dump());
    prt::Scene scene;
    prt::LoadOptions o;
    o.limits = limits;
    std::string error;
    return prt::loadGltf(dir.file("Duck.gltf"), o, &scene, &error) ? std::string("loaded") : error;
  };
  const std::string where =
      "meshes[0].primitives[0].extensions.KHR_draco_mesh_compression: the Draco mesh declares 2108 vertices and 4212 faces";
  EXPECT_EQ(refusal([](json&) {}), "loaded");
  EXPECT_NE(refusal([](json& j) { j["accessors"][2]["count"] = 1; }).find(where + ", more vertices than the 1 of its POSITION accessor"),
            std::string::npos);
  EXPECT_NE(refusal([](json& j) { j["accessors"][0]["count"] = 12; }).find(where + " (12636 indices), its indices accessor 12"),
            std::string::npos);
  prt::LoadLimits small;
  small.maxElements = 10000;
  EXPECT_NE(refusal([](json&) {}, small).find(where + ", over the limit of 10000 elements"), std::string::npos);
  // The budget, on the stream itself (the loader's is 64 MiB at least, which this small mesh cannot reach).
  const std::string bin = testutil::readAll(duck + "Duck.bin");
  const size_t length = original["bufferViews"][0]["byteLength"].get<size_t>();
  prt::gltfdecode::DracoLimits limits;
  const auto* bytes = reinterpret_cast<const unsigned char*>(bin.data());
  limits.maxBytes = 2108 * 24 + 12636 * 4 - 1;
  prt::gltfdecode::DracoMesh mesh;
  std::string error;
  EXPECT_FALSE(prt::gltfdecode::decodeDraco(bytes, length, 1, 0, limits, &mesh, &error));
  EXPECT_EQ(error,
            "the Draco mesh declares 2108 vertices and 4212 faces: 2108 points and 12636 indices take 101136 bytes, over the "
            "101135 left of the limit on data decoded from the file");
  // Then every attribute the library decodes, twice (its portable copy): NORMAL, POSITION and TEXCOORD_0,
  // 2399 x 2 x (12 + 12 + 8) bytes, the texture coordinates included although the loader does not read them
  // (a 18 KB stream with one 255-component attribute took 286 MB).
  limits.maxBytes = 2399 * 2 * (12 + 12 + 8) - 1;
  EXPECT_FALSE(prt::gltfdecode::decodeDraco(bytes, length, 1, 0, limits, &mesh, &error));
  EXPECT_EQ(error,
            "the Draco mesh's 3 attributes of 2399 points take 153536 bytes to decode, over the 153535 left of the limit on data "
            "decoded from the file");
  limits.maxBytes += 1;
  ASSERT_TRUE(prt::gltfdecode::decodeDraco(bytes, length, 1, 0, limits, &mesh, &error)) << error;
  EXPECT_EQ(mesh.points, 2399u);
  EXPECT_EQ(mesh.indices.size(), 12636u);
  // The counts' order in each encoding, Draco bitstream 2.2: sequential num_faces, num_points; edgebreaker
  // (after its traversal type byte) num_encoded_vertices, num_faces. Hand-made streams stop at the counts.
  auto stream = [](int method, const std::string& rest) {
    return std::string("DRACO") + char(2) + char(2) + char(1) + char(method) + std::string(2, '\0') + rest;
  };
  prt::gltfdecode::DracoLimits three;
  three.points = 3;
  const std::string sequential = stream(0, "\x64\xe8\x07"), edgebreaker = stream(1, std::string(1, '\0') + "\xe8\x07\x64");
  for (const std::string& st : {sequential, edgebreaker}) {
    EXPECT_FALSE(prt::gltfdecode::decodeDraco(reinterpret_cast<const unsigned char*>(st.data()), st.size(), 0, -1, three, &mesh, &error));
    EXPECT_EQ(error, "the Draco mesh declares 1000 vertices and 100 faces, more vertices than the 3 of its POSITION accessor");
  }
  // Bitstreams 2.0 and 2.1, as exporters wrote them before 2.2: sequential counts as little-endian uint32;
  // edgebreaker with num_new_vertices (here 7) before the same two varints. The same counts are read.
  auto old = [](int minor, int method, const std::string& rest) {
    return std::string("DRACO") + char(2) + char(minor) + char(1) + char(method) + std::string(2, '\0') + rest;
  };
  for (int minor : {0, 1}) {
    const std::string oldSequential = old(minor, 0, std::string("\x64\0\0\0\xe8\x03\0\0", 8));
    const std::string oldEdgebreaker = old(minor, 1, std::string(1, '\0') + "\x07\xe8\x07\x64");
    for (const std::string& st : {oldSequential, oldEdgebreaker}) {
      EXPECT_FALSE(prt::gltfdecode::decodeDraco(reinterpret_cast<const unsigned char*>(st.data()), st.size(), 0, -1, three, &mesh, &error));
      EXPECT_EQ(error, "the Draco mesh declares 1000 vertices and 100 faces, more vertices than the 3 of its POSITION accessor") << minor;
    }
  }
  // 1.x predates KHR_draco_mesh_compression, 2.3 does not exist.
  for (const auto& [major, minor] : std::vector<std::pair<int, int>>{{1, 3}, {2, 3}}) {
    const std::string v = std::string("DRACO") + char(major) + char(minor) + char(1) + char(0) + std::string(2, '\0') + "\x01\x03";
    EXPECT_FALSE(prt::gltfdecode::decodeDraco(reinterpret_cast<const unsigned char*>(v.data()), v.size(), 0, -1, three, &mesh, &error));
    EXPECT_EQ(error, "Draco bitstream version " + std::to_string(major) + "." + std::to_string(minor) +
                         " (2.0, 2.1 and 2.2 are read; KHR_draco_mesh_compression is Draco bitstream 2.2)");
  }

  // The primitive's mode: TRIANGLE_STRIP reads the decoded index list as a strip (it was read as a list,
  // unlike three.js and the baked glTF, which keeps the mode); a fan is not allowed with Draco.
  auto load = [&](int mode) {
    json j = original;
    j["meshes"][0]["primitives"][0]["mode"] = mode;
    testutil::writeAll(dir.file("Duck.gltf"), j.dump());
    prt::Scene scene;
    std::string err;
    EXPECT_TRUE(prt::loadGltf(dir.file("Duck.gltf"), prt::LoadOptions(), &scene, &err)) << err;
    return scene;
  };
  const prt::Scene list = load(4), strip = load(5);
  ASSERT_EQ(list.primitives.size(), 1u);
  ASSERT_EQ(strip.primitives.size(), 1u);
  const std::vector<uint32_t>& o = list.primitives[0].triangles;  // the decoded list (no degenerate faces)
  const std::vector<prt::Vec3f>& pos = list.primitives[0].positions;
  std::vector<uint32_t> expected;
  for (size_t i = 0; i + 2 < o.size(); ++i) {
    const uint32_t a = o[i], b = o[i + 1 + i % 2], c = o[i + 2 - i % 2];  // every other triangle flipped
    const prt::Vec3f &pa = pos[a], &pb = pos[b], &pc = pos[c];
    const double e1[3] = {double(pb[0]) - pa[0], double(pb[1]) - pa[1], double(pb[2]) - pa[2]};
    const double e2[3] = {double(pc[0]) - pa[0], double(pc[1]) - pa[1], double(pc[2]) - pa[2]};
    const bool zeroArea = e1[1] * e2[2] - e1[2] * e2[1] == 0 && e1[2] * e2[0] - e1[0] * e2[2] == 0 && e1[0] * e2[1] - e1[1] * e2[0] == 0;
    if (a != b && b != c && a != c && !zeroArea) expected.insert(expected.end(), {a, b, c});
  }
  EXPECT_EQ(strip.primitives[0].triangles, expected);
  EXPECT_NE(refusal([](json& j) {
              j["meshes"][0]["primitives"][0]["mode"] = 6;
            }).find("KHR_draco_mesh_compression: the primitive's mode 6 is not TRIANGLES (4) or TRIANGLE_STRIP (5)"),
            std::string::npos);
}

TEST(Samples, MeshoptDecodesToTheUncompressedGeometry) {
  // gltfpack's vp-N: positions quantized to N bits over the mesh's extent (KHR_mesh_quantization; the node
  // transform dequantizes), so each decoded point lies within about 2^-N of the extent of an original one.
  const WorldPoints plain = load("Duck/glTF/Duck.gltf");
  for (int bits : {3, 6, 9, 12, 15}) {
    const std::string rel =
        "Duck/glTF-Meshopt/Duck-vp-" + std::to_string(bits) + "-vt-" + std::to_string(bits) + "-vn-" + std::to_string(bits) + ".glb";
    SCOPED_TRACE(rel);
    const WorldPoints m = load(rel);
    ASSERT_EQ(m.points.size(), plain.points.size());
    EXPECT_EQ(m.instances, plain.instances);
    const double tol = 2.0 * std::ldexp(plain.diagonal, -bits) + 1e-6 * plain.diagonal;
    EXPECT_LT(directedHausdorff(m, plain), tol);
    EXPECT_LT(directedHausdorff(plain, m), tol);
    // At 12 bits and more no triangle collapses; at 3 bits most do (they are skipped with a warning).
    if (bits >= 12) {
      EXPECT_EQ(m.triangles, plain.triangles);
    }
    EXPECT_LE(m.triangles, plain.triangles);
  }
}

TEST(Samples, GpuInstancingBakesEveryInstance) {
  // SimpleInstancing: one node, EXT_mesh_gpu_instancing with TRANSLATION/ROTATION/SCALE accessors. Each GPU
  // instance is a separate instance at node world * T R S.
  for (const char* rel : {"SimpleInstancing/glTF/SimpleInstancing.gltf", "SimpleInstancing/glTF-Binary/SimpleInstancing.glb"}) {
    SCOPED_TRACE(rel);
    const json doc = documentOf(kSamples + "/" + rel);
    size_t gpuNodes = 0, copies = 0;
    for (const json& n : doc["nodes"])
      if (n.contains("extensions") && n["extensions"].contains("EXT_mesh_gpu_instancing")) {
        ++gpuNodes;
        copies += size_t(doc["accessors"][int(n["extensions"]["EXT_mesh_gpu_instancing"]["attributes"]["TRANSLATION"])]["count"]);
      }
    ASSERT_EQ(gpuNodes, 1u);
    ASSERT_GT(copies, 1u);
    prt::Scene s;
    std::string error;
    ASSERT_TRUE(prt::loadGltf(kSamples + "/" + rel, prt::LoadOptions(), &s, &error)) << error;
    ASSERT_EQ(s.instances.size(), copies);
    // All instances share one primitive and all sit at distinct places.
    std::vector<prt::Vec3d> centres;
    for (const prt::Instance& in : s.instances) {
      EXPECT_EQ(in.primitive, s.instances[0].primitive);
      centres.push_back(in.world.transformPoint({0, 0, 0}));
    }
    for (size_t i = 0; i < centres.size(); ++i)
      for (size_t j = i + 1; j < centres.size(); ++j) {
        const double d =
            std::abs(centres[i][0] - centres[j][0]) + std::abs(centres[i][1] - centres[j][1]) + std::abs(centres[i][2] - centres[j][2]);
        EXPECT_GT(d, 1e-3) << i << " " << j;
      }
  }
}

TEST(Samples, SpecialCasesOfTheSampleSet) {
  std::vector<std::string> warnings;
  // Percent-encoded URI with spaces: "Box With Spaces.gltf" refers to "Box%20With%20Spaces.bin".
  EXPECT_EQ(load("Box With Spaces/glTF/Box With Spaces.gltf").points.size(), 24u);
  // Interleaved byteStride and an embedded data: URI give the same box as the plain file.
  const WorldPoints box = load("Box/glTF/Box.gltf");
  for (const char* rel : {"BoxInterleaved/glTF/BoxInterleaved.gltf", "Box/glTF-Embedded/Box.gltf", "Box/glTF-Binary/Box.glb"}) {
    const WorldPoints b = load(rel);
    EXPECT_EQ(b.points.size(), box.points.size()) << rel;
    EXPECT_LT(directedHausdorff(b, box), 1e-6) << rel;
  }
  // KHR_mesh_quantization: the quantized Duck matches the float Duck within its 16-bit quantization.
  const WorldPoints duck = load("Duck/glTF/Duck.gltf"), q = load("Duck/glTF-Quantized/Duck.gltf");
  ASSERT_EQ(q.points.size(), duck.points.size());
  EXPECT_LT(directedHausdorff(q, duck), 1e-3 * duck.diagonal);
  // Sparse accessor: SimpleSparseAccessor displaces 3 vertices of its grid (y 0 and 1) up to y = 2, 3 and 4;
  // its accessor's max says 4 (read without the sparse values the grid tops out at 1).
  const WorldPoints sp = load("SimpleSparseAccessor/glTF/SimpleSparseAccessor.gltf");
  double maxY = -1e300;
  for (const auto& p : sp.points) maxY = std::max(maxY, p[1]);
  EXPECT_EQ(maxY, 4.0);
  // Skins and morph targets: one warning each.
  load("RiggedSimple/glTF/RiggedSimple.gltf", &warnings);
  EXPECT_EQ(std::count_if(warnings.begin(), warnings.end(), [](const std::string& w) { return w.find("rest pose") != std::string::npos; }),
            1);
  load("AnimatedMorphCube/glTF/AnimatedMorphCube.gltf", &warnings);
  EXPECT_EQ(std::count_if(warnings.begin(), warnings.end(), [](const std::string& w) { return w.find("morph") != std::string::npos; }), 1);
  // Several scenes: --scene picks one, the default is the file's "scene".
  prt::Scene s0, s1;
  std::string error;
  prt::LoadOptions lo;
  lo.scene = 0;
  ASSERT_TRUE(prt::loadGltf(kSamples + "/MultipleScenes/glTF/MultipleScenes.gltf", lo, &s0, &error)) << error;
  lo.scene = 1;
  ASSERT_TRUE(prt::loadGltf(kSamples + "/MultipleScenes/glTF/MultipleScenes.gltf", lo, &s1, &error)) << error;
  ASSERT_EQ(s0.instances.size(), 1u);
  ASSERT_EQ(s1.instances.size(), 1u);
  EXPECT_EQ(s0.instances[0].node, 0);
  EXPECT_EQ(s1.instances[0].node, 1);
  lo.scene = -1;  // the file's "scene": 1
  ASSERT_TRUE(prt::loadGltf(kSamples + "/MultipleScenes/glTF/MultipleScenes.gltf", lo, &s0, &error)) << error;
  ASSERT_EQ(s0.instances.size(), 1u);
  EXPECT_EQ(s0.instances[0].node, 1);
  lo.scene = 2;
  EXPECT_FALSE(prt::loadGltf(kSamples + "/MultipleScenes/glTF/MultipleScenes.gltf", lo, &s1, &error));
  EXPECT_NE(error.find("scene 2 does not exist"), std::string::npos) << error;
}

// Hand-made broken glTF files, one per kind of damage: each must fail with one message naming the file, the
// glTF object and the problem, a non-zero exit from the CLI, and nothing written. Plus the repairs that are
// only warnings (degenerate triangles, zero normals), the limits, and extensions.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>

#include <array>
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>

#include "prt/gltf/gltf_loader.h"
#include "prt/app/pipeline.h"
#include "prt/testing/ply_loader.h"
#include "test_util.h"

using nlohmann::json;
using testutil::run;

namespace {

using testutil::appendBytes;
using testutil::kExe;

// A valid one-triangle document: accessors[0] POSITION (float VEC3, bufferViews[0]), accessors[1] NORMAL
// (bufferViews[1]), accessors[2] indices (unsigned short, bufferViews[2]); buffers[0] is "tri.bin".
struct Doc {
  json j;
  std::string bin;
};

Doc triangle() {
  Doc d;
  const float p[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  for (float v : p) appendBytes(d.bin, v);
  for (int i = 0; i < 3; ++i) {
    appendBytes(d.bin, 0.0f);
    appendBytes(d.bin, 0.0f);
    appendBytes(d.bin, 1.0f);
  }
  for (uint16_t i : {0, 1, 2, 0}) appendBytes(d.bin, i);  // 3 indices + padding
  d.j = json::parse(R"({
    "asset": {"version": "2.0"},
    "scene": 0,
    "scenes": [{"nodes": [0]}],
    "nodes": [{"mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2}]}],
    "accessors": [
      {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
      {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"},
      {"bufferView": 2, "componentType": 5123, "count": 3, "type": "SCALAR"}
    ],
    "bufferViews": [
      {"buffer": 0, "byteOffset": 0, "byteLength": 36},
      {"buffer": 0, "byteOffset": 36, "byteLength": 36},
      {"buffer": 0, "byteOffset": 72, "byteLength": 6}
    ],
    "buffers": [{"uri": "tri.bin", "byteLength": 80}]
  })");
  return d;
}

// Writes doc as dir/name (.gltf with dir/tri.bin beside it, or .glb with the buffer in its BIN chunk).
std::string write(const testutil::TempDir& dir, const std::string& name, Doc d) {
  const std::string path = dir.file(name);
  if (name.size() > 4 && name.substr(name.size() - 4) == ".glb") {
    d.j["buffers"][0].erase("uri");
    std::string js = d.j.dump();
    while (js.size() % 4) js.push_back(' ');
    while (d.bin.size() % 4) d.bin.push_back('\0');
    std::string glb = "glTF";
    appendBytes(glb, uint32_t(2));
    appendBytes(glb, uint32_t(12 + 8 + js.size() + 8 + d.bin.size()));
    appendBytes(glb, uint32_t(js.size()));
    appendBytes(glb, uint32_t(0x4E4F534A));
    glb += js;
    appendBytes(glb, uint32_t(d.bin.size()));
    appendBytes(glb, uint32_t(0x004E4942));
    glb += d.bin;
    testutil::writeAll(path, glb);
  } else {
    testutil::writeAll(path, d.j.dump(1));
    testutil::writeAll(dir.file("tri.bin"), d.bin);
  }
  return path;
}

// The file must be refused by the pipeline and by the CLI, with every fragment in the one message, and no
// output written.
void expectRefused(const std::string& input, const std::vector<std::string>& fragments, const prt::LoadLimits& limits = prt::LoadLimits()) {
  SCOPED_TRACE(input);
  testutil::TempDir out;
  prt::PipelineOptions o;
  o.input = input;
  o.output = out.file("out.json");
  o.settings.samples = 4;
  o.limits = limits;
  // Refused before anything big is allocated: the peak memory of this process (a test of its own under
  // CTest) grows by less than 1 GiB. The absurd counts below asked for 1.2-9.4 GB before they were checked;
  // what the loader may decode before its budget stops it (64 MiB + 64 x the buffers' bytes, 110 MB for
  // big.gltf) takes up to 3x that under AddressSanitizer (shadow memory, and freed blocks held in quarantine).
  struct rusage before, after;
  ::getrusage(RUSAGE_SELF, &before);
  const prt::PipelineResult r = prt::runBakePipeline(o);
  ::getrusage(RUSAGE_SELF, &after);
  EXPECT_FALSE(r.ok);
  EXPECT_LT(after.ru_maxrss - before.ru_maxrss, 1 << 20) << "KiB of peak memory to refuse " << input;
  EXPECT_EQ(r.error.find('\n'), std::string::npos) << "one line: " << r.error;
  EXPECT_EQ(r.error.rfind(input + ": ", 0), 0u) << "must start with the file: " << r.error;
  for (const std::string& f : fragments) EXPECT_NE(r.error.find(f), std::string::npos) << "missing \"" << f << "\" in: " << r.error;
  EXPECT_TRUE(std::filesystem::is_empty(out.path));

  const auto c = run({kExe, "bake", input, "-o", out.file("cli.json"), "--samples", "4", "-q", "--max-vertices",
                      std::to_string(limits.maxSceneVertices), "--max-accessor-elements", std::to_string(limits.maxElements)});
  EXPECT_EQ(c.status, 1) << c.output;  // an input that cannot be used, good options
  EXPECT_NE(c.output.find("prtbake: error: " + r.error), std::string::npos) << c.output;
  EXPECT_TRUE(std::filesystem::is_empty(out.path));
}

bool warned(const prt::PipelineResult& r, const std::string& warning) {
  return std::find(r.warnings.begin(), r.warnings.end(), warning) != r.warnings.end();
}

prt::Scene loadOk(const std::string& path) {
  prt::Scene s;
  std::string error;
  EXPECT_TRUE(prt::loadGltf(path, prt::LoadOptions(), &s, &error)) << error;
  return s;
}

}  // namespace

TEST(Broken, TheValidBaseFileLoads) {
  testutil::TempDir dir;
  for (const char* name : {"ok.gltf", "ok.glb"}) {
    const prt::Scene s = loadOk(write(dir, name, triangle()));
    ASSERT_EQ(s.instances.size(), 1u);
    EXPECT_EQ(s.primitives[0].triangles.size(), 3u);
    EXPECT_TRUE(s.warnings.empty());
  }
}

TEST(Broken, MalformedJson) {
  testutil::TempDir dir;
  const std::string path = dir.file("bad.gltf");
  testutil::writeAll(path, "{\"asset\": {\"version\": \"2.0\"}, \"meshes\": [");
  expectRefused(path, {"malformed JSON", "parse error"});
  testutil::writeAll(path, "{\"asset\": {\"version\": \"2.0\"},, }");
  expectRefused(path, {"malformed JSON", "column"});
  // The bytes the parser stopped at are quoted as \xNN (a BOM after a space put raw non-UTF-8 in the message).
  testutil::writeAll(path, " \xEF\xBB\xBF{\"asset\": {\"version\": \"2.0\"}}");
  expectRefused(path, {"malformed JSON", "\\xEF"});
}

// The input must be a regular file: a directory, or a FIFO (which hung the bake waiting for a writer).
TEST(Broken, InputThatIsNotARegularFile) {
  testutil::TempDir dir;
  std::filesystem::create_directory(dir.file("d.gltf"));
  expectRefused(dir.file("d.gltf"), {"is a directory, not a glTF file"});
  ASSERT_EQ(::mkfifo(dir.file("f.gltf").c_str(), 0600), 0);
  expectRefused(dir.file("f.gltf"), {"not a regular file"});
}

TEST(Broken, DeeplyNestedJson) {
  // tinygltf parses extras recursively: 20,000 levels overflowed its stack. Refused before it parses.
  testutil::TempDir dir;
  Doc d = triangle();
  const std::string path = write(dir, "deep.gltf", d);
  std::string text = testutil::readAll(path);
  ASSERT_EQ(text.back(), '}');
  text.pop_back();
  text += ", \"extras\": " + std::string(20000, '[') + std::string(20000, ']') + "}";
  testutil::writeAll(path, text);
  expectRefused(path, {"nested more than 128 levels"});
  // Nesting within the limit is fine, and brackets inside strings are not nesting.
  d.j["extras"] = json::parse(std::string(100, '[') + std::string(100, ']'));
  d.j["asset"]["copyright"] = std::string(500, '[') + "\"\\\"" + std::string(500, '{');
  loadOk(write(dir, "ok.gltf", d));
  // A string ending in an escaped backslash ends there: 129 real levels after it are refused (a scan that
  // took \\" for an escaped quote would stay in the string and miss them); brackets after an escaped quote
  // are still in the string.
  d.j["asset"]["copyright"] = "a\\";
  d.j["extras"] = json::parse(std::string(129, '[') + std::string(129, ']'));
  expectRefused(write(dir, "bs.gltf", d), {"nested more than 128 levels"});
  d.j["asset"]["copyright"] = "\"" + std::string(300, '[');
  d.j["extras"] = json::parse(std::string(100, '[') + std::string(100, ']'));
  loadOk(write(dir, "q.gltf", d));
  // A long array of objects: the depth check made nlohmann's parser quadratic in its length (400,000 empty
  // objects, 1.2 MB, took 45 s; a 12 MB file would have taken hours).
  // Linear, not quadratic: 4x the objects take well under 8x the time (a quadratic parse takes 16x), measured
  // in one run so that the machine's speed cancels out, as the loading thread's CPU time (not wall time, which
  // other processes on a shared machine stretch), the best of two loads.
  auto loadSeconds = [&](int objects) {
    d.j["extras"] = json::array();
    for (int i = 0; i < objects; ++i) d.j["extras"].push_back(json::object());
    const std::string wide = write(dir, "wide.gltf", d);
    auto cpu = [] {
      timespec t{};
      clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
      return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
    };
    double best = 1e300;
    for (int k = 0; k < 2; ++k) {
      const double start = cpu();
      loadOk(wide);
      best = std::min(best, cpu() - start);
    }
    return best;
  };
  const double small = loadSeconds(100000), large = loadSeconds(400000);
  EXPECT_LT(large, 8 * small + 0.2) << small << " s for 100,000 objects, " << large << " s for 400,000";
}

// tinygltf gives every buffer without a uri in a .glb a copy of the BIN chunk: 9,000 such buffers in a
// 1.3 MB file took 9.4 GB and aborted on bad_alloc. Only buffers[0] may stand for the BIN chunk, and all
// buffers together (the same external file listed twice counts twice) are under the file size limit.
TEST(Broken, BuffersWithoutUriAndTheirTotalSize) {
  testutil::TempDir dir;
  Doc d = triangle();
  d.j["buffers"].push_back({{"byteLength", 80}});
  expectRefused(write(dir, "second.glb", d), {"buffers[1]: has no uri (only buffers[0] of a .glb"});
  expectRefused(write(dir, "second.gltf", d), {"buffers[1]: has no uri"});
  // One 1 MiB file listed 4,096 times besides the triangle's: 80 bytes over the 4 GiB limit, from a 200 KB file.
  testutil::writeAll(dir.file("mib.bin"), std::string(1 << 20, '\0'));
  Doc e = triangle();
  for (int i = 0; i < 4096; ++i) e.j["buffers"].push_back({{"uri", "mib.bin"}, {"byteLength", 1 << 20}});
  expectRefused(write(dir, "many.gltf", e),
                {"buffers[4096]: the buffers would hold 4294967376 bytes in all, over the limit of 4294967296"});
}

// tinygltf skips a core property of the wrong JSON type as if absent, stores indices as `int` (2^32 + 2
// would become 2) and reads a negative offset as 0: each would bake the wrong data without a word.
TEST(Broken, CorePropertiesOfTheWrongTypeOrRange) {
  testutil::TempDir dir;
  struct Case {
    std::function<void(json&)> damage;
    std::vector<std::string> fragments;
  };
  const uint64_t wrap = (uint64_t(1) << 32) + 2;
  const std::vector<Case> cases = {
      {[&](json& j) { j["nodes"][0]["mesh"] = wrap; }, {"nodes[0]: mesh 4294967298 is not an integer in [0, 2^31)"}},
      {[&](json& j) { j["accessors"][1]["type"] = "vec3"; }, {"accessors[1]: type \"vec3\" is not one of SCALAR, VEC2"}},
      {[&](json& j) { j["accessors"][1].erase("type"); }, {"accessors[1]: the required property \"type\" is missing"}},
      {[&](json& j) { j["accessors"][2].erase("componentType"); }, {"accessors[2]: the required property \"componentType\" is missing"}},
      {[&](json& j) { j["accessors"][0].erase("count"); }, {"accessors[0]: the required property \"count\" is missing"}},
      {[&](json& j) { j["scene"] = wrap; }, {"scene 4294967298"}},
      {[&](json& j) { j["meshes"][0]["primitives"][0]["indices"] = wrap; }, {"meshes[0].primitives[0]: indices 4294967298"}},
      {[&](json& j) { j["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = wrap; },
       {"meshes[0].primitives[0].attributes: POSITION 4294967298"}},
      {[&](json& j) { j["meshes"][0]["primitives"][0]["indices"] = -5; }, {"indices -5"}},
      {[&](json& j) { j["meshes"][0]["primitives"][0]["mode"] = -3; }, {"mode -3"}},
      {[&](json& j) { j["meshes"][0]["primitives"][0]["mode"] = "0"; }, {"mode \"0\" is not an integer"}},
      {[&](json& j) { j["accessors"][1]["byteOffset"] = -12; }, {"accessors[1]: byteOffset -12 is not an integer in [0, 2^63)"}},
      {[&](json& j) { j["accessors"][0]["byteOffset"] = "12"; }, {"accessors[0]: byteOffset \"12\""}},
      {[&](json& j) { j["accessors"][0]["bufferView"] = -2; }, {"accessors[0]: bufferView -2"}},
      {[&](json& j) { j["accessors"][0]["count"] = 0; }, {"accessors[0]: count 0 is not an integer in [1, 2^63)"}},
      {[&](json& j) { j["accessors"][0]["normalized"] = 1; }, {"accessors[0]: normalized 1 is not true or false"}},
      {[&](json& j) { j["bufferViews"][1]["byteOffset"] = -36; }, {"bufferViews[1]: byteOffset -36"}},
      {[&](json& j) { j["nodes"][0]["scale"] = "0.5"; }, {"nodes[0]: scale \"0.5\" is not an array of 3 numbers"}},
      {[&](json& j) {
         j["nodes"][0]["rotation"] = json::array({0, 0, 1});
       },
       {"nodes[0]: rotation [0,0,1] is not an array of 4 numbers"}},
      {[&](json& j) { j["nodes"][0]["children"] = json::array({-1}); }, {"nodes[0]: children [-1]"}},
      {[&](json& j) { j["scenes"][0]["nodes"] = 0; }, {"scenes[0]: nodes 0 is not an array of integers"}},
      {[&](json& j) { j["meshes"] = json::object(); }, {"meshes is not an array"}},
      // References tinygltf refuses with messages that do not say which object.
      {[&](json& j) { j["meshes"][0]["primitives"][0]["indices"] = 7; },
       {"meshes[0].primitives[0]: indices 7 does not exist (3 accessors)"}},
      {[&](json& j) { j["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = 9; },
       {"meshes[0].primitives[0].attributes: NORMAL 9 does not exist (3 accessors)"}},
      {[&](json& j) { j["scene"] = 1; }, {"the document: scene 1 does not exist (1 scenes)"}},
      {[&](json& j) { j["accessors"][1]["componentType"] = 5124; }, {"accessors[1]: componentType 5124 is not a glTF component type"}},
      {[&](json& j) { j["bufferViews"][0]["byteStride"] = 256; }, {"bufferViews[0]: byteStride 256 is not a multiple of 4 in [4, 252]"}},
      {[&](json& j) { j["bufferViews"][0]["byteStride"] = 6; }, {"bufferViews[0]: byteStride 6"}},
      // The version, the extension lists, the node matrices.
      {[&](json& j) { j["asset"]["version"] = "3.0"; }, {"asset.version \"3.0\": not a glTF 2.0 file"}},
      {[&](json& j) { j["asset"]["version"] = "1.0"; }, {"asset.version \"1.0\""}},
      {[&](json& j) { j["asset"]["minVersion"] = "2.1"; }, {"asset.minVersion \"2.1\""}},
      {[&](json& j) { j["asset"].erase("version"); }, {"asset.version is missing"}},
      {[&](json& j) { j["extensionsRequired"] = "KHR_draco_mesh_compression"; }, {"extensionsRequired is not an array of strings"}},
      {[&](json& j) { j["nodes"][0]["matrix"] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0.5, 0, 0, 0, 1}; }, {"nodes[0]: matrix is not affine"}},
      {[&](json& j) {
         j["nodes"][0]["matrix"] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
         j["nodes"][0]["scale"] = {2, 2, 2};
       },
       {"nodes[0]: has both a matrix and scale"}},
      {[&](json& j) { j["accessors"][2] = 7; }, {"accessors[2] is not an object"}},
      {[&](json& j) {
         j["accessors"][0]["sparse"] = {
             {"count", wrap}, {"indices", {{"bufferView", 2}, {"componentType", 5123}}}, {"values", {{"bufferView", 0}}}};
       },
       {"accessors[0].sparse: count 4294967298 is not an integer in [1, 2^31)"}},
      {[&](json& j) {
         j["accessors"][0]["sparse"] = {
             {"count", 1}, {"indices", {{"bufferView", 2}, {"componentType", 5123}}}, {"values", {{"bufferView", 0}, {"byteOffset", -12}}}};
       },
       {"accessors[0].sparse.values: byteOffset -12"}},
  };
  for (const Case& c : cases) {
    Doc d = triangle();
    c.damage(d.j);
    expectRefused(write(dir, "p.gltf", d), c.fragments);
  }
  // A later minor version is a glTF 2.0 file.
  Doc d = triangle();
  d.j["asset"]["version"] = "2.1";
  loadOk(write(dir, "p.gltf", d));
}

// Every core reference resolves, including those the bake never reads (the baked glTF copies them, and a
// dangling one made it an invalid file): materials, textures, images, samplers, skins, cameras, animations,
// morph targets, buffer views, buffers, and those of the extensions that hold references (material
// extensions' textures, texture extensions' images, punctual lights). Each message names the object, the
// property and the array.
TEST(Broken, DanglingReferencesAreRefusedNamingTheObject) {
  testutil::TempDir dir;
  struct Case {
    std::function<void(json&)> damage;
    std::string fragment;
  };
  auto prim = [](json& j) -> json& { return j["meshes"][0]["primitives"][0]; };
  const std::vector<Case> cases = {
      {[&](json& j) { prim(j)["material"] = 0; }, "meshes[0].primitives[0]: material 0 does not exist (0 materials)"},
      {[&](json& j) {
         prim(j)["targets"] = {{{"POSITION", 3}}};
       },
       "meshes[0].primitives[0].targets[0]: POSITION 3 does not exist (3 accessors)"},
      {[&](json& j) { j["nodes"][0]["camera"] = 0; }, "nodes[0]: camera 0 does not exist (0 cameras)"},
      {[&](json& j) { j["nodes"][0]["skin"] = 2; }, "nodes[0]: skin 2 does not exist (0 skins)"},
      {[&](json& j) {
         j["scenes"][0]["nodes"] = {0, 4};
       },
       "scenes[0]: nodes[1] 4 does not exist (1 nodes)"},
      {[&](json& j) { j["accessors"][1]["bufferView"] = 3; }, "accessors[1]: bufferView 3 does not exist (3 bufferViews)"},
      {[&](json& j) { j["bufferViews"][2]["buffer"] = 1; }, "bufferViews[2]: buffer 1 does not exist (1 buffers)"},
      {[&](json& j) {
         j["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
         prim(j)["material"] = 0;
       },
       "materials[0].pbrMetallicRoughness.baseColorTexture: index 0 does not exist (0 textures)"},
      {[&](json& j) {
         j["materials"] = {{{"normalTexture", {{"index", 1.5}}}}};
       },
       "materials[0].normalTexture: index 1.5 is not an integer"},
      {[&](json& j) {
         j["textures"] = {{{"source", 0}}};
       },
       "textures[0]: source 0 does not exist (0 images)"},
      {[&](json& j) {
         j["textures"] = {{{"sampler", 1}}};
         j["samplers"] = {json::object()};
       },
       "textures[0]: sampler 1 does not exist (1 samplers)"},
      {[&](json& j) {
         j["images"] = {{{"bufferView", 5}, {"mimeType", "image/png"}}};
       },
       "images[0]: bufferView 5 does not exist (3 bufferViews)"},
      {[&](json& j) {
         j["skins"] = {{{"joints", {0, 1}}}};
       },
       "skins[0]: joints[1] 1 does not exist (1 nodes)"},
      {[&](json& j) {
         j["skins"] = {{{"joints", {0}}, {"skeleton", 3}}};
       },
       "skins[0]: skeleton 3 does not exist (1 nodes)"},
      {[&](json& j) {
         j["skins"] = {{{"joints", {0}}, {"inverseBindMatrices", "0"}}};
       },
       "skins[0]: inverseBindMatrices \"0\" is not an integer"},
      {[&](json& j) {
         j["animations"] = {{{"channels", {{{"sampler", 1}, {"target", {{"node", 0}, {"path", "translation"}}}}}},
                             {"samplers", {{{"input", 0}, {"output", 0}}}}}};
       },
       "animations[0].channels[0]: sampler 1 does not exist (1 samplers)"},
      {[&](json& j) {
         j["animations"] = {{{"channels", {{{"sampler", 0}, {"target", {{"node", 2}, {"path", "translation"}}}}}},
                             {"samplers", {{{"input", 0}, {"output", 0}}}}}};
       },
       "animations[0].channels[0].target: node 2 does not exist (1 nodes)"},
      {[&](json& j) {
         j["animations"] = {{{"channels", {{{"sampler", 0}, {"target", {{"node", 0}, {"path", "translation"}}}}}},
                             {"samplers", {{{"input", 0}, {"output", 9}}}}}};
       },
       "animations[0].samplers[0]: output 9 does not exist (3 accessors)"},
      // The references of extensions that hold them.
      {[&](json& j) {
         j["materials"] = {{{"extensions", {{"KHR_materials_clearcoat", {{"clearcoatTexture", {{"index", 2}}}}}}}}};
       },
       "materials[0].extensions.KHR_materials_clearcoat.clearcoatTexture: index 2 does not exist (0 textures)"},
      {[&](json& j) {
         j["textures"] = {{{"extensions", {{"KHR_texture_basisu", {{"source", 4}}}}}}};
       },
       "textures[0].extensions.KHR_texture_basisu: source 4 does not exist (0 images)"},
      {[&](json& j) {
         j["extensions"] = {{"KHR_lights_punctual", {{"lights", {{{"type", "point"}}}}}}};
         j["nodes"][0]["extensions"] = {{"KHR_lights_punctual", {{"light", 1}}}};
       },
       "nodes[0].extensions.KHR_lights_punctual: light 1 does not exist (1 lights)"},
      {[&](json& j) {
         j["nodes"][0]["extensions"] = {{"KHR_lights_punctual", {{"light", 0}}}};
       },
       "nodes[0].extensions.KHR_lights_punctual: light 0 does not exist (0 lights)"},
  };
  for (const Case& c : cases) {
    Doc d = triangle();
    c.damage(d.j);
    expectRefused(write(dir, "r.gltf", d), {c.fragment});
  }
  // The same objects with references that resolve load (and bake) as before.
  Doc d = triangle();
  d.j["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
  prim(d.j)["material"] = 0;
  d.j["samplers"] = {json::object()};
  d.j["textures"] = {{{"sampler", 0}}};
  d.j["animations"] = {{{"channels", {{{"sampler", 0}, {"target", {{"node", 0}, {"path", "translation"}}}}}},
                        {"samplers", {{{"input", 0}, {"output", 0}}}}}};
  d.j["materials"][0]["extensions"] = {{"KHR_materials_clearcoat", {{"clearcoatTexture", {{"index", 0}}}, {"clearcoatFactor", 1.0}}}};
  loadOk(write(dir, "r.gltf", d));
}

TEST(Broken, DataUrisAndImageFiles) {
  testutil::TempDir dir;
  auto dataUri = [](Doc d, const std::string& uri) {
    d.j["buffers"][0]["uri"] = uri;
    return d;
  };
  const Doc base = triangle();
  const std::string b64 = "data:application/octet-stream;base64,";
  expectRefused(write(dir, "u.gltf", dataUri(base, "data:application/octet-stream,AAAA")), {"buffers[0]", "not base64"});
  expectRefused(write(dir, "u.gltf", dataUri(base, b64 + "@@@@!!!!")), {"buffers[0]", "not valid base64"});
  expectRefused(write(dir, "u.gltf", dataUri(base, b64 + "AAA")), {"buffers[0]", "not valid base64"});
  // A data: URI of the wrong length is one short message, not tinygltf's quote of the whole URI.
  const std::string long64 = b64 + std::string(4000, 'A');
  Doc d = dataUri(base, long64);
  const std::string path = write(dir, "u.gltf", d);
  expectRefused(path, {"buffers[0]", "its data: URI holds 3000 bytes, not its byteLength 80"});
  // An image whose uri is a directory (tinygltf would read it as a file of 2^63 bytes and abort).
  d = triangle();
  d.j["images"] = json::parse(R"([{"uri": "."}])");
  expectRefused(write(dir, "i.gltf", d), {"images[0]", "is not a file"});
  // A missing image is only tinygltf's warning: the bake does not read images.
  d.j["images"] = json::parse(R"([{"uri": "missing.png"}])");
  loadOk(write(dir, "i.gltf", d));
  // tinygltf decodes "%zz" to a NUL (so it would open "tri.bin" for "tri.bin%zz"): refused, so the file
  // checked is always the file read.
  d.j["images"] = json::parse(R"([{"uri": "sub%zz"}])");
  expectRefused(write(dir, "i.gltf", d), {"images[0]", "malformed percent-escape"});
  // tinygltf opens a data: URI of a type it does not decode (image/webp, or none) as a file name; the loader
  // lets it read no image at all (the bake needs none), so not even a folder of that name is opened.
  std::filesystem::create_directory(dir.file("data:x"));
  for (const char* uri : {"data:x", "data:image/webp;base64,AAAA"}) {
    d.j["images"] = json::array({{{"uri", uri}}});
    loadOk(write(dir, "i.gltf", d));
  }
  d.j.erase("images");
  testutil::writeAll(dir.file("tri.bin%zz"), d.bin);
  d.j["buffers"][0]["uri"] = "tri.bin%zz";
  testutil::writeAll(dir.file("b.gltf"), d.j.dump());
  expectRefused(dir.file("b.gltf"), {"buffers[0]", "malformed percent-escape"});
  d.j["buffers"][0]["uri"] = "tri.bin%00";
  testutil::writeAll(dir.file("b.gltf"), d.j.dump());
  expectRefused(dir.file("b.gltf"), {"buffers[0]", "malformed percent-escape"});
  expectRefused(write(dir, "u.gltf", dataUri(base, "data:image/svg+xml;base64,AAAA")),
                {"buffers[0]", "type \"image/svg+xml\" is not supported"});
}

TEST(Broken, PlusInAFileUriIsAPlus) {
  // RFC 3986: '+' in a path is itself (tinygltf alone would open "tri x.bin").
  testutil::TempDir dir;
  Doc d = triangle();
  d.j["buffers"][0]["uri"] = "tri+x.bin";
  const std::string path = dir.file("plus.gltf");
  testutil::writeAll(path, d.j.dump());
  testutil::writeAll(dir.file("tri+x.bin"), d.bin);
  const prt::Scene s = loadOk(path);
  EXPECT_EQ(s.primitives.size(), 1u);
  // "%2B" is a plus too, and a space must be written "%20".
  d.j["buffers"][0]["uri"] = "tri%2Bx.bin";
  testutil::writeAll(path, d.j.dump());
  loadOk(path);
  std::filesystem::rename(dir.file("tri+x.bin"), dir.file("tri x.bin"));
  d.j["buffers"][0]["uri"] = "tri+x.bin";
  testutil::writeAll(path, d.j.dump());
  expectRefused(path, {"buffers[0]", "cannot open its file", "tri+x.bin"});
  d.j["buffers"][0]["uri"] = "tri%20x.bin";
  testutil::writeAll(path, d.j.dump());
  loadOk(path);
}

TEST(Broken, TruncatedAndOversizedGlb) {
  testutil::TempDir dir;
  const std::string good = testutil::readAll(write(dir, "ok.glb", triangle()));
  const std::string path = dir.file("t.glb");
  testutil::writeAll(path, good.substr(0, good.size() - 10));
  expectRefused(path, {"truncated .glb", std::to_string(good.size()) + " bytes"});
  testutil::writeAll(path, good.substr(0, 14));
  expectRefused(path, {"truncated .glb"});
  testutil::writeAll(path, good + std::string(64, '\0'));
  expectRefused(path, {"oversized .glb", std::to_string(good.size() + 64)});
  // The header is consistent but the JSON chunk claims more bytes than the file has.
  std::string bad = good;
  const uint32_t huge = 0xfffffff0u;
  std::memcpy(&bad[12], &huge, 4);
  testutil::writeAll(path, bad);
  expectRefused(path, {"JSON chunk"});
  // After the JSON chunk: a second BIN chunk, a BIN chunk shorter than buffers[0], none at all (tinygltf's
  // messages named no buffer), and a chunk running past the end. The total length in the header is kept.
  auto glb = [&](const std::string& chunks) {
    uint32_t jsonLength;
    std::memcpy(&jsonLength, &good[12], 4);
    std::string out = good.substr(0, 20 + jsonLength) + chunks;
    const uint32_t total = uint32_t(out.size());
    std::memcpy(&out[8], &total, 4);
    testutil::writeAll(path, out);
    return path;
  };
  auto chunk = [](uint32_t type, const std::string& data) {
    std::string c(8, '\0');
    const uint32_t length = uint32_t(data.size());
    std::memcpy(&c[0], &length, 4);
    std::memcpy(&c[4], &type, 4);
    return c + data;
  };
  uint32_t jsonLength;
  std::memcpy(&jsonLength, &good[12], 4);
  const std::string bin = good.substr(20 + jsonLength + 8);
  constexpr uint32_t kBin = 0x004E4942u, kOther = 0x12345678u;
  loadOk(glb(chunk(kBin, bin) + chunk(kOther, "abcd")));  // unknown chunks are skipped
  expectRefused(glb(chunk(kBin, bin) + chunk(kBin, bin)), {"a second BIN chunk"});
  expectRefused(glb(chunk(kBin, bin.substr(0, 40))), {"buffers[0]: byteLength 80 is more than the .glb's BIN chunk holds (40 bytes)"});
  expectRefused(glb(chunk(kOther, bin)), {"buffers[0]: has no uri, and the .glb has no BIN chunk"});
  expectRefused(glb(chunk(kBin, bin).substr(0, 50)), {"truncated .glb: a chunk at byte"});
}

TEST(Broken, MissingOrShortBufferFile) {
  testutil::TempDir dir;
  const std::string path = write(dir, "m.gltf", triangle());
  std::filesystem::remove(dir.file("tri.bin"));
  expectRefused(path, {"buffers[0]", "cannot open", "tri.bin"});
  Doc d = triangle();
  d.bin.resize(50);
  write(dir, "m.gltf", d);
  expectRefused(path, {"buffers[0]", "50 bytes", "byteLength 80"});
}

TEST(Broken, BufferShorterThanItsViews) {
  testutil::TempDir dir;
  Doc d = triangle();
  d.j["buffers"][0]["byteLength"] = 30;
  d.bin.resize(30);
  expectRefused(write(dir, "v.gltf", d), {"bufferViews[0]", "range [0, 36) is outside buffers[0] (30 bytes)"});
  d = triangle();
  d.j["bufferViews"][2]["byteOffset"] = uint64_t(1) << 62;  // overflowing offset
  expectRefused(write(dir, "v.gltf", d), {"bufferViews[2]", "outside buffers[0]"});
}

TEST(Broken, AccessorOutOfRangeOfItsView) {
  testutil::TempDir dir;
  Doc d = triangle();
  d.j["accessors"][1]["byteOffset"] = 12;
  expectRefused(write(dir, "a.gltf", d), {"accessors[1]", "bufferViews[1]", "which has 36"});
  d = triangle();
  d.j["accessors"][0]["count"] = 4;
  d.j["accessors"][1]["count"] = 4;
  expectRefused(write(dir, "a.gltf", d), {"accessors[0]", "bufferViews[0]"});
  d = triangle();
  d.j["bufferViews"][0]["byteStride"] = 200;  // interleaved stride beyond the view
  expectRefused(write(dir, "a.gltf", d), {"accessors[0]", "bufferViews[0]"});
}

TEST(Broken, IndexOutOfRange) {
  testutil::TempDir dir;
  Doc d = triangle();
  const uint16_t seven = 7;
  std::memcpy(&d.bin[72 + 2], &seven, 2);
  expectRefused(write(dir, "i.gltf", d), {"accessors[2]", "index 7 at position 1", "out of range (3 vertices)"});
  expectRefused(write(dir, "i.glb", d), {"accessors[2]", "index 7"});
}

TEST(Broken, NonFinitePosition) {
  testutil::TempDir dir;
  for (float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    Doc d = triangle();
    std::memcpy(&d.bin[4 * 4], &bad, 4);  // vertex 1, y
    expectRefused(write(dir, "n.gltf", d), {"accessors[0]", "POSITION of vertex 1 is not finite"});
  }
}

TEST(Broken, WorldPositionsBeyondWhatEmbreeTraces) {
  // Finite in the mesh, but moved beyond Embree's range (1.8e18) or past the float range by the node.
  testutil::TempDir dir;
  for (double t : {1e19, 1e39}) {
    Doc d = triangle();
    d.j["nodes"][0]["translation"] = {t, 0.0, 0.0};
    expectRefused(write(dir, "w.gltf", d), {"node 0: vertex 0 of its mesh is at (" + std::string(t == 1e19 ? "1e+19" : "1e+39"),
                                            "beyond the +-1e18 that can be traced"});
  }
  Doc d = triangle();
  d.j["nodes"][0]["translation"] = {1e12, 0.0, 0.0};  // far, but traceable
  loadOk(write(dir, "w.gltf", d));
  testutil::TempDir out;
  EXPECT_TRUE(testutil::bakeFileShard(dir.file("w.gltf"), out.file("o.json"), 4).ok);
}

TEST(Broken, ZeroQuaternion) {
  // glTF rotations are unit quaternions: a zero one was silently the identity.
  testutil::TempDir dir;
  Doc d = triangle();
  d.j["nodes"][0]["rotation"] = {0, 0, 0, 0};
  expectRefused(write(dir, "q.gltf", d), {"nodes[0]: rotation is a zero quaternion"});
  d.j["nodes"][0]["rotation"] = {0, 0, 0, 0.999};  // nearly unit: normalised
  loadOk(write(dir, "q1.gltf", d));
}

TEST(Broken, NodeCycles) {
  testutil::TempDir dir;
  Doc d = triangle();
  d.j["nodes"] = json::parse(R"([{"mesh": 0, "children": [1]}, {"children": [0]}])");
  expectRefused(write(dir, "c.gltf", d), {"nodes[0]", "node cycle"});
  d.j["nodes"] = json::parse(R"([{"mesh": 0, "children": [0]}])");
  expectRefused(write(dir, "c.gltf", d), {"nodes[0]", "own child"});
  d.j["nodes"] = json::parse(R"([{"mesh": 0, "children": [1, 2]}, {"children": [2]}, {}])");
  expectRefused(write(dir, "c.gltf", d), {"nodes[2]", "two parents"});
  d.j["nodes"] = json::parse(R"([{"mesh": 0, "children": [5]}])");
  expectRefused(write(dir, "c.gltf", d), {"nodes[0]: children[0] 5 does not exist (1 nodes)"});
}

TEST(Broken, AbsurdCountsFailFastWithoutAllocating) {
  testutil::TempDir dir;
  // Billions of vertices, with no data behind them (no bufferView: the spec's "all zeros").
  Doc d = triangle();
  d.j["accessors"][0].erase("bufferView");
  d.j["accessors"][0]["count"] = uint64_t(3000000000);
  expectRefused(write(dir, "b.gltf", d), {"accessors[0]", "count 3000000000 exceeds the limit"});
  // Counts whose byte sizes overflow 64 bits.
  d = triangle();
  d.j["accessors"][0]["count"] = uint64_t(1) << 62;
  expectRefused(write(dir, "b.gltf", d), {"accessors[0]", "exceeds the limit"});
  d = triangle();
  d.j["accessors"][2]["count"] = uint64_t(0xffffffffffffffffull);
  expectRefused(write(dir, "b.gltf", d), {"accessors[2]"});
  // Settable limits: a small file over a small limit.
  prt::LoadLimits small;
  small.maxElements = 2;
  expectRefused(write(dir, "ok.gltf", triangle()), {"accessors[0]", "count 3 exceeds the limit of 2"}, small);
  prt::LoadLimits fewVertices;
  fewVertices.maxSceneVertices = 5;
  Doc two = triangle();
  two.j["nodes"] = json::parse(R"([{"mesh": 0}, {"mesh": 0}])");
  two.j["scenes"][0]["nodes"] = {0, 1};
  expectRefused(write(dir, "two.gltf", two), {"more than 5 vertices"}, fewVertices);
  // Within the element limit, but memory from no data: a 600-byte file asked for 3 GiB of zeros (2^28
  // positions without a bufferView); at most 64 MiB + 64 x its buffers' bytes.
  d = triangle();
  d.j["accessors"][0].erase("bufferView");
  d.j["accessors"][0]["count"] = uint64_t(1) << 24;
  expectRefused(write(dir, "z.gltf", d),
                {"accessors[0]", "without a bufferView", "201326592 bytes, over its limit of 67113984", "80 bytes of its buffers"});
  d.j["accessors"][0]["count"] = 3;  // a few zeros are fine (a degenerate triangle)
  loadOk(write(dir, "z.gltf", d));
  // One accessor shared by many primitives is decoded once per primitive: a 36 KB .gltf over a 360 KB
  // buffer took 1.4 GB, past --max-vertices, which was checked only after the mesh's primitives were decoded.
  Doc shared = triangle();
  shared.bin.resize(80);
  for (int i = 0; i < 1200; ++i) shared.j["meshes"][0]["primitives"].push_back(shared.j["meshes"][0]["primitives"][0]);
  expectRefused(write(dir, "s.gltf", shared), {"more than 9 vertices"}, [] {
    prt::LoadLimits l;
    l.maxSceneVertices = 9;
    return l;
  }());
  // Sharing is fine within the budget (a mesh split by material shares its POSITION), and the budget is
  // the same as for zeros: 64 MiB + 64 x the buffers' bytes.
  const prt::Scene ss = loadOk(write(dir, "s.gltf", shared));
  EXPECT_EQ(ss.primitives.size(), 1201u);
  // Past it: 30,000 vertices (720 KB of POSITION and NORMAL) shared by 200 primitives is 144 MB of copies,
  // over 64 MiB + 64 x 720 KB.
  Doc big = triangle();
  big.bin.clear();
  const size_t n = 30000;
  for (size_t v = 0; v < n; ++v)
    for (float c : {float(v % 100), float(v / 100), 0.0f}) appendBytes(big.bin, c);
  for (size_t v = 0; v < n; ++v)
    for (float c : {0.0f, 0.0f, 1.0f}) appendBytes(big.bin, c);
  big.j["buffers"][0]["byteLength"] = big.bin.size();
  big.j["bufferViews"] = json::array(
      {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", n * 12}}, {{"buffer", 0}, {"byteOffset", n * 12}, {"byteLength", n * 12}}});
  big.j["accessors"] = json::array({{{"bufferView", 0}, {"componentType", 5126}, {"count", n}, {"type", "VEC3"}},
                                    {{"bufferView", 1}, {"componentType", 5126}, {"count", n}, {"type", "VEC3"}}});
  big.j["meshes"][0]["primitives"] = json::array();
  for (int i = 0; i < 200; ++i) big.j["meshes"][0]["primitives"].push_back({{"attributes", {{"POSITION", 0}, {"NORMAL", 1}}}});
  expectRefused(write(dir, "big.gltf", big),
                {"accessors[", "decoding it would take the data decoded from the file to", "64 MiB + 64 x the 720000 bytes"});
  // The same with 200 distinct accessors over the same bytes (charged by accessor, it was accepted: 1.2 GB).
  json aliases = json::array();
  for (int i = 0; i < 200; ++i) {
    aliases.push_back(big.j["accessors"][0]);
    aliases.push_back(big.j["accessors"][1]);
    big.j["meshes"][0]["primitives"][size_t(i)]["attributes"] = {{"POSITION", 2 * i}, {"NORMAL", 2 * i + 1}};
  }
  big.j["accessors"] = aliases;
  expectRefused(write(dir, "alias.gltf", big), {"accessors[", "decoding it would take the data decoded from the file to"});
  // One index accessor (300,000 bytes) shared by 100 primitives is 120 MB of indices (a 1 MB file of 2,000
  // such primitives took more than 8 GB).
  Doc idx = triangle();
  idx.bin.resize(72);
  for (int i = 0; i < 300000; ++i) idx.bin.push_back(char(i % 3));
  idx.j["buffers"][0]["byteLength"] = idx.bin.size();
  idx.j["bufferViews"][2] = {{"buffer", 0}, {"byteOffset", 72}, {"byteLength", 300000}};
  idx.j["accessors"][2] = {{"bufferView", 2}, {"componentType", 5121}, {"count", 300000}, {"type", "SCALAR"}};
  for (int i = 0; i < 99; ++i) idx.j["meshes"][0]["primitives"].push_back(idx.j["meshes"][0]["primitives"][0]);
  expectRefused(write(dir, "idx.gltf", idx), {"accessors[2]: decoding its indices would take the data decoded from the file to"});
  // A million GPU instances from no data (TRANSLATION without a bufferView): 128 MB of matrices from a
  // 600-byte file.
  Doc gpu = triangle();
  gpu.j["extensionsUsed"] = {"EXT_mesh_gpu_instancing"};
  gpu.j["accessors"].push_back({{"componentType", 5126}, {"count", 1000000}, {"type", "VEC3"}});
  gpu.j["nodes"][0]["extensions"] = {{"EXT_mesh_gpu_instancing", {{"attributes", {{"TRANSLATION", 3}}}}}};
  expectRefused(write(dir, "gpu.gltf", gpu),
                {"nodes[0].extensions.EXT_mesh_gpu_instancing: its instances' matrices would take the data decoded"});
  // Its messages name the extension: a dangling accessor, no attributes.
  gpu.j["nodes"][0]["extensions"]["EXT_mesh_gpu_instancing"]["attributes"]["TRANSLATION"] = 7;
  expectRefused(write(dir, "gpu.gltf", gpu),
                {"nodes[0].extensions.EXT_mesh_gpu_instancing.attributes: TRANSLATION 7 does not exist (4 accessors)"});
  gpu.j["nodes"][0]["extensions"]["EXT_mesh_gpu_instancing"]["attributes"] = json::object();
  expectRefused(write(dir, "gpu.gltf", gpu),
                {"nodes[0].extensions.EXT_mesh_gpu_instancing: needs an \"attributes\" object with TRANSLATION"});
}

TEST(Broken, BadExtensionsAndCompressedData) {
  testutil::TempDir dir;
  Doc d = triangle();
  d.j["extensionsUsed"] = {"EXT_future_geometry"};
  d.j["extensionsRequired"] = {"EXT_future_geometry"};
  expectRefused(write(dir, "e.gltf", d), {"extensionsRequired", "EXT_future_geometry", "not supported"});
  // The same extension, optional: a warning, and the file bakes.
  d.j.erase("extensionsRequired");
  const prt::Scene s = loadOk(write(dir, "e.gltf", d));
  ASSERT_EQ(s.warnings.size(), 1u);
  EXPECT_NE(s.warnings[0].find("EXT_future_geometry"), std::string::npos);

  // EXT_meshopt_compression over garbage bytes, the view pointing into a fallback buffer without data.
  d = triangle();
  d.j["extensionsUsed"] = {"EXT_meshopt_compression"};
  d.j["buffers"].push_back(json::parse(R"({"byteLength": 36, "extensions": {"EXT_meshopt_compression": {"fallback": true}}})"));
  d.j["bufferViews"][0] = json::parse(R"({"buffer": 1, "byteOffset": 0, "byteLength": 36, "byteStride": 12,
      "extensions": {"EXT_meshopt_compression": {"buffer": 0, "byteOffset": 0, "byteLength": 36, "byteStride": 12,
                                                 "count": 3, "mode": "ATTRIBUTES"}}})");
  expectRefused(write(dir, "mo.gltf", d), {"bufferViews[0].extensions.EXT_meshopt_compression", "meshopt decoding failed"});
  d.j["bufferViews"][0]["extensions"]["EXT_meshopt_compression"]["byteLength"] = 1000;
  expectRefused(write(dir, "mo.gltf", d), {"bufferViews[0].extensions.EXT_meshopt_compression", "outside buffers[0]"});
  d.j["bufferViews"][0]["extensions"]["EXT_meshopt_compression"]["byteLength"] = 36;
  d.j["bufferViews"][0]["extensions"]["EXT_meshopt_compression"]["count"] = uint64_t(1) << 40;
  expectRefused(write(dir, "mo.gltf", d), {"bufferViews[0].extensions.EXT_meshopt_compression", "count 1099511627776 is not an integer"});
  d.j["bufferViews"][0]["extensions"]["EXT_meshopt_compression"]["count"] = 100000000;
  prt::LoadLimits small;
  small.maxElements = 1000;
  expectRefused(write(dir, "mo.gltf", d),
                {"bufferViews[0].extensions.EXT_meshopt_compression", "count 100000000 exceeds the limit of 1000"}, small);
  // A count x byteStride far beyond what its 36 compressed bytes can hold: refused before the output is
  // allocated (it was sized, 4 GiB for count 2^28, before decoding failed).
  d.j["bufferViews"][0]["extensions"]["EXT_meshopt_compression"]["count"] = 1 << 24;
  d.j["bufferViews"][0]["extensions"]["EXT_meshopt_compression"]["byteStride"] = 16;
  expectRefused(write(dir, "mo.gltf", d),
                {"bufferViews[0].extensions.EXT_meshopt_compression", "decoding its count x byteStride bytes", "over its limit"});
  d.j["bufferViews"][0]["extensions"]["EXT_meshopt_compression"]["byteStride"] = 12;
  d.j["bufferViews"][0]["extensions"]["EXT_meshopt_compression"]["count"] = 3;
  // A plain view into the fallback buffer has no data to read.
  d.j["bufferViews"][0].erase("extensions");
  expectRefused(write(dir, "mo.gltf", d), {"bufferViews[0]", "fallback buffer"});

  // KHR_draco_mesh_compression over bytes that are not Draco.
  d = triangle();
  d.j["extensionsUsed"] = {"KHR_draco_mesh_compression"};
  d.j["meshes"][0]["primitives"][0]["extensions"] =
      json::parse(R"({"KHR_draco_mesh_compression": {"bufferView": 0, "attributes": {"POSITION": 0}}})");
  expectRefused(write(dir, "dr.gltf", d), {"meshes[0].primitives[0].extensions.KHR_draco_mesh_compression", "Draco"});
}

// A node scaled to zero on one axis flattens its mesh: it has no normal transform (the identity was used, so
// the triangle was baked with its mesh-space normal, off by 90 degrees and partly occluding itself) and no
// rotation to the mesh frame. Its vertices are not baked, with a warning.
TEST(Broken, SingularTransformsAreNotBaked) {
  testutil::TempDir dir;
  Doc d = triangle();
  d.j["nodes"][0]["scale"] = {0, 1, 1};
  d.j["nodes"].push_back({{"mesh", 0}, {"translation", {5, 0, 0}}});
  d.j["scenes"][0]["nodes"] = {0, 1};
  const prt::PipelineResult r = testutil::bakeStandardBeside(write(dir, "flat.gltf", d), 16);
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.bake.unbakeableVertices, 3u);
  EXPECT_TRUE(warned(r, "1 instance(s) have a singular transform (a zero scale): their 3 vertices get zero transfer"));
  const int nc = r.bake.coefficientCount;
  for (int i = 0; i < 3 * nc; ++i) EXPECT_EQ(r.bake.coefficients[size_t(i)], 0.0f) << i;
  for (int v = 3; v < 6; ++v) EXPECT_GT(r.bake.coefficients[size_t(v * nc)], 0.5f) << v;  // the other instance
}

// A scene lists root nodes (glTF 2.0, 3.5.2): a child listed there was placed without its parent's transform
// (under an occluder it should have been far from).
TEST(Broken, SceneNodesMustBeRoots) {
  testutil::TempDir dir;
  Doc d = triangle();
  d.j["nodes"] = json::parse(R"([{"children": [1], "translation": [0, 0, 5]}, {"mesh": 0}])");
  d.j["scenes"][0]["nodes"] = {1};
  expectRefused(write(dir, "child.gltf", d), {"scenes[0]: node 1 is not a root node (it is a child of nodes[0])"});
}

TEST(Broken, DegenerateTrianglesAndZeroNormalsAreRepairedWithAWarning) {
  testutil::TempDir dir;
  // Four vertices, three triangles: (0 1 2) fine, (0 0 1) repeated index, (0 1 3) zero area (3 on edge 0-1).
  Doc d;
  for (float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.5f, 0.f, 0.f}) appendBytes(d.bin, v);
  for (float v : {0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 1.f}) appendBytes(d.bin, v);  // vertex 1: zero normal
  for (uint16_t i : {0, 1, 2, 0, 0, 1, 0, 1, 3}) appendBytes(d.bin, i);
  d.bin.resize(116);
  d.j = triangle().j;
  d.j["accessors"][0]["count"] = 4;
  d.j["accessors"][0]["max"] = {1, 1, 0};
  d.j["accessors"][1]["count"] = 4;
  d.j["accessors"][2]["count"] = 9;
  d.j["bufferViews"] = json::parse(R"([{"buffer": 0, "byteOffset": 0, "byteLength": 48},
      {"buffer": 0, "byteOffset": 48, "byteLength": 48}, {"buffer": 0, "byteOffset": 96, "byteLength": 18}])");
  d.j["buffers"][0]["byteLength"] = 116;
  const prt::Scene s = loadOk(write(dir, "deg.gltf", d));
  ASSERT_EQ(s.primitives.size(), 1u);
  EXPECT_EQ(s.primitives[0].triangles, (std::vector<uint32_t>{0, 1, 2}));
  const auto has = [&](const std::string& w) {
    for (const std::string& x : s.warnings)
      if (x.find(w) != std::string::npos) return true;
    return false;
  };
  EXPECT_TRUE(has("2 degenerate triangle(s) skipped"));
  EXPECT_TRUE(has("1 zero-length or non-finite normal(s) replaced"));
  // The repaired normal is the face normal of the one good triangle.
  const prt::Vec3f n = s.primitives[0].normals[1];
  EXPECT_NEAR(n[0], 0.0, 1e-6);
  EXPECT_NEAR(n[1], 0.0, 1e-6);
  EXPECT_NEAR(n[2], 1.0, 1e-6);
  // Vertex 3 is on no triangle once the degenerate ones are dropped: its own normal does not make it baked
  // (it was baked as if it saw the sky, and not counted). The others see the whole sky.
  const prt::PipelineResult r = testutil::bakeStandardBeside(dir.file("deg.gltf"), 64);
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.bake.unbakeableVertices, 1u);
  EXPECT_TRUE(
      warned(r, "1 vertex(es) on no non-degenerate triangle, without a usable normal or under a singular transform: zero transfer"));
  const int nc = r.bake.coefficientCount;
  for (int v = 0; v < 3; ++v) EXPECT_NEAR(r.bake.coefficients[size_t(v * nc)], std::sqrt(testutil::kPi) / 2, 0.02) << v;
  for (int i = 0; i < nc; ++i) EXPECT_EQ(r.bake.coefficients[size_t(3 * nc + i)], 0.0f) << i;
}

namespace {
// A triangle whose POSITION has the given component type, one element per `stride` bytes (interleaved
// layout when stride exceeds the element): vertex 0 = (lo, 0, 0), vertex 1 = (hi, 0, 0), vertex 2 = (0, hi, 0).
template <typename T>
Doc quantizedTriangle(int componentType, bool normalized, T lo, T hi, int stride) {
  Doc d = triangle();
  std::string pos(size_t(3 * stride), '\x55');  // filler between elements must be ignored
  const T v[3][3] = {{lo, 0, 0}, {hi, 0, 0}, {0, hi, 0}};
  for (int i = 0; i < 3; ++i) std::memcpy(&pos[size_t(i * stride)], v[i], sizeof v[i]);
  d.bin = pos + d.bin.substr(36);
  d.j["buffers"][0]["byteLength"] = d.bin.size();
  d.j["bufferViews"][0] = {{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 3 * stride}, {"byteStride", stride}};
  d.j["bufferViews"][1]["byteOffset"] = 3 * stride;
  d.j["bufferViews"][2]["byteOffset"] = 3 * stride + 36;
  d.j["accessors"][0] = {{"bufferView", 0}, {"componentType", componentType}, {"normalized", normalized},          {"count", 3},
                         {"type", "VEC3"},  {"min", {double(lo), 0, 0}},      {"max", {double(hi), double(hi), 0}}};
  d.j["extensionsUsed"] = {"KHR_mesh_quantization"};
  d.j["extensionsRequired"] = {"KHR_mesh_quantization"};
  return d;
}
}  // namespace

TEST(Supported, EveryPositionComponentTypeDecodesAsTheSpecSays) {
  // glTF 2.0 spec, "Accessor Data Types" / normalized integers (as KHR_mesh_quantization uses them): signed c -> max(c / (2^(n-1) - 1), -1), unsigned
  // c -> c / (2^n - 1); not normalized: the integer value itself.
  testutil::TempDir dir;
  struct Case {
    Doc doc;
    float lo, hi;
  };
  const Case cases[] = {
      {quantizedTriangle<int8_t>(5120, true, -128, 127, 4), -1.0f, 1.0f},
      {quantizedTriangle<int8_t>(5120, false, -128, 127, 4), -128.0f, 127.0f},
      {quantizedTriangle<uint8_t>(5121, true, 0, 255, 4), 0.0f, 1.0f},
      {quantizedTriangle<uint8_t>(5121, false, 0, 200, 4), 0.0f, 200.0f},
      {quantizedTriangle<int16_t>(5122, true, -32768, 32767, 8), -1.0f, 1.0f},
      {quantizedTriangle<int16_t>(5122, false, -300, 300, 8), -300.0f, 300.0f},
      {quantizedTriangle<uint16_t>(5123, true, 0, 65535, 8), 0.0f, 1.0f},
      {quantizedTriangle<uint16_t>(5123, false, 0, 1000, 8), 0.0f, 1000.0f},
      {quantizedTriangle<float>(5126, false, -2.5f, 4.0f, 16), -2.5f, 4.0f},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.doc.j["accessors"][0].dump());
    const prt::Scene s = loadOk(write(dir, "q.gltf", c.doc));
    ASSERT_EQ(s.primitives.size(), 1u);
    const auto& p = s.primitives[0].positions;
    ASSERT_EQ(p.size(), 3u);
    EXPECT_EQ(p[0][0], c.lo);
    EXPECT_EQ(p[1][0], c.hi);
    EXPECT_EQ(p[2][1], c.hi);
    EXPECT_EQ(p[1][1], 0.0f);
    EXPECT_EQ(s.primitives[0].triangles.size(), 3u);
  }
}

TEST(Supported, IndexTypesSparseAndAccessorsWithoutBufferView) {
  testutil::TempDir dir;
  // Indices as unsigned byte and unsigned int (unsigned short is the base file), in reverse order.
  for (int type : {5121, 5125}) {
    Doc d = triangle();
    std::string idx;
    if (type == 5121)
      idx = std::string("\x02\x01\x00\x00", 4);
    else
      for (uint32_t i : {2u, 1u, 0u}) appendBytes(idx, i);
    d.bin = d.bin.substr(0, 72) + idx;
    while (d.bin.size() % 4) d.bin.push_back('\0');
    d.j["buffers"][0]["byteLength"] = d.bin.size();
    d.j["bufferViews"][2]["byteLength"] = type == 5121 ? 3 : 12;
    d.j["accessors"][2]["componentType"] = type;
    const prt::Scene s = loadOk(write(dir, "ix.gltf", d));
    EXPECT_EQ(s.primitives[0].triangles, (std::vector<uint32_t>{2, 1, 0})) << type;
  }
  // POSITION without a bufferView (zeros) made a triangle by a sparse accessor: vertices 1 and 2 replaced.
  Doc d = triangle();
  std::string extra;
  for (uint16_t i : {1, 2}) appendBytes(extra, i);
  for (float v : {1.f, 0.f, 0.f, 0.f, 2.f, 0.f}) appendBytes(extra, v);
  d.bin += extra;  // at byte 80: 2 indices (4 bytes), then 2 VEC3 (24 bytes)
  d.j["buffers"][0]["byteLength"] = d.bin.size();
  d.j["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", 80}, {"byteLength", 4}});
  d.j["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", 84}, {"byteLength", 24}});
  d.j["accessors"][0].erase("bufferView");
  d.j["accessors"][0]["sparse"] = {
      {"count", 2}, {"indices", {{"bufferView", 3}, {"componentType", 5123}}}, {"values", {{"bufferView", 4}}}};
  const prt::Scene s = loadOk(write(dir, "sp.gltf", d));
  const auto& p = s.primitives[0].positions;
  EXPECT_EQ(p[0], (prt::Vec3f{0, 0, 0}));
  EXPECT_EQ(p[1], (prt::Vec3f{1, 0, 0}));
  EXPECT_EQ(p[2], (prt::Vec3f{0, 2, 0}));
  // A sparse index out of range is an error naming the accessor.
  const uint16_t five = 5;
  std::memcpy(&d.bin[82], &five, 2);
  expectRefused(write(dir, "sp.gltf", d), {"accessors[0]", "sparse index 5 is out of range"});
  // The spec's sparse indices strictly increase (a repeated one would let the later value win unseen).
  for (uint16_t second : {1, 0}) {
    std::memcpy(&d.bin[82], &second, 2);
    expectRefused(write(dir, "sp.gltf", d),
                  {"accessors[0]", "sparse indices must strictly increase (" + std::to_string(second) + " at position 1)"});
  }
  // An indices accessor without a bufferView (all zeros, allowed by the spec, refused by stock tinygltf):
  // every triangle is degenerate, so nothing is left to bake, which is reported, not crashed on.
  Doc z = triangle();
  z.j["accessors"][2].erase("bufferView");
  prt::Scene zs = loadOk(write(dir, "z.gltf", z));
  EXPECT_TRUE(zs.primitives[0].triangles.empty());
  bool warned = false;
  for (const std::string& w : zs.warnings) warned |= w.find("1 degenerate triangle(s) skipped") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(Supported, MirroringTransformAndCamerasAndLights) {
  testutil::TempDir dir;
  Doc d = triangle();
  d.j["nodes"] = json::parse(R"([{"children": [1, 2], "scale": [-1, 1, 1]}, {"mesh": 0, "translation": [5, 0, 0]},
                                 {"camera": 0}])");
  d.j["cameras"] = json::parse(R"([{"type": "perspective", "perspective": {"yfov": 1.0, "znear": 0.1}}])");
  d.j["extensionsUsed"] = {"KHR_lights_punctual"};
  d.j["extensions"] = json::parse(R"({"KHR_lights_punctual": {"lights": [{"type": "point"}]}})");
  d.j["nodes"][2]["extensions"] = json::parse(R"({"KHR_lights_punctual": {"light": 0}})");
  const prt::Scene s = loadOk(write(dir, "mirror.gltf", d));
  ASSERT_EQ(s.instances.size(), 1u);
  EXPECT_TRUE(s.warnings.empty());
  const prt::Mat4& w = s.instances[0].world;
  // world = S(-1,1,1) * T(5,0,0): x -> -(x + 5).
  const prt::Vec3d p = w.transformPoint({1, 0, 0});
  EXPECT_DOUBLE_EQ(p[0], -6.0);
  EXPECT_DOUBLE_EQ(p[1], 0.0);
  // And the mirrored triangle bakes: the normal (0,0,1) is unchanged by an x-mirror, the sky is open.
  testutil::TempDir out;
  prt::BakeSettings settings;
  settings.samples = 64;
  settings.bands = 1;
  settings.projection = prt::Projection::Standard;
  const prt::PipelineResult r = testutil::bakeFile(dir.file("mirror.gltf"), out.file("o.json"), settings);
  ASSERT_TRUE(r.ok) << r.error;
  for (float c : r.bake.coefficients) EXPECT_NEAR(c, std::sqrt(testutil::kPi) / 2.0, 1e-5);
}

// Node transforms compose as glTF 2.0 says (3.5.3): local = T * R * S, or the column-major matrix, and
// world = parent world * local; an EXT_mesh_gpu_instancing instance is parent world * node * T * R * S of
// the instance. The expected points are computed here with the test's own quaternion and matrix arithmetic,
// on transforms that do not commute (a rotation about x with a scale along y; a non-orthogonal matrix).
TEST(Supported, NodeTransformsComposeAsTheSpecSays) {
  using M = std::array<double, 16>;  // column-major, as glTF
  auto mul = [](const M& a, const M& b) {
    M c{};
    for (int col = 0; col < 4; ++col)
      for (int row = 0; row < 4; ++row)
        for (int k = 0; k < 4; ++k) c[col * 4 + row] += a[k * 4 + row] * b[col * 4 + k];
    return c;
  };
  auto trs = [&](std::array<double, 3> t, std::array<double, 4> q, std::array<double, 3> sc) {
    const double x = q[0], y = q[1], z = q[2], w = q[3];
    const M r = {1 - 2 * (y * y + z * z),
                 2 * (x * y + z * w),
                 2 * (x * z - y * w),
                 0,
                 2 * (x * y - z * w),
                 1 - 2 * (x * x + z * z),
                 2 * (y * z + x * w),
                 0,
                 2 * (x * z + y * w),
                 2 * (y * z - x * w),
                 1 - 2 * (x * x + y * y),
                 0,
                 0,
                 0,
                 0,
                 1};
    const M tm = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, t[0], t[1], t[2], 1};
    const M sm = {sc[0], 0, 0, 0, 0, sc[1], 0, 0, 0, 0, sc[2], 0, 0, 0, 0, 1};
    return mul(mul(tm, r), sm);
  };
  auto point = [](const M& m, const double p[3]) {
    std::array<double, 3> out{};
    for (int row = 0; row < 3; ++row) out[row] = m[row] * p[0] + m[4 + row] * p[1] + m[8 + row] * p[2] + m[12 + row];
    return out;
  };
  const double h = std::sqrt(0.5);
  const M parent = trs({1, 2, 3}, {h, 0, 0, h}, {1, 2, 3});                            // 90 degrees about x, scale
  const M matrix = {1, 0.5, 0, 0, 0, 1, 0, 0, 0.25, 0, 2, 0, 4, 5, 6, 1};              // sheared, column-major
  const M child = trs({-1, 0, 0}, {0, std::sin(0.3), 0, std::cos(0.3)}, {2, 1, 0.5});  // about y
  Doc d = triangle();
  d.j["nodes"] = {
      {{"children", {1, 2, 3}}, {"translation", {1, 2, 3}}, {"rotation", {h, 0, 0, h}}, {"scale", {1, 2, 3}}},
      {{"mesh", 0}, {"matrix", matrix}},
      {{"mesh", 0}, {"translation", {-1, 0, 0}}, {"rotation", {0, std::sin(0.3), 0, std::cos(0.3)}}, {"scale", {2, 1, 0.5}}},
      {{"mesh", 0}, {"translation", {0, 0, 7}}, {"extensions", {{"EXT_mesh_gpu_instancing", {{"attributes", {{"TRANSLATION", 3}}}}}}}}};
  d.j["extensionsUsed"] = {"EXT_mesh_gpu_instancing"};
  // Two GPU instances translated by (0, 1, 0) and (2, 0, 0): 24 more bytes in the buffer.
  for (float v : {0.0f, 1.0f, 0.0f, 2.0f, 0.0f, 0.0f}) appendBytes(d.bin, v);
  d.j["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", 80}, {"byteLength", 24}});
  d.j["accessors"].push_back({{"bufferView", 3}, {"componentType", 5126}, {"count", 2}, {"type", "VEC3"}});
  d.j["buffers"][0]["byteLength"] = 104;
  testutil::TempDir dir;
  const prt::Scene s = loadOk(write(dir, "trs.gltf", d));
  ASSERT_EQ(s.instances.size(), 4u);
  const M gpuNode = trs({0, 0, 7}, {0, 0, 0, 1}, {1, 1, 1});
  const M expected[4] = {mul(parent, matrix), mul(parent, child), mul(mul(parent, gpuNode), trs({0, 1, 0}, {0, 0, 0, 1}, {1, 1, 1})),
                         mul(mul(parent, gpuNode), trs({2, 0, 0}, {0, 0, 0, 1}, {1, 1, 1}))};
  const double points[3][3] = {{0, 0, 0}, {1, 0, 0}, {0.3, 0.7, -0.2}};
  for (size_t k = 0; k < 4; ++k)
    for (const auto& p : points) {
      const prt::Vec3d got = s.instances[k].world.transformPoint({p[0], p[1], p[2]});
      const auto want = point(expected[k], p);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], want[size_t(c)], 1e-12) << "instance " << k << " axis " << c;
    }
}

TEST(Supported, DeepNodeTreeWithoutRecursion) {
  // A chain of 100000 nodes, each translating by 1/1024 (exact in binary), the last one with the mesh.
  testutil::TempDir dir;
  Doc d = triangle();
  const int depth = 100000;
  json nodes = json::array();
  for (int i = 0; i < depth; ++i) {
    json n = {{"translation", {1.0 / 1024, 0, 0}}};
    if (i + 1 < depth)
      n["children"] = {i + 1};
    else
      n["mesh"] = 0;
    nodes.push_back(n);
  }
  d.j["nodes"] = nodes;
  const prt::Scene s = loadOk(write(dir, "deep.gltf", d));
  ASSERT_EQ(s.instances.size(), 1u);
  EXPECT_EQ(s.instances[0].node, depth - 1);
  EXPECT_DOUBLE_EQ(s.instances[0].world.transformPoint({0, 0, 0})[0], depth / 1024.0);
}

// The PLY reader (the benchmark's bunny): the Stanford bunny loads with its counts; a quad is fanned into two
// triangles past other vertex properties; headers the reader cannot honour are refused, and one declaring
// more elements than its file holds is refused before anything is allocated (2^28 vertices in a 120-byte
// file took 3 GB), as are face properties besides the index list (a "uchar flags" before it turned
// "3 3 0 1 2" into the triangle (3, 0, 1)).
TEST(Broken, PlyFiles) {
  prt::Scene s;
  std::string err;
  const std::string bunny = std::string(PRTBAKE_SHARED) + "/gltf-samples/StanfordBunny/ply/bun_zipper.ply";
  if (std::filesystem::exists(bunny)) {
    ASSERT_TRUE(prt::loadPly(bunny, &s, &err)) << err;
    EXPECT_EQ(s.vertexCount(), 35947u);
    EXPECT_EQ(s.triangleCount(), 69451u);
  }
  testutil::TempDir dir;
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      "property float confidence\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  testutil::writeAll(dir.file("quad.ply"), header + "0 0 0 1\n1 0 0 1\n1 1 0 1\n0 1 0 1\n4 0 1 2 3\n");
  ASSERT_TRUE(prt::loadPly(dir.file("quad.ply"), &s, &err)) << err;
  ASSERT_EQ(s.primitives.size(), 1u);
  EXPECT_EQ(s.primitives[0].triangles, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3}));
  EXPECT_EQ(s.primitives[0].positions[2][1], 1.0f);
  // Elements after the faces are skipped (their data follows the faces').
  testutil::writeAll(dir.file("extra.ply"), header.substr(0, header.size() - 11) +
                                                "element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n" +
                                                "0 0 0 1\n1 0 0 1\n1 1 0 1\n0 1 0 1\n4 0 1 2 3\n0 1\n");
  ASSERT_TRUE(prt::loadPly(dir.file("extra.ply"), &s, &err)) << err;
  EXPECT_EQ(s.primitives[0].triangles.size(), 6u);
  EXPECT_FALSE(prt::loadPly(dir.file("none.ply"), &s, &err));
  EXPECT_EQ(err, dir.file("none.ply") + ": cannot open the file");
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"ply\nformat ascii 1.0\nelement vertex 268435456\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n",
       "the header declares 268435456 vertices and 0 faces, more than its"},
      {"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\n"
       "property uchar flags\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 3 0 1 2\n",
       "face property \"property uchar flags\" is not supported"},
      {"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement edge 1\n"
       "property int vertex1\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n0\n3 0 1 2\n",
       "element edge is not supported here"},
      {"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face abc\n"
       "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n",
       "\"element face abc\": an element needs a name and a count"},
      {"ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
       "the mesh has no vertices"},
      {"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\n"
       "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 7 7\n",
       "face 0 is malformed"},
      {"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\n"
       "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2.9\n",
       "face 0 has a bad vertex index 2.9"},
      {"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 0\n0 1 0\n",
       "vertex 1 has 2 values, not 3"},
      {"ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
       "only ASCII PLY is supported"},
      {"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\n"
       "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n",
       "face 0 has a bad vertex index"},
      {"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n", "the header has no end_header"},
  };
  for (const auto& [text, message] : bad) {
    testutil::writeAll(dir.file("bad.ply"), text);
    EXPECT_FALSE(prt::loadPly(dir.file("bad.ply"), &s, &err)) << message;
    EXPECT_EQ(err.rfind(dir.file("bad.ply") + ": ", 0), 0u) << err;
    EXPECT_NE(err.find(message), std::string::npos) << err;
    EXPECT_TRUE(s.primitives.empty());
  }
}

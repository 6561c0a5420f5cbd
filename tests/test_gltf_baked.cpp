// The baked glTF: every file baked from the bundled assets and from ../shared/gltf-samples is validated by
// the Khronos glTF-Validator (zero errors) and reloaded with tinygltf (an independent reader) to check that
// its _PRT_SH* attributes equal the manifest's buffer bit for bit, that every baked node has its own mesh,
// and that the rest of the scene (accessor data, materials, images, animations, skins) survived.
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>
#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "prt/files/gltf_baked.h"
#include "prt/gltf/gltf_loader.h"
#include "prt/testing/gltf_writer.h"
#include "prt/testing/procedural.h"
#include "prt/scene/image.h"
#include "prt/bake/engine_transfer.h"
#include "prt/files/output.h"
#include "prt/shade/light.h"
#include "prt/shade/render.h"
#include "test_schema.h"
#include "test_util.h"

using testutil::bakeGltfArgs;
using testutil::commandLine;
using testutil::concat;
using testutil::run;

namespace {
using testutil::kAssets;
using testutil::kExe;
const std::string kShared = PRTBAKE_SHARED;
const std::string kValidatorDir = PRTBAKE_VALIDATOR_DIR;
const std::string kValidateJs = PRTBAKE_VALIDATE_JS;

bool skipImage(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int, void*) { return true; }

bool loadModel(const std::string& path, tinygltf::Model* model, std::string* error) {
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(skipImage, nullptr);
  std::string warn;
  const bool glb = path.size() > 4 && path.compare(path.size() - 4, 4, ".glb") == 0;
  return glb ? loader.LoadBinaryFromFile(model, error, &warn, path) : loader.LoadASCIIFromFile(model, error, &warn, path);
}

// The raw bytes of every element of an accessor's bufferView data (sparse substitution not applied).
std::vector<std::string> elements(const tinygltf::Model& m, int accessorIndex) {
  const tinygltf::Accessor& a = m.accessors[size_t(accessorIndex)];
  std::vector<std::string> out;
  if (a.bufferView < 0) return out;
  const tinygltf::BufferView& v = m.bufferViews[size_t(a.bufferView)];
  const tinygltf::Buffer& b = m.buffers[size_t(v.buffer)];
  const size_t size =
      size_t(tinygltf::GetComponentSizeInBytes(uint32_t(a.componentType)) * tinygltf::GetNumComponentsInType(uint32_t(a.type)));
  const size_t stride = v.byteStride ? v.byteStride : size;
  for (size_t i = 0; i < a.count; ++i)
    out.emplace_back(reinterpret_cast<const char*>(b.data.data()) + v.byteOffset + a.byteOffset + i * stride, size);
  return out;
}

struct Baked {
  std::string input, manifest, gltf;
};

// The glTF JSON of a .gltf or .glb (read with nlohmann-json: tinygltf cannot read every compressed input).
nlohmann::json gltfJson(const std::string& path) {
  const std::string data = testutil::readAll(path);
  if (data.compare(0, 4, "glTF") == 0) {
    uint32_t len;
    std::memcpy(&len, data.data() + 12, 4);
    return nlohmann::json::parse(data.substr(20, len));
  }
  return nlohmann::json::parse(data);
}

bool hasExtension(const nlohmann::json& o, const char* name) {
  return o.is_object() && o.contains("extensions") && o["extensions"].contains(name);
}

// A node's local matrix (matrix, or T * R * S) and world matrix, from the baked output.
prt::Mat4 localMatrix(const tinygltf::Node& n) {
  prt::Mat4 m;
  if (n.matrix.size() == 16) {
    for (int i = 0; i < 16; ++i) m.m[size_t(i)] = n.matrix[size_t(i)];
    return m;
  }
  if (n.translation.size() == 3) m = m * prt::Mat4::translation(n.translation[0], n.translation[1], n.translation[2]);
  if (n.rotation.size() == 4) m = m * prt::Mat4::rotation(n.rotation[0], n.rotation[1], n.rotation[2], n.rotation[3]);
  if (n.scale.size() == 3) m = m * prt::Mat4::scale(n.scale[0], n.scale[1], n.scale[2]);
  return m;
}
prt::Mat4 worldMatrix(const tinygltf::Model& m, int node) {
  std::map<int, int> parent;
  for (size_t p = 0; p < m.nodes.size(); ++p)
    for (int c : m.nodes[p].children) parent[c] = int(p);
  prt::Mat4 w = localMatrix(m.nodes[size_t(node)]);
  for (auto it = parent.find(node); it != parent.end(); it = parent.find(it->second)) w = localMatrix(m.nodes[size_t(it->second)]) * w;
  return w;
}

// Checks a baked glTF against its manifest and its input.
void checkBaked(const Baked& c) {
  SCOPED_TRACE(c.input);
  prt::StoredBake bake;
  std::string error;
  ASSERT_TRUE(prt::readBake(c.manifest, &bake, &error)) << error;
  const nlohmann::json inJson = gltfJson(c.input), outJson = gltfJson(c.gltf);
  const auto used = inJson.value("extensionsUsed", std::vector<std::string>());
  const bool compressed =
      std::count(used.begin(), used.end(), "KHR_draco_mesh_compression") || std::count(used.begin(), used.end(), "EXT_meshopt_compression");
  // Compressed inputs: tinygltf 2.7 reads neither extension, so the input side is prt's own loader.
  tinygltf::Model in, out;
  if (!compressed) {
    ASSERT_TRUE(loadModel(c.input, &in, &error)) << error;
  }
  ASSERT_TRUE(loadModel(c.gltf, &out, &error)) << c.gltf << ": " << error;
  prt::Scene inScene;
  ASSERT_TRUE(prt::loadGltf(c.input, prt::LoadOptions(), &inScene, &error)) << error;

  // The rest of the scene survived. GPU-instanced nodes are expanded into one child per GPU instance.
  auto count = [](const nlohmann::json& j, const char* key) { return j.contains(key) ? j[key].size() : size_t(0); };
  const nlohmann::json& inNodes = inJson.value("nodes", nlohmann::json::array());
  std::map<int, size_t> gpuCount;  // baked GPU-instanced node -> its instance count
  for (const prt::InstanceRange& r : bake.result.instances)
    if (hasExtension(inNodes[size_t(r.node)], "EXT_mesh_gpu_instancing")) ++gpuCount[r.node];
  size_t children = 0;
  for (auto& kv : gpuCount) {
    std::set<int> prims;
    for (const prt::InstanceRange& r : bake.result.instances)
      if (r.node == kv.first) prims.insert(r.primitive);
    kv.second /= prims.size();
    children += kv.second;
  }
  EXPECT_EQ(out.nodes.size(), inNodes.size() + children);
  for (const char* key : {"materials", "textures", "samplers", "animations", "skins", "cameras", "scenes", "images"})
    EXPECT_EQ(count(outJson, key), count(inJson, key)) << key;
  std::vector<std::string> expectUsed;
  bool gpuLeft = false;
  for (const auto& n : outJson.value("nodes", nlohmann::json::array())) gpuLeft = gpuLeft || hasExtension(n, "EXT_mesh_gpu_instancing");
  for (const std::string& e : used)
    if (e != "KHR_draco_mesh_compression" && e != "EXT_meshopt_compression" && (e != "EXT_mesh_gpu_instancing" || gpuLeft))
      expectUsed.push_back(e);
  EXPECT_EQ(out.extensionsUsed, expectUsed);
  for (const char* e : {"KHR_draco_mesh_compression", "EXT_meshopt_compression"}) {
    EXPECT_EQ(outJson.dump().find(e), std::string::npos) << e << " is still in the output";
  }
  EXPECT_EQ(out.buffers.size(), 1u);
  ASSERT_EQ(out.images.size(), count(inJson, "images"));
  for (const tinygltf::Image& im : out.images) {
    EXPECT_TRUE(im.uri.empty());
    ASSERT_GE(im.bufferView, 0);
    EXPECT_GT(out.bufferViews[size_t(im.bufferView)].byteLength, 0u);
    EXPECT_FALSE(im.mimeType.empty());
  }
  // Every accessor keeps its data but a baked input's own transfer (a re-bake reuses those accessors).
  std::set<int> previousTransfer;
  for (const tinygltf::Mesh& mesh : in.meshes)
    for (const tinygltf::Primitive& prim : mesh.primitives)
      for (const auto& kv : prim.attributes)
        if (kv.first.rfind("_PRT_SH", 0) == 0) previousTransfer.insert(kv.second);
  if (!compressed)
    for (size_t a = 0; a < in.accessors.size(); ++a) {
      ASSERT_LT(a, out.accessors.size());
      if (!previousTransfer.count(int(a))) {
        EXPECT_EQ(elements(out, int(a)), elements(in, int(a))) << "accessors[" << a << "]";
      }
    }
  for (size_t n = 0; n < inNodes.size(); ++n) {
    const nlohmann::json& jn = inNodes[n];
    EXPECT_EQ(out.nodes[n].skin, jn.value("skin", -1));
    const auto inChildren = jn.value("children", std::vector<int>());
    const bool expanded = gpuCount.count(int(n)) > 0;
    ASSERT_EQ(out.nodes[n].children.size(), inChildren.size() + (expanded ? gpuCount[int(n)] : 0));
    EXPECT_TRUE(std::equal(inChildren.begin(), inChildren.end(), out.nodes[n].children.begin()));
    EXPECT_EQ(out.nodes[n].mesh >= 0, jn.contains("mesh") && !expanded);
    if (expanded) {
      EXPECT_FALSE(out.nodes[n].extensions.count("EXT_mesh_gpu_instancing"));
    }
  }

  // Conventions in asset.extras.prtbake.
  const tinygltf::Value& conv = out.asset.extras.Get("prtbake");
  ASSERT_TRUE(conv.IsObject());
  EXPECT_EQ(conv.Get("bands").GetNumberAsInt(), bake.result.bands);
  EXPECT_EQ(conv.Get("samples").GetNumberAsInt(), bake.settings.samples);
  EXPECT_EQ(conv.Get("projection").Get<std::string>(), prt::toString(bake.settings.projection));
  EXPECT_EQ(conv.Get("frame").Get<std::string>(), prt::toString(bake.settings.frame));
  EXPECT_EQ(conv.Get("channels").GetNumberAsInt(), bake.result.channels);
  EXPECT_EQ(conv.Get("quantity").Get<std::string>(), transferQuantity(bake.settings));
  EXPECT_EQ(conv.Get("basis").Get("phase").Get<std::string>(), "condon-shortley");

  // The output read back by prt's loader has the input's geometry (compressed inputs: decoded), instance
  // by instance (expanded GPU instances come in the same order).
  prt::Scene outScene;
  ASSERT_TRUE(prt::loadGltf(c.gltf, prt::LoadOptions(), &outScene, &error)) << error;
  ASSERT_EQ(outScene.instances.size(), inScene.instances.size());
  ASSERT_EQ(inScene.instances.size(), bake.result.instances.size());

  // Every baked node has its own mesh; the attributes hold the engine's coefficients of the manifest's buffer
  // (engine_transfer.h: the stored ones for a standard bake, A_n c for an optimal one) bit for bit, and the
  // stored ones too when the file carries them (what they shade like: BakedGltf.AttributesShadeLike...).
  const int nc = bake.result.coefficientCount;
  auto attrs = prt::prtAttributes(nc, bake.result.channels);
  std::vector<float> expected;
  for (double x : prt::engineCoefficients(inScene, bake.result.instances, bake.result.bands, bake.result.channels, bake.settings.projection,
                                          bake.settings.frame, bake.result.coefficients))
    expected.push_back(float(x));
  const size_t engineAttrs = attrs.size();
  if (conv.Has("storedAttributes"))
    for (const auto& a : prt::prtAttributes(nc, bake.result.channels, prt::kStoredPrefix)) attrs.push_back(a);
  const size_t groups = (size_t(nc) + 3) / 4;  // attributes per channel
  std::map<int, int> meshOwner;
  std::map<std::pair<int, int>, int> seen;  // (node, primitive) -> instances so far: the GPU instance
  for (size_t k = 0; k < bake.result.instances.size(); ++k) {
    const prt::InstanceRange& r = bake.result.instances[k];
    ASSERT_EQ(inScene.instances[k].node, r.node);
    int node = r.node;
    const int gpu = seen[{r.node, r.primitive}]++;
    if (gpuCount.count(r.node)) {
      node = -1;
      for (int ch : out.nodes[size_t(r.node)].children) {
        const tinygltf::Value& e = out.nodes[size_t(ch)].extras.Get("prtbake");
        if (e.IsObject() && e.Get("gpuInstanceOf").GetNumberAsInt() == r.node && e.Get("gpuInstance").GetNumberAsInt() == gpu) node = ch;
      }
      ASSERT_GE(node, 0) << "no node for GPU instance " << gpu << " of nodes[" << r.node << "]";
      // The expanded node's world matrix is the GPU instance's: parent world x T x R x S.
      const prt::Mat4 w = worldMatrix(out, node), want = inScene.instances[k].world;
      for (int i = 0; i < 16; ++i)
        EXPECT_NEAR(w.m[size_t(i)], want.m[size_t(i)], 1e-5 * (1 + std::abs(want.m[size_t(i)]))) << "instance " << k;
    }
    const int mesh = out.nodes[size_t(node)].mesh;
    ASSERT_GE(mesh, 0);
    const auto owner = meshOwner.emplace(mesh, node);
    EXPECT_EQ(owner.first->second, node) << "meshes[" << mesh << "] is drawn by two baked nodes";
    const tinygltf::Primitive& prim = out.meshes[size_t(mesh)].primitives[size_t(r.primitive)];
    if (!compressed) {
      const tinygltf::Primitive& orig = in.meshes[size_t(r.mesh)].primitives[size_t(r.primitive)];
      for (const auto& kv : orig.attributes)
        if (kv.first.rfind("_PRT_SH", 0) != 0) {  // a baked input's transfer is replaced (checked below)
          ASSERT_TRUE(prim.attributes.count(kv.first)) << kv.first;
          EXPECT_EQ(prim.attributes.at(kv.first), kv.second) << kv.first;
        }
      EXPECT_EQ(prim.indices, orig.indices);
      EXPECT_EQ(prim.material, orig.material);
    } else {
      const nlohmann::json& orig = inJson["meshes"][size_t(r.mesh)]["primitives"][size_t(r.primitive)];
      for (const auto& kv : orig["attributes"].items()) EXPECT_TRUE(prim.attributes.count(kv.key())) << kv.key();
      EXPECT_EQ(prim.material, orig.value("material", -1));
      EXPECT_TRUE(prim.extensions.empty());
    }
    {
      const prt::Primitive& a = inScene.primitives[size_t(inScene.instances[k].primitive)];
      const prt::Primitive& b = outScene.primitives[size_t(outScene.instances[k].primitive)];
      EXPECT_EQ(a.positions, b.positions) << "instance " << k;
      EXPECT_EQ(a.triangles, b.triangles) << "instance " << k;
      ASSERT_EQ(a.normals.size(), b.normals.size());
      for (size_t v = 0; v < a.normals.size(); ++v) {
        const prt::Vec3f& x = a.normals[v];
        const prt::Vec3f& y = b.normals[v];
        const double lx = std::sqrt(double(x[0]) * x[0] + double(x[1]) * x[1] + double(x[2]) * x[2]);
        const double ly = std::sqrt(double(y[0]) * y[0] + double(y[1]) * y[1] + double(y[2]) * y[2]);
        if (lx == 0 || ly == 0) continue;  // repaired by the loader the same way in both
        for (int j = 0; j < 3; ++j) ASSERT_NEAR(x[size_t(j)] / lx, y[size_t(j)] / ly, 1e-5) << "normal " << v << " of instance " << k;
      }
    }
    EXPECT_EQ(prim.extras.Get("prtbake").Get("instance").GetNumberAsInt(), int(k));
    for (size_t g = 0; g < attrs.size(); ++g) {
      const auto it = prim.attributes.find(attrs[g].first);
      ASSERT_NE(it, prim.attributes.end()) << attrs[g].first;
      const tinygltf::Accessor& acc = out.accessors[size_t(it->second)];
      EXPECT_EQ(acc.componentType, TINYGLTF_COMPONENT_TYPE_FLOAT);
      EXPECT_EQ(tinygltf::GetNumComponentsInType(uint32_t(acc.type)), attrs[g].second);
      ASSERT_EQ(acc.count, r.vertexCount);
      const std::vector<std::string> el = elements(out, it->second);
      const std::vector<float>& want = g < engineAttrs ? expected : bake.result.coefficients;
      const size_t ga = g % engineAttrs;
      for (size_t v = 0; v < r.vertexCount; ++v)
        ASSERT_EQ(std::memcmp(el[v].data(),
                              &want[((r.firstVertex + v) * size_t(bake.result.channels) + ga / groups) * size_t(nc) + 4 * (ga % groups)],
                              sizeof(float) * size_t(attrs[g].second)),
                  0)
            << attrs[g].first << " of vertex " << v << " of instance " << k;
    }
  }
}

// Runs the validator on all files at once; expects zero errors in each.
void validate(const std::vector<std::string>& files) {
  ASSERT_TRUE(std::filesystem::exists(kValidatorDir + "/node_modules/gltf-validator/package.json"))
      << "the Khronos glTF-Validator is not installed in " << kValidatorDir
      << ": run the CTest fixture gltf_validator_install (tools/install_gltf_validator.sh " << kValidatorDir << ")";
  const auto r = run(concat({"node", kValidateJs, kValidatorDir}, files));
  std::istringstream lines(r.output);
  std::string line;
  size_t reports = 0;
  while (std::getline(lines, line)) {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(line);
    } catch (...) {
      ADD_FAILURE() << "unexpected validator output: " << line;
      continue;
    }
    ++reports;
    EXPECT_EQ(j.value("errors", -1), 0) << j.dump();
    std::printf("glTF-Validator: %s: %d errors, %d warnings, %d infos\n", j.value("file", "").c_str(), j.value("errors", -1),
                j.value("warnings", -1), j.value("infos", -1));
  }
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(reports, files.size()) << r.output;
}
}  // namespace

TEST(BakedGltf, AttributeGroups) {
  using A = std::vector<std::pair<std::string, int>>;
  EXPECT_EQ(prt::prtAttributes(1), (A{{"_PRT_SH0", 1}}));
  EXPECT_EQ(prt::prtAttributes(4), (A{{"_PRT_SH0", 4}}));
  EXPECT_EQ(prt::prtAttributes(9), (A{{"_PRT_SH0", 4}, {"_PRT_SH1", 4}, {"_PRT_SH2", 1}}));
  EXPECT_EQ(prt::prtAttributes(6), (A{{"_PRT_SH0", 4}, {"_PRT_SH1", 2}}));
  EXPECT_EQ(prt::prtAttributes(7), (A{{"_PRT_SH0", 4}, {"_PRT_SH1", 3}}));
  EXPECT_EQ(prt::prtAttributes(64).size(), 16u);
  EXPECT_EQ(prt::prtAttributes(9, 3), (A{{"_PRT_SH_R0", 4},
                                         {"_PRT_SH_R1", 4},
                                         {"_PRT_SH_R2", 1},
                                         {"_PRT_SH_G0", 4},
                                         {"_PRT_SH_G1", 4},
                                         {"_PRT_SH_G2", 1},
                                         {"_PRT_SH_B0", 4},
                                         {"_PRT_SH_B1", 4},
                                         {"_PRT_SH_B2", 1}}));
}

// Bounce bakes: RGB (the coloured walls of cornell_box) and grey (a constant albedo) transfer as one attribute
// set per channel, validated, equal to the manifest's buffer; re-baked without bounces, the RGB sets go.
TEST(BakedGltf, BounceBakesValidateWithOneAttributeSetPerChannel) {
  testutil::TempDir dir;
  const std::string in = kAssets + "/cornell_box.glb";
  const Baked rgb{in, dir.file("rgb.json"), dir.file("rgb.glb")}, grey{in, dir.file("grey.json"), dir.file("grey.gltf")};
  auto r = run(concat(bakeGltfArgs(rgb.input, rgb.manifest, rgb.gltf, 3), {"--bounces", "2"}));
  ASSERT_EQ(r.status, 0) << r.output;
  r = run(concat(bakeGltfArgs(grey.input, grey.manifest, grey.gltf, 2),
                 {"--bounces", "1", "--albedo-source", "constant", "--albedo-constant", "0.6"}));
  ASSERT_EQ(r.status, 0) << r.output;
  validate({rgb.gltf, grey.gltf});
  checkBaked(rgb);
  checkBaked(grey);
  prt::StoredBake f;
  std::string error;
  ASSERT_TRUE(prt::readBake(rgb.manifest, &f, &error)) << error;
  EXPECT_EQ(f.result.channels, 3);
  ASSERT_TRUE(prt::readBake(grey.manifest, &f, &error)) << error;
  EXPECT_EQ(f.result.channels, 1);
  const Baked again{rgb.gltf, dir.file("again.json"), dir.file("again.glb")};
  r = run(bakeGltfArgs(again.input, again.manifest, again.gltf, 3));
  ASSERT_EQ(r.status, 0) << r.output;
  validate({again.gltf});
  checkBaked(again);
  tinygltf::Model out;
  ASSERT_TRUE(loadModel(again.gltf, &out, &error)) << error;
  for (const tinygltf::Mesh& mesh : out.meshes)
    for (const tinygltf::Primitive& prim : mesh.primitives) EXPECT_FALSE(prim.attributes.count("_PRT_SH_R0"));
}

TEST(BakedGltf, BundledAssetsValidateAndMatchTheManifest) {
  testutil::TempDir dir;
  std::vector<Baked> cases;
  int k = 0;
  for (const std::string& asset : testutil::gltfFilesIn(kAssets)) {
    for (const char* outExt : {".glb", ".gltf"}) {
      Baked c{asset, dir.file(std::to_string(k) + ".json"), dir.file(std::to_string(k) + outExt)};
      const auto r = run(bakeGltfArgs(c.input, c.manifest, c.gltf, 1 + k % 4));
      ASSERT_EQ(r.status, 0) << c.input << "\n" << r.output;
      cases.push_back(c);
      ++k;
    }
  }
  ASSERT_GE(cases.size(), 8u);
  std::vector<std::string> files;
  for (const Baked& c : cases) files.push_back(c.gltf);
  validate(files);
  for (const Baked& c : cases) checkBaked(c);

  // instanced.gltf draws one mesh from two nodes: the output has one more mesh.
  tinygltf::Model in, out;
  std::string error;
  for (const Baked& c : cases)
    if (c.input.find("instanced.gltf") != std::string::npos) {
      ASSERT_TRUE(loadModel(c.input, &in, &error) && loadModel(c.gltf, &out, &error)) << error;
      EXPECT_EQ(out.meshes.size(), in.meshes.size() + 1);
    }
}

TEST(BakedGltf, SampleModelsValidateAndMatchTheManifest) {
  const std::string root = kShared + "/gltf-samples";
  ASSERT_TRUE(std::filesystem::exists(root)) << root;
  std::vector<std::string> inputs;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root)) {
    const std::string ext = e.path().extension().string();
    if ((ext == ".glb" || ext == ".gltf") && !testutil::leftToTheReleaseBuild(e.path().string())) inputs.push_back(e.path().string());
  }
  std::sort(inputs.begin(), inputs.end());
  testutil::TempDir dir;
  std::vector<Baked> cases;
  std::vector<std::string> refused;
  for (size_t k = 0; k < inputs.size(); ++k) {
    const std::string& in = inputs[k];
    Baked c{in, dir.file(std::to_string(k) + ".json"), dir.file(std::to_string(k) + (k % 3 == 0 ? ".gltf" : ".glb"))};
    const auto r = run(bakeGltfArgs(in, c.manifest, c.gltf, 1 + int(k % 4)));
    if (r.status == 0) {
      cases.push_back(c);
      continue;
    }
    // Only scenes without triangles may fail, and then write nothing.
    const bool noTriangles = r.output.find("no triangle primitives") != std::string::npos;
    EXPECT_TRUE(noTriangles) << in << "\n" << r.output;
    EXPECT_FALSE(std::filesystem::exists(c.manifest) || std::filesystem::exists(c.gltf)) << in;
    refused.push_back(in);
  }
  std::printf("baked %zu sample files, %zu refused (no triangles)\n", cases.size(), refused.size());
  // The compressed and GPU-instanced samples are among the baked ones.
  size_t compressedCases = 0, instancedCases = 0;
  for (const Baked& c : cases) {
    compressedCases += c.input.find("Draco") != std::string::npos || c.input.find("Meshopt") != std::string::npos;
    instancedCases += c.input.find("SimpleInstancing") != std::string::npos;
  }
  EXPECT_GE(compressedCases, 11u);
  EXPECT_GE(instancedCases, 2u);
  ASSERT_GE(cases.size(), 60u);
  std::vector<std::string> files;
  for (const Baked& c : cases) files.push_back(c.gltf);
  validate(files);
  for (const Baked& c : cases) checkBaked(c);
}

TEST(BakedGltf, PassesImagesThroughByteForByte) {
  const std::string in = kShared + "/gltf-samples/BoxTextured/glTF/BoxTextured.gltf";
  ASSERT_TRUE(std::filesystem::exists(in));
  testutil::TempDir dir;
  const auto r = run(bakeGltfArgs(in, dir.file("b.json"), dir.file("b.glb"), 2));
  ASSERT_EQ(r.status, 0) << r.output;
  tinygltf::Model src, out;
  std::string error;
  ASSERT_TRUE(loadModel(in, &src, &error) && loadModel(dir.file("b.glb"), &out, &error)) << error;
  ASSERT_EQ(src.images.size(), 1u);
  ASSERT_FALSE(src.images[0].uri.empty());
  const std::string png = testutil::readAll(kShared + "/gltf-samples/BoxTextured/glTF/" + src.images[0].uri);
  ASSERT_GT(png.size(), 100u);
  const tinygltf::BufferView& v = out.bufferViews[size_t(out.images[0].bufferView)];
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(out.buffers[0].data.data()) + v.byteOffset, v.byteLength), png);
  EXPECT_EQ(out.images[0].mimeType, "image/png");
}

TEST(BakedGltf, FailuresWriteNothingAndKeepThePreviousOutput) {
  testutil::TempDir dir;
  const std::string asset = kAssets + "/sphere_on_plane.glb";
  const std::string m = dir.file("o.json"), g = dir.file("o.glb");
  ASSERT_EQ(run(bakeGltfArgs(asset, m, g, 2)).status, 0);
  const std::string oldManifest = testutil::readAll(m), oldGltf = testutil::readAll(g);
  // A wrong extension, a missing input, and an unwritable glTF path: errors, previous files untouched.
  auto bad = run({kExe, "bake", asset, "-o", m, "--gltf", dir.file("o.obj"), "--samples", "8", "--quiet"});
  EXPECT_EQ(bad.status, 2) << bad.output;  // the command line, on an input that exists
  EXPECT_NE(bad.output.find("prtbake: error: " + dir.file("o.obj") + ": the baked glTF's name must end in .glb or .gltf"),
            std::string::npos)
      << bad.output;
  auto d = run(bakeGltfArgs(dir.file("missing.gltf"), m, g, 2));
  EXPECT_EQ(d.status, 1) << d.output;  // good options
  EXPECT_NE(d.output.find("prtbake: error: " + dir.file("missing.gltf") + ": cannot open"), std::string::npos) << d.output;
  auto u = run(bakeGltfArgs(asset, m, dir.file("missing/dir/o.glb"), 2));
  EXPECT_EQ(u.status, 1) << u.output;  // a good input, good options
  EXPECT_NE(u.output.find("prtbake: error: " + dir.file("missing/dir/o.glb") + ": cannot write into the folder"), std::string::npos)
      << u.output;
  auto s = run({kExe, "bake", asset, "-o", m, "--gltf", g, "--shard", "0/2", "--samples", "8", "--quiet"});
  EXPECT_EQ(s.status, 2) << s.output;
  EXPECT_NE(s.output.find("prtbake: error: " + g + ": a baked glTF needs the whole bake"), std::string::npos) << s.output;
  // Output names that collide: -o o.gltf --gltf o.gltf.
  auto same = run({kExe, "bake", asset, "-o", dir.file("o.gltf"), "--gltf", dir.file("./o.gltf"), "--samples", "8", "--quiet"});
  EXPECT_EQ(same.status, 2) << same.output;
  EXPECT_NE(same.output.find("prtbake: error: " + dir.file("o.gltf") + ": two outputs would be written to this one file"),
            std::string::npos)
      << same.output;
  EXPECT_EQ(testutil::readAll(m), oldManifest);
  EXPECT_EQ(testutil::readAll(g), oldGltf);
  std::set<std::string> names = testutil::fileNames(dir.path);
  EXPECT_EQ(names, (std::set<std::string>{"o.json", "o.bin", "o.glb"}));
}

// Re-baking a baked glTF with fewer bands: the input's own _PRT_SH attributes are replaced, not left beside
// the new ones (before, a 3-band input re-baked at 2 bands kept _PRT_SH1 and _PRT_SH2 of the old bake). And
// the settings that change the values are recorded: sampler, coherent, regularization.
TEST(BakedGltf, ReBakingReplacesThePreviousTransfer) {
  testutil::TempDir dir;
  ASSERT_EQ(run(bakeGltfArgs(kAssets + "/box_room.glb", dir.file("a.json"), dir.file("a.gltf"), 3)).status, 0);
  const auto r = run(concat(bakeGltfArgs(dir.file("a.gltf"), dir.file("b.json"), dir.file("b.gltf"), 2),
                            {"--regularization", "0.01", "--sampler", "random"}));
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = gltfJson(dir.file("b.gltf"));
  size_t baked = 0;
  for (const auto& mesh : j["meshes"])
    for (const auto& prim : mesh["primitives"]) {
      if (!prim.contains("extras") || !prim["extras"].contains("prtbake")) continue;
      ++baked;
      std::vector<std::string> prt;
      for (auto it = prim["attributes"].begin(); it != prim["attributes"].end(); ++it)
        if (it.key().rfind("_PRT_", 0) == 0) prt.push_back(it.key());
      EXPECT_EQ(prt, std::vector<std::string>{"_PRT_SH0"}) << prim["attributes"].dump();
    }
  EXPECT_GT(baked, 0u);
  const auto& x = j["asset"]["extras"]["prtbake"];
  EXPECT_EQ(x["bands"], 2);
  EXPECT_EQ(x["sampler"], "random");
  EXPECT_EQ(x["coherent"], false);
  EXPECT_EQ(x["regularization"], 0.01);
  const auto info = run({kExe, "info", dir.file("b.json")});
  EXPECT_NE(info.output.find("projection optimal, frame mesh"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("regularization 0.01"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("sampler random"), std::string::npos) << info.output;
}

// A re-bake reuses the previous transfer's accessors and views (and their bytes, where the new data has the
// same size) instead of adding new ones beside them: the same settings write the very file they read (before,
// each re-bake of box_room.glb added 37 KB of unused accessors), other band counts grow it only by the new
// attributes. instanced.gltf's second mesh is a copy made by the first bake, so its extras.prtbake names
// mesh 2 of the baked input instead of mesh 1 of the original: the same size, the same BIN chunk.
TEST(BakedGltf, ReBakingWithTheSameSettingsWritesTheSameFile) {
  testutil::TempDir dir;
  std::vector<Baked> cases;
  int k = 0;
  for (const std::string& asset : testutil::gltfFilesIn(kAssets)) {
    for (const char* outExt : {".glb", ".gltf"}) {
      const std::string first = dir.file(std::to_string(k) + "a" + outExt), second = dir.file(std::to_string(k) + "b" + outExt);
      ASSERT_EQ(run(bakeGltfArgs(asset, dir.file("a.json"), first, 3)).status, 0);
      const auto r = run(bakeGltfArgs(first, dir.file(std::to_string(k) + "b.json"), second, 3));
      ASSERT_EQ(r.status, 0) << r.output;
      const std::string a = testutil::readAll(first), b = testutil::readAll(second);
      if (std::filesystem::path(asset).filename() == "instanced.gltf") {
        EXPECT_EQ(a.size(), b.size()) << second;
        nlohmann::json ja = gltfJson(first), jb = gltfJson(second);
        EXPECT_EQ(ja["accessors"], jb["accessors"]);
        EXPECT_EQ(ja["bufferViews"], jb["bufferViews"]);
        EXPECT_EQ(ja["meshes"][2]["primitives"][0]["extras"]["prtbake"]["mesh"], 1);
        EXPECT_EQ(jb["meshes"][2]["primitives"][0]["extras"]["prtbake"]["mesh"], 2);
        if (std::string(outExt) == ".glb") {
          EXPECT_EQ(a.substr(a.size() - 1000), b.substr(b.size() - 1000));  // in the BIN chunk
        } else {
          EXPECT_EQ(ja["buffers"], jb["buffers"]);
        }
      } else {
        EXPECT_TRUE(a == b) << second << " differs from " << first;
      }
      cases.push_back({first, dir.file(std::to_string(k) + "b.json"), second});
      ++k;
    }
  }
  ASSERT_GE(cases.size(), 8u);
  // Other band counts: 3 -> 5 reuses _PRT_SH0 and _PRT_SH1 in place and _PRT_SH2's accessor (VEC4 now, new
  // bytes), and adds four; 3 -> 2 reuses _PRT_SH0 and leaves the other two unused.
  const std::string box = kAssets + "/box_room.glb";
  ASSERT_EQ(run(bakeGltfArgs(box, dir.file("c.json"), dir.file("c3.glb"), 3)).status, 0);
  for (const int bands : {5, 2}) {
    const std::string out = dir.file("c" + std::to_string(bands) + "from3.glb");
    ASSERT_EQ(run(bakeGltfArgs(dir.file("c3.glb"), dir.file("c" + std::to_string(bands) + ".json"), out, bands)).status, 0);
    const nlohmann::json before = gltfJson(dir.file("c3.glb")), after = gltfJson(out);
    const size_t attributes = size_t(bands * bands + 3) / 4, instances = 2;
    EXPECT_EQ(after["accessors"].size(), before["accessors"].size() + (bands == 5 ? (attributes - 3) * instances : 0)) << bands;
    EXPECT_EQ(after["bufferViews"].size(), before["bufferViews"].size() + (bands == 5 ? (attributes - 3) * instances : 0)) << bands;
    cases.push_back({dir.file("c3.glb"), dir.file("c" + std::to_string(bands) + ".json"), out});
  }
  std::vector<std::string> files;
  for (const Baked& c : cases) files.push_back(c.gltf);
  validate(files);
  for (const Baked& c : cases) checkBaked(c);
}

// A previous transfer still drawn by a node the re-bake does not bake (here a node of another scene drawing
// the same mesh, so the baked node gets a copy of it) is not reused: that node keeps its data as it was.
TEST(BakedGltf, ReBakingKeepsATransferStillUsedElsewhere) {
  testutil::TempDir dir;
  ASSERT_EQ(run(bakeGltfArgs(kAssets + "/box_room.glb", dir.file("a.json"), dir.file("a.gltf"), 3)).status, 0);
  nlohmann::json j = gltfJson(dir.file("a.gltf"));
  const int mesh = j["nodes"][j["scenes"][0]["nodes"][0].get<size_t>()]["mesh"].get<int>();
  j["nodes"].push_back({{"mesh", mesh}, {"name", "elsewhere"}});
  j["scenes"].push_back({{"nodes", {j["nodes"].size() - 1}}});
  testutil::writeAll(dir.file("x.gltf"), j.dump());
  const auto r = run(concat(bakeGltfArgs(dir.file("x.gltf"), dir.file("y.json"), dir.file("y.gltf"), 3), {"--seed", "9"}));
  ASSERT_EQ(r.status, 0) << r.output;
  tinygltf::Model in, out;
  std::string error;
  ASSERT_TRUE(loadModel(dir.file("x.gltf"), &in, &error) && loadModel(dir.file("y.gltf"), &out, &error)) << error;
  const tinygltf::Primitive& kept = out.meshes[size_t(out.nodes.back().mesh)].primitives[0];
  EXPECT_EQ(out.nodes.back().mesh, mesh);
  for (const char* name : {"_PRT_SH0", "_PRT_SH1", "_PRT_SH2"}) {
    const int a = in.meshes[size_t(mesh)].primitives[0].attributes.at(name);
    ASSERT_TRUE(kept.attributes.count(name)) << name;
    EXPECT_EQ(kept.attributes.at(name), a) << name;
    EXPECT_EQ(elements(out, a), elements(in, a)) << name;
  }
  validate({dir.file("y.gltf")});
  checkBaked({dir.file("x.gltf"), dir.file("y.json"), dir.file("y.gltf")});

  // Bytes of the previous _PRT_SH0 that another view also covers (an attribute of the user's on a second view
  // of the same range) are not overwritten: the re-bake's _PRT_SH0 gets new bytes, _MY_DATA keeps its values.
  j = gltfJson(dir.file("a.gltf"));
  nlohmann::json& prim = j["meshes"][size_t(mesh)]["primitives"][0];
  const size_t old = prim["attributes"]["_PRT_SH0"].get<size_t>();
  j["bufferViews"].push_back(j["bufferViews"][j["accessors"][old]["bufferView"].get<size_t>()]);
  nlohmann::json mine = j["accessors"][old];
  mine["bufferView"] = j["bufferViews"].size() - 1;
  j["accessors"].push_back(mine);
  prim["attributes"]["_MY_DATA"] = j["accessors"].size() - 1;
  testutil::writeAll(dir.file("z.gltf"), j.dump());
  ASSERT_EQ(run(concat(bakeGltfArgs(dir.file("z.gltf"), dir.file("w.json"), dir.file("w.gltf"), 3), {"--seed", "9"})).status, 0);
  tinygltf::Model z, w;
  ASSERT_TRUE(loadModel(dir.file("z.gltf"), &z, &error) && loadModel(dir.file("w.gltf"), &w, &error)) << error;
  const int myData = int(j["accessors"].size() - 1);
  EXPECT_EQ(elements(w, myData), elements(z, myData));
  EXPECT_EQ(w.meshes[size_t(mesh)].primitives[0].attributes.at("_PRT_SH0"), int(old));  // the accessor is still reused
  EXPECT_NE(elements(w, int(old)), elements(z, int(old)));
  validate({dir.file("w.gltf")});
  checkBaked({dir.file("z.gltf"), dir.file("w.json"), dir.file("w.gltf")});

  // With an extension the writer does not know, which may reference a view by index (here a property table
  // on _PRT_SH0's view), nothing is reused: the view's bytes stay, the transfer is added.
  auto viewBytes = [](const tinygltf::Model& m, size_t v) {
    const tinygltf::BufferView& bv = m.bufferViews[v];
    const auto& data = m.buffers[size_t(bv.buffer)].data;
    return std::string(data.begin() + long(bv.byteOffset), data.begin() + long(bv.byteOffset + bv.byteLength));
  };
  j = gltfJson(dir.file("a.gltf"));
  const size_t sh0View =
      j["accessors"][j["meshes"][size_t(mesh)]["primitives"][0]["attributes"]["_PRT_SH0"].get<size_t>()]["bufferView"].get<size_t>();
  j["extensionsUsed"] = {"EXT_structural_metadata"};
  j["extensions"]["EXT_structural_metadata"] = {
      {"schema", {{"id", "s"}, {"classes", {{"c", {{"properties", {{"v", {{"type", "SCALAR"}, {"componentType", "FLOAT32"}}}}}}}}}}},
      {"propertyTables", {{{"class", "c"}, {"count", 4}, {"properties", {{"v", {{"values", sh0View}}}}}}}}};
  testutil::writeAll(dir.file("m.gltf"), j.dump());
  ASSERT_EQ(run(concat(bakeGltfArgs(dir.file("m.gltf"), dir.file("n.json"), dir.file("n.glb"), 3), {"--seed", "9"})).status, 0);
  tinygltf::Model m, n;
  ASSERT_TRUE(loadModel(dir.file("m.gltf"), &m, &error) && loadModel(dir.file("n.glb"), &n, &error)) << error;
  EXPECT_EQ(viewBytes(n, sh0View), viewBytes(m, sh0View));
  EXPECT_EQ(n.accessors.size(), m.accessors.size() + 2 * 3);  // two baked primitives, three attributes each

  // A previous view past the end of its own buffer (an invalid file that loads, as nothing the bake reads
  // uses it) is not written through: here the bytes after the buffer are an image's, from a URI (caught twice:
  // the view is outside its buffer, and the image's view covers the same bytes).
  ASSERT_TRUE(loadModel(dir.file("a.gltf"), &m, &error)) << error;
  j = gltfJson(dir.file("a.gltf"));
  const std::string buffer(m.buffers[0].data.begin(), m.buffers[0].data.end());
  testutil::writeAll(dir.file("e.bin"), buffer);
  j["buffers"] = {{{"byteLength", buffer.size()}, {"uri", "e.bin"}}};
  const std::string png = testutil::readAll(kShared + "/gltf-samples/BoxTextured/glTF/CesiumLogoFlat.png");
  ASSERT_FALSE(png.empty());
  testutil::writeAll(dir.file("logo.png"), png);
  j["images"] = {{{"uri", "logo.png"}}};
  j["textures"] = {{{"source", 0}}};
  const size_t sh2View =
      j["accessors"][j["meshes"][size_t(mesh)]["primitives"][0]["attributes"]["_PRT_SH2"].get<size_t>()]["bufferView"].get<size_t>();
  j["bufferViews"][sh2View]["byteOffset"] = buffer.size();
  testutil::writeAll(dir.file("p.gltf"), j.dump());
  ASSERT_EQ(run(concat(bakeGltfArgs(dir.file("p.gltf"), dir.file("q.json"), dir.file("q.glb"), 3), {"--seed", "9"})).status, 0);
  ASSERT_TRUE(loadModel(dir.file("q.glb"), &n, &error)) << error;
  ASSERT_EQ(n.images.size(), 1u);
  EXPECT_TRUE(viewBytes(n, size_t(n.images[0].bufferView)) == png);
  validate({dir.file("q.glb")});
}

// The extensions the loader accepts (here only declared) do not stop the reuse, nor does an application's
// "extensions" key inside extras; a reused accessor keeps its name and extras: the same settings write the
// same document.
TEST(BakedGltf, ReBakingInPlaceKeepsWhatTheFileAdds) {
  testutil::TempDir dir;
  ASSERT_EQ(run(bakeGltfArgs(kAssets + "/box_room.glb", dir.file("a.json"), dir.file("a.gltf"), 3)).status, 0);
  nlohmann::json j = gltfJson(dir.file("a.gltf"));
  j["extensionsUsed"] = {"KHR_xmp_json_ld", "EXT_lights_image_based", "KHR_animation_pointer"};
  j["nodes"][0]["extras"] = {{"extensions", {{"MY_APP_note", nlohmann::json::object()}}}};
  const size_t sh0 = j["meshes"][0]["primitives"][0]["attributes"]["_PRT_SH0"].get<size_t>();
  j["accessors"][sh0]["name"] = "my sh0";
  j["accessors"][sh0]["extras"] = {{"k", 1}};
  testutil::writeAll(dir.file("x.gltf"), j.dump());
  const auto r = run(bakeGltfArgs(dir.file("x.gltf"), dir.file("y.json"), dir.file("y.gltf"), 3));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(r.output.find("warning"), std::string::npos) << r.output;
  EXPECT_TRUE(gltfJson(dir.file("y.gltf")) == j);
}

// --coherent and --origin-offset reach the rays (the coefficients differ from the default bake's) and are
// recorded alike in the manifest (read back by readBake) and in the baked glTF.
TEST(BakedGltf, CoherentAndOriginOffsetAreAppliedAndRecorded) {
  testutil::TempDir dir;
  const std::string asset = kAssets + "/box_room.glb";
  ASSERT_EQ(run(bakeGltfArgs(asset, dir.file("d.json"), dir.file("d.gltf"), 3)).status, 0);
  for (const std::vector<std::string>& flags : std::vector<std::vector<std::string>>{{"--coherent"}, {"--origin-offset", "0.001"}}) {
    const std::string flag = commandLine(flags);
    const auto r = run(concat(bakeGltfArgs(asset, dir.file("x.json"), dir.file("x.gltf"), 3), flags));
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_NE(testutil::readAll(dir.file("x.bin")), testutil::readAll(dir.file("d.bin"))) << flag;
    prt::StoredBake b;
    std::string err;
    ASSERT_TRUE(prt::readBake(dir.file("x.json"), &b, &err)) << err;
    const nlohmann::json gltf = gltfJson(dir.file("x.gltf"));
    const nlohmann::json& x = gltf["asset"]["extras"]["prtbake"];
    const bool coherent = flag == "--coherent";
    EXPECT_EQ(b.settings.coherent, coherent) << flag;
    EXPECT_EQ(x["coherent"], coherent) << flag;
    EXPECT_EQ(b.settings.originOffset, coherent ? 1e-5 : 0.001) << flag;
    EXPECT_EQ(x["originOffset"], coherent ? 1e-5 : 0.001) << flag;
  }
}

// The valid glTF 2.0 that earlier versions refused, generated here: sparse index accessors (with and without
// a bufferView), sparse EXT_mesh_gpu_instancing TRS accessors, and Draco bitstreams 2.0 and 2.1 (encoded by
// the Draco library as 2.2 with the sequential method, then rewritten into the older layout: the version
// bytes, and the connectivity counts as uint32 instead of varints; the library decodes them, and that is
// what older exporters wrote). Each loads to the geometry it encodes, bakes, and its baked glTF validates.
namespace {

using testutil::appendBytes;

// A unit quad in z = 0 (4 vertices, normals +z) as a .gltf with its buffer in a data: URI. `indices` is the
// accessor JSON of the primitive's indices (it may refer to bufferViews 2 and up, which `extraBin` holds,
// starting at byte 96 of the buffer).
nlohmann::json quadGltf(const nlohmann::json& indices, const std::string& extraBin, const nlohmann::json& extraViews) {
  std::string bin;
  for (float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 1.f, 1.f, 0.f, 0.f, 1.f, 0.f}) appendBytes(bin, v);
  for (int i = 0; i < 4; ++i)
    for (float v : {0.f, 0.f, 1.f}) appendBytes(bin, v);
  bin += extraBin;
  nlohmann::json j = nlohmann::json::parse(R"({
    "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2}]}],
    "accessors": [
      {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
      {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48, "target": 34962},
                    {"buffer": 0, "byteOffset": 48, "byteLength": 48, "target": 34962}]})");
  j["accessors"].push_back(indices);
  for (const auto& v : extraViews) j["bufferViews"].push_back(v);
  j["buffers"] =
      nlohmann::json::array({{{"byteLength", bin.size()}, {"uri", "data:application/octet-stream;base64," + prt::base64Encode(bin)}}});
  return j;
}

// The quad's indices [0 1 2, 0 2 3] through a sparse accessor: with a bufferView, the dense [0 1 2, 0 3 2]
// (the second triangle wound the wrong way) corrected by the sparse [4 -> 2, 5 -> 3]; without one, all six
// from the sparse substitution of zeros.
nlohmann::json sparseIndicesGltf(bool withBufferView) {
  const std::vector<uint16_t> at = withBufferView ? std::vector<uint16_t>{4, 5} : std::vector<uint16_t>{0, 1, 2, 3, 4, 5};
  const std::vector<uint16_t> values = withBufferView ? std::vector<uint16_t>{2, 3} : std::vector<uint16_t>{0, 1, 2, 0, 2, 3};
  std::string extra;
  for (uint16_t i : {0, 1, 2, 0, 3, 2}) appendBytes(extra, i);  // 12 bytes at 96: the dense indices
  for (uint16_t i : at) appendBytes(extra, i);                  // at 108: the sparse indices
  for (uint16_t i : values) appendBytes(extra, i);              // then the sparse values
  const size_t n = at.size();
  const nlohmann::json views = nlohmann::json::array({{{"buffer", 0}, {"byteOffset", 96}, {"byteLength", 12}, {"target", 34963}},
                                                      {{"buffer", 0}, {"byteOffset", 108}, {"byteLength", 2 * n}},
                                                      {{"buffer", 0}, {"byteOffset", 108 + 2 * n}, {"byteLength", 2 * n}}});
  nlohmann::json acc = {
      {"componentType", 5123},
      {"count", 6},
      {"type", "SCALAR"},
      {"sparse", {{"count", n}, {"indices", {{"bufferView", 3}, {"componentType", 5123}}}, {"values", {{"bufferView", 4}}}}}};
  if (withBufferView) acc["bufferView"] = 2;
  return quadGltf(acc, extra, views);
}

// The quad as a Draco mesh (positions only, unique id 0), sequential encoding, bitstream 2.`minor`.
std::string dracoQuad(int minor) {
  draco::Mesh mesh;
  const float pos[] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  mesh.set_num_points(4);
  draco::GeometryAttribute ga;
  ga.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_FLOAT32, false, 12, 0);
  const int id = mesh.AddAttribute(ga, true, 4);
  for (int i = 0; i < 4; ++i) mesh.attribute(id)->SetAttributeValue(draco::AttributeValueIndex(i), pos + 3 * i);
  mesh.AddFace({draco::PointIndex(0), draco::PointIndex(1), draco::PointIndex(2)});
  mesh.AddFace({draco::PointIndex(0), draco::PointIndex(2), draco::PointIndex(3)});
  draco::Encoder encoder;
  encoder.SetSpeedOptions(10, 10);  // no quantization, no prediction, uncompressed indices
  encoder.SetEncodingMethod(draco::MESH_SEQUENTIAL_ENCODING);
  draco::EncoderBuffer buffer;
  EXPECT_TRUE(encoder.EncodeMeshToBuffer(mesh, &buffer).ok());
  std::string s(buffer.data(), buffer.size());
  // Header: "DRACO", major, minor, encoder type, method, flags (2 bytes); then varint faces, varint points
  // (one byte each here). Bitstreams before 2.2 store both as uint32.
  EXPECT_EQ(s.substr(0, 7), std::string("DRACO\x02\x02", 7));
  if (minor == 2) return s;
  std::string old = s.substr(0, 11);
  old[6] = char(minor);
  appendBytes(old, uint32_t(uint8_t(s[11])));
  appendBytes(old, uint32_t(uint8_t(s[12])));
  return old + s.substr(13);
}

nlohmann::json dracoGltf(int minor) {
  const std::string stream = dracoQuad(minor);
  std::string bin = stream;
  nlohmann::json j = nlohmann::json::parse(R"({
    "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
    "extensionsUsed": ["KHR_draco_mesh_compression"], "extensionsRequired": ["KHR_draco_mesh_compression"],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1,
                                "extensions": {"KHR_draco_mesh_compression": {"bufferView": 0, "attributes": {"POSITION": 0}}}}]}],
    "accessors": [{"componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
                  {"componentType": 5123, "count": 6, "type": "SCALAR"}]})");
  j["bufferViews"] = nlohmann::json::array({{{"buffer", 0}, {"byteLength", stream.size()}}});
  j["buffers"] =
      nlohmann::json::array({{{"byteLength", bin.size()}, {"uri", "data:application/octet-stream;base64," + prt::base64Encode(bin)}}});
  return j;
}

// A triangle drawn twice by EXT_mesh_gpu_instancing, its TRANSLATION accessor all zeros but for a sparse
// element 1 = (2, 0, 0).
nlohmann::json sparseInstancesGltf() {
  std::string extra;
  appendBytes(extra, uint16_t(1));
  appendBytes(extra, uint16_t(0));  // padding
  for (float v : {2.f, 0.f, 0.f}) appendBytes(extra, v);
  for (uint16_t i : {0, 1, 2, 0}) appendBytes(extra, i);
  const nlohmann::json views = nlohmann::json::array({{{"buffer", 0}, {"byteOffset", 96}, {"byteLength", 2}},
                                                      {{"buffer", 0}, {"byteOffset", 100}, {"byteLength", 12}},
                                                      {{"buffer", 0}, {"byteOffset", 112}, {"byteLength", 6}, {"target", 34963}}});
  nlohmann::json j = quadGltf({{"bufferView", 4}, {"componentType", 5123}, {"count", 3}, {"type", "SCALAR"}}, extra, views);
  j["accessors"].push_back(
      {{"componentType", 5126},
       {"count", 2},
       {"type", "VEC3"},
       {"sparse", {{"count", 1}, {"indices", {{"bufferView", 2}, {"componentType", 5123}}}, {"values", {{"bufferView", 3}}}}}});
  j["extensionsUsed"] = {"EXT_mesh_gpu_instancing"};
  j["nodes"][0]["extensions"] = {{"EXT_mesh_gpu_instancing", {{"attributes", {{"TRANSLATION", 3}}}}}};
  return j;
}

}  // namespace

TEST(BakedGltf, NewlyAcceptedInputsLoadBakeAndValidate) {
  testutil::TempDir dir;
  struct Case {
    std::string name;
    nlohmann::json doc;
    std::vector<uint32_t> triangles;  // of the first primitive, as loaded
    size_t instances;
  };
  const std::vector<Case> cases = {
      {"sparse-indices", sparseIndicesGltf(true), {0, 1, 2, 0, 2, 3}, 1},
      {"sparse-indices-only", sparseIndicesGltf(false), {0, 1, 2, 0, 2, 3}, 1},
      {"sparse-gpu-instances", sparseInstancesGltf(), {0, 1, 2}, 2},
      {"draco-2.0", dracoGltf(0), {0, 1, 2, 0, 2, 3}, 1},
      {"draco-2.1", dracoGltf(1), {0, 1, 2, 0, 2, 3}, 1},
      {"draco-2.2", dracoGltf(2), {0, 1, 2, 0, 2, 3}, 1},
  };
  std::vector<Baked> baked;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string in = dir.file(c.name + ".gltf");
    testutil::writeAll(in, c.doc.dump());
    prt::Scene scene;
    std::string error;
    ASSERT_TRUE(prt::loadGltf(in, prt::LoadOptions(), &scene, &error)) << error;
    ASSERT_EQ(scene.instances.size(), c.instances);
    EXPECT_EQ(scene.primitives[0].triangles, c.triangles);
    if (c.name.rfind("draco", 0) == 0) {
      EXPECT_EQ(scene.primitives[0].positions, (std::vector<prt::Vec3f>{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}));
    }
    if (c.instances == 2) {
      EXPECT_EQ(scene.instances[1].world.transformPoint({0, 0, 0}), (prt::Vec3d{2, 0, 0}));
    }
    Baked b{in, dir.file(c.name + ".json"), dir.file(c.name + ".glb")};
    const auto r = run(bakeGltfArgs(b.input, b.manifest, b.gltf, 2));
    ASSERT_EQ(r.status, 0) << r.output;
    baked.push_back(b);
  }
  std::vector<std::string> files;
  for (const Baked& b : baked) files.push_back(b.gltf);
  validate(files);
  // checkBaked reads with tinygltf, which refuses an index accessor without a bufferView (the spec allows it).
  for (const Baked& b : baked)
    if (b.input.find("sparse-indices-only") == std::string::npos) checkBaked(b);
}

namespace {
// The bake as the baked glTF's attributes hold it: the manifest's bake with its coefficients replaced by the
// attributes' values (prefix: the engine's or the stored set), found through each primitive's
// extras.prtbake.instance.
prt::StoredBake bakeFromAttributes(const prt::StoredBake& bake, const tinygltf::Model& m, const std::string& prefix) {
  prt::StoredBake f = bake;
  const auto attrs = prt::prtAttributes(bake.result.coefficientCount, bake.result.channels, prefix);
  const size_t nc = size_t(bake.result.coefficientCount), groups = (nc + 3) / 4;
  std::fill(f.result.coefficients.begin(), f.result.coefficients.end(), std::nanf(""));
  for (const tinygltf::Mesh& mesh : m.meshes)
    for (const tinygltf::Primitive& prim : mesh.primitives) {
      const tinygltf::Value& e = prim.extras.Get("prtbake");
      if (!e.IsObject()) continue;
      const prt::InstanceRange& r = bake.result.instances[size_t(e.Get("instance").GetNumberAsInt())];
      for (size_t a = 0; a < attrs.size(); ++a) {
        const std::vector<std::string> el = elements(m, prim.attributes.at(attrs[a].first));
        for (size_t v = 0; v < r.vertexCount; ++v)
          std::memcpy(&f.result.coefficients[((r.firstVertex + v) * size_t(bake.result.channels) + a / groups) * nc + 4 * (a % groups)],
                      el[v].data(), sizeof(float) * size_t(attrs[a].second));
      }
    }
  return f;
}
}  // namespace

// The default baked glTF dotted with lighting is what `prtbake render` shows of the stored bake, for every
// projection and frame: its attributes are standard coefficients in the bake's frame (an optimal bake's
// A_n c), rendered as a standard bake. For the unregularised optimal projection they also equal an
// independent standard bake of the same rays, up to rounding; --gltf-stored adds the stored coefficients.
TEST(BakedGltf, AttributesShadeLikeTheRenderOfTheStoredBake) {
  testutil::TempDir dir;
  const std::string in = kAssets + "/instanced.gltf";  // two nodes, one non-uniformly scaled
  prt::Scene scene;
  std::string error;
  ASSERT_TRUE(prt::loadGltf(in, prt::LoadOptions(), &scene, &error)) << error;
  prt::SkySettings sky;
  sky.width = 64;
  sky.height = 32;
  const prt::ShLight light = prt::projectEquirect(prt::makeSky(sky), 3);
  prt::RenderSettings rs;
  rs.width = 96;
  rs.height = 72;
  rs.supersampling = 1;
  int k = 0;
  for (const char* frame : {"mesh", "world"}) {
    const std::string standard = dir.file(std::string("std-") + frame + ".json");
    ASSERT_EQ(run(concat(bakeGltfArgs(in, standard, dir.file("std.glb"), 3), {"--projection", "standard", "--frame", frame})).status, 0);
    prt::StoredBake std;
    ASSERT_TRUE(prt::readBake(standard, &std, &error)) << error;
    for (const std::vector<std::string>& projectionOptions :
         std::vector<std::vector<std::string>>{{"--projection", "optimal"}, {"--regularization", "0.001"}, {"--projection", "standard"}}) {
      const std::string projection = commandLine(projectionOptions);
      SCOPED_TRACE(std::string(frame) + " " + projection);
      const Baked c{in, dir.file(std::to_string(k) + ".json"), dir.file(std::to_string(k) + ".glb")};
      ++k;
      const auto r =
          run(concat(concat(bakeGltfArgs(c.input, c.manifest, c.gltf, 3), projectionOptions), {"--frame", frame, "--gltf-stored"}));
      ASSERT_EQ(r.status, 0) << r.output;
      checkBaked(c);
      prt::StoredBake bake;
      ASSERT_TRUE(prt::readBake(c.manifest, &bake, &error)) << error;
      tinygltf::Model out;
      ASSERT_TRUE(loadModel(c.gltf, &out, &error)) << error;
      prt::StoredBake engine = bakeFromAttributes(bake, out, "_PRT_SH");
      engine.settings.projection = prt::Projection::Standard;
      engine.settings.regularization = 0.0;
      EXPECT_EQ(bakeFromAttributes(bake, out, prt::kStoredPrefix).result.coefficients, bake.result.coefficients);
      prt::Image a, b;
      ASSERT_TRUE(prt::render(scene, bake, &light, rs, nullptr, &a, &error)) << error;
      ASSERT_TRUE(prt::render(scene, engine, &light, rs, nullptr, &b, &error)) << error;
      double top = 0.0, diff = 0.0;
      for (size_t i = 0; i < a.pixels.size(); ++i) {
        top = std::max(top, double(a.pixels[i]));
        diff = std::max(diff, double(std::abs(a.pixels[i] - b.pixels[i])));
      }
      EXPECT_LE(diff, 1e-5 * top);
      if (projection == "--projection optimal") {
        double d = 0.0;
        for (size_t i = 0; i < std.result.coefficients.size(); ++i)
          d = std::max(d, double(std::abs(engine.result.coefficients[i] - std.result.coefficients[i])));
        EXPECT_LT(d, 1e-4) << "A_n c against the standard bake of the same rays";
      }
    }
  }
  // --gltf-stored without --gltf is a command-line error.
  const auto r = run({kExe, "bake", in, "-o", dir.file("x.json"), "--gltf-stored", "-q"});
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("prtbake: error: --gltf-stored needs --gltf"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("x.json")));
}

// `prtbake shade --gltf`: LIT.bin holds render's per-vertex irradiance (vertexIrradiance) and the glTF, valid,
// each baked primitive's COLOR_0 = base colour / pi * E under one unlit material, on the RGB cornell_box bake.
namespace {
// Bakes `in` (b.json, with bakeArgs), makes a small sky light (light.json) and shades the bake with it into
// lit.json and lit.glb, all in dir.
void bakeAndShade(const testutil::TempDir& dir, const std::string& in, const std::vector<std::string>& bakeArgs) {
  ASSERT_EQ(run(concat({kExe, "bake", in, "-o", dir.file("b.json"), "--samples", "64", "-q"}, bakeArgs)).status, 0);
  ASSERT_EQ(run({kExe, "sky", "-o", dir.file("sky.exr"), "--width", "64", "--height", "32"}).status, 0);
  ASSERT_EQ(run({kExe, "light", dir.file("sky.exr"), "-o", dir.file("light.json")}).status, 0);
  const auto r = run({kExe, "shade", dir.file("b.json"), "--scene", in, "--light", dir.file("light.json"), "-o", dir.file("lit.json"),
                      "--gltf", dir.file("lit.glb")});
  ASSERT_EQ(r.status, 0) << r.output;
}
}  // namespace

TEST(BakedGltf, ShadeWritesVertexLightingThatValidates) {
  testutil::TempDir dir;
  const std::string in = kAssets + "/cornell_box.glb", bake = dir.file("b.json"), light = dir.file("light.json");
  const std::string glb = dir.file("lit.glb");
  bakeAndShade(dir, in, {"--bounces", "1"});
  validate({glb});
  prt::StoredBake b;
  prt::Scene scene;
  prt::ShLight l;
  std::string error;
  ASSERT_TRUE(prt::readBake(bake, &b, &error)) << error;
  ASSERT_TRUE(prt::loadGltf(in, prt::LoadOptions(), &scene, &error)) << error;
  ASSERT_TRUE(prt::readLight(light, &l, &error)) << error;
  const std::vector<std::array<double, 3>> e = prt::vertexIrradiance(scene, b, l);
  const std::string bin = testutil::readAll(dir.file("lit.bin"));
  ASSERT_EQ(bin.size(), e.size() * 3 * sizeof(float));
  for (size_t v = 0; v < e.size(); ++v)
    for (int c = 0; c < 3; ++c) {
      float x;
      std::memcpy(&x, bin.data() + (v * 3 + size_t(c)) * 4, 4);
      ASSERT_EQ(x, float(e[v][size_t(c)])) << v;
    }
  tinygltf::Model out;
  ASSERT_TRUE(loadModel(glb, &out, &error)) << error;
  size_t checked = 0;
  for (const tinygltf::Mesh& mesh : out.meshes)
    for (const tinygltf::Primitive& prim : mesh.primitives) {
      const prt::InstanceRange& ir = b.result.instances[size_t(prim.extras.Get("prtbake").Get("instance").GetNumberAsInt())];
      EXPECT_FALSE(prim.attributes.count("_PRT_SH0"));
      const tinygltf::Material& m = out.materials[size_t(prim.material)];
      EXPECT_TRUE(m.extensions.count("KHR_materials_unlit"));
      const prt::Primitive& p = scene.primitives[size_t(scene.instances[&ir - b.result.instances.data()].primitive)];
      const std::vector<std::string> el = elements(out, prim.attributes.at("COLOR_0"));
      ASSERT_EQ(el.size(), ir.vertexCount);
      for (size_t v = 0; v < ir.vertexCount; ++v)
        for (int c = 0; c < 3; ++c) {
          float x;
          std::memcpy(&x, el[v].data() + 4 * c, 4);
          EXPECT_NEAR(x, p.baseColor[c] / testutil::kPi * e[ir.firstVertex + v][size_t(c)], 1e-5) << v;
          ++checked;
        }
    }
  EXPECT_EQ(checked, b.result.vertices * 3);
}

// shade --gltf of a lightmap bake: the materials stay, the transfer attributes go, and each baked primitive's
// PRTBAKE_irradiance_lightmap names an RGBA half-float texture of E (the shade's own irradiance lightmap, within half
// float's rounding; alpha 1); the file validates.
TEST(BakedGltf, ShadeOfALightmapBakeBindsIrradianceLightmaps) {
  testutil::TempDir dir;
  const std::string in = kAssets + "/lightmap_courtyard.glb", glb = dir.file("lit.glb");
  bakeAndShade(dir, in, {"--lightmap", "32"});
  validate({glb});
  const nlohmann::json doc = gltfJson(glb), input = gltfJson(in);
  EXPECT_EQ(doc["asset"]["extras"]["prtbake"]["format"], "prtbake-lightmap-lighting");
  EXPECT_EQ(doc["extensionsUsed"], nlohmann::json::array({"PRTBAKE_irradiance_lightmap"}));
  EXPECT_EQ(doc["materials"], input["materials"]);
  const nlohmann::json schema = nlohmann::json::parse(testutil::readAll(
      kAssets + "/../extensions/PRTBAKE_irradiance_lightmap/schema/mesh.primitive.PRTBAKE_irradiance_lightmap.schema.json"));
  size_t primitives = 0;
  for (const auto& mesh : doc["meshes"])
    for (const auto& prim : mesh["primitives"]) {
      EXPECT_FALSE(prim["attributes"].contains("_PRT_SH0"));
      const auto& lm = prim["extensions"]["PRTBAKE_irradiance_lightmap"];
      const size_t instance = prim["extras"]["prtbake"]["instance"].get<size_t>();
      EXPECT_EQ(lm["texCoord"], 1);
      EXPECT_EQ(lm["intensity"], 1.0);
      EXPECT_EQ(testutil::schemaProblem(lm, schema, "primitive"), "");
      EXPECT_EQ(lm["texture"]["uri"], "lit.lightmap" + std::to_string(instance) + ".irradiance.exr");
      prt::Image rgba, e;
      std::string error;
      ASSERT_TRUE(prt::readImage(dir.file(lm["texture"]["uri"].get<std::string>()), &rgba, &error)) << error;
      ASSERT_TRUE(prt::readImage(dir.file("lit.lightmap" + std::to_string(instance) + ".exr"), &e, &error)) << error;
      ASSERT_EQ(rgba.channels, 4);
      ASSERT_EQ(rgba.width, 32);
      for (size_t t = 0; t < size_t(rgba.width) * size_t(rgba.height); ++t) {
        for (size_t c = 0; c < 3; ++c) {
          const float x = e.pixels[3 * t + c];
          EXPECT_LE(std::abs(rgba.pixels[4 * t + c] - x), std::ldexp(std::abs(x), -11) + std::ldexp(1.0f, -25)) << t;
        }
        EXPECT_EQ(rgba.pixels[4 * t + 3], 1.0f);
      }
      ++primitives;
    }
  EXPECT_EQ(primitives, 5u);
}

namespace {
// How many times argv (which must succeed) opens each of the files `names` of dir, counted by strace.
std::map<std::string, int> opensOf(const std::vector<std::string>& argv, const testutil::TempDir& dir,
                                   const std::vector<std::string>& names) {
  const std::string log = dir.file("strace.log");
  // (LeakSanitizer cannot run under ptrace: off for the traced process of the sanitizer build.)
  const char* asan = std::getenv("ASAN_OPTIONS");
  testutil::RunOptions options;
  options.env = {"ASAN_OPTIONS=" + (asan && *asan ? std::string(asan) + ":" : std::string()) + "detect_leaks=0"};
  const auto r = run(concat({"strace", "-f", "-qq", "-e", "trace=open,openat,openat2", "-o", log}, argv), options);
  EXPECT_EQ(r.status, 0) << commandLine(argv) << "\n" << r.output;
  EXPECT_EQ(r.output.find("strace:"), std::string::npos) << r.output;
  std::map<std::string, int> opens;
  std::istringstream lines(testutil::readAll(log));
  std::string line;
  while (std::getline(lines, line))
    for (const std::string& name : names)
      if (line.find("\"" + dir.file(name) + "\"") != std::string::npos) ++opens[name];
  return opens;
}
}  // namespace

// The input is read once: the loader keeps the file as it read it (its JSON, its buffers' bytes, the views
// it decoded, the texture files it read: gltf/document.h) and the baked glTF writer edits that instead of
// reading the file again. Counted under strace: a .glb is opened once by bake --gltf; a .gltf, its external
// buffer and its texture once each by bake --gltf (the texture by the writer alone; with --bounces the
// loader decodes it for the albedo and the writer embeds those bytes), merge --gltf --input and shade --gltf.
TEST(BakedGltf, TheInputIsReadOnce) {
  testutil::TempDir dir;
  const std::string glb = dir.file("room.glb"), gltf = dir.file("scene.gltf");
  testutil::writeAll(glb, testutil::readAll(kAssets + "/box_room.glb"));
  // A textured ground under a box, as a .gltf with its buffer and its PNG base colour texture in files.
  prt::GltfDocument doc;
  prt::GltfPrimitiveData ground = prt::grid({-2, 0, 2}, {4, 0, 0}, {0, 0, -4}, 8, 8);
  for (const prt::Vec3f& p : ground.positions) ground.texcoords.push_back({(p[0] + 2.0f) / 4.0f, (2.0f - p[2]) / 4.0f});
  ground.material = 0;
  doc.meshes = {{ground}, {prt::box({-0.5, 0, -0.5}, {0.5, 1, 0.5}, 2, false)}};
  doc.nodes = {{"ground", 0, {}, {}, {}, {}, {}}, {"box", 1, {}, {}, {}, {}, {}}};
  doc.scenes = {{0, 1}};
  prt::GltfMaterialData material;
  material.baseColorTexture = 0;
  material.metallicFactor = 0.0;
  doc.materials = {material};
  prt::Image texture(2, 2, 4);
  texture.pixels = {0.8f, 0.2f, 0.2f, 1, 0.2f, 0.8f, 0.2f, 1, 0.2f, 0.2f, 0.8f, 1, 0.8f, 0.8f, 0.8f, 1};
  std::string error, bin;
  ASSERT_TRUE(prt::writeImage(dir.file("tex.png"), texture, &error)) << error;
  doc.images = {{testutil::readAll(dir.file("tex.png")), "image/png", 10497, 10497}};
  nlohmann::json j = nlohmann::json::parse(prt::gltfText(doc));
  const std::string uri = j["buffers"][0]["uri"].get<std::string>();
  ASSERT_TRUE(prt::base64Decode(uri.substr(uri.find(',') + 1), &bin));
  testutil::writeAll(dir.file("scene.bin"), bin);
  j["buffers"][0]["uri"] = "scene.bin";
  j["images"][0].erase("bufferView");
  j["images"][0]["uri"] = "tex.png";
  testutil::writeAll(gltf, j.dump());

  using Opens = std::map<std::string, int>;
  const std::vector<std::string> names{"room.glb", "scene.gltf", "scene.bin", "tex.png"};
  const Opens once{{"scene.gltf", 1}, {"scene.bin", 1}, {"tex.png", 1}};
  auto bake = [&](const std::string& in, const std::string& out, const std::vector<std::string>& extra) {
    std::vector<std::string> argv = concat({kExe, "bake", in, "-o", dir.file(out + ".json"), "--samples", "8", "-q"}, extra);
    return out.find(".gl") != std::string::npos ? concat(argv, {"--gltf", dir.file(out)}) : argv;
  };
  EXPECT_EQ(opensOf(bake(glb, "a.glb", {}), dir, names), (Opens{{"room.glb", 1}}));
  EXPECT_EQ(opensOf(bake(gltf, "b.gltf", {}), dir, names), once);
  EXPECT_EQ(opensOf(bake(gltf, "c.glb", {"--bounces", "1"}), dir, names), once);
  // The texture is in the baked glTF, as the file has it.
  const nlohmann::json out = gltfJson(dir.file("b.gltf"));
  ASSERT_TRUE(out["images"][0].contains("bufferView")) << out["images"].dump();
  for (const char* shard : {"0", "1"}) {
    const auto r = run(bake(gltf, std::string("s") + shard, {"--shard", std::string(shard) + "/2"}));
    ASSERT_EQ(r.status, 0) << r.output;
  }
  EXPECT_EQ(
      opensOf({kExe, "merge", dir.file("m.json"), dir.file("s0.json"), dir.file("s1.json"), "--gltf", dir.file("m.glb"), "--input", gltf},
              dir, names),
      once);
  const std::string light = dir.file("light.json");
  ASSERT_EQ(run({kExe, "sky", "-o", dir.file("sky.exr"), "--width", "32", "--height", "16"}).status, 0);
  ASSERT_EQ(run({kExe, "light", dir.file("sky.exr"), "-o", light}).status, 0);
  EXPECT_EQ(opensOf({kExe, "shade", dir.file("c.glb.json"), "--scene", gltf, "--light", light, "-o", dir.file("lit.json"), "--gltf",
                     dir.file("lit.glb")},
                    dir, names),
            once);
}

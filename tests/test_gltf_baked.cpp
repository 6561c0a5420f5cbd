// The baked glTF: every file baked from the bundled assets and from ../shared/gltf-samples is validated by
// the Khronos glTF-Validator (zero errors) and reloaded with tinygltf (an independent reader) to check that
// its _PRT_SH* attributes equal the manifest's buffer bit for bit, that every baked node has its own mesh,
// and that the rest of the scene (accessor data, materials, images, animations, skins) survived.
#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "prt/gltf_baked.h"
#include "prt/output.h"
#include "test_util.h"

using testutil::quote;
using testutil::run;

namespace {
const std::string kExe = PRTBAKE_EXE;
const std::string kAssets = PRTBAKE_ASSETS;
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
  const size_t size = size_t(tinygltf::GetComponentSizeInBytes(uint32_t(a.componentType)) * tinygltf::GetNumComponentsInType(uint32_t(a.type)));
  const size_t stride = v.byteStride ? v.byteStride : size;
  for (size_t i = 0; i < a.count; ++i)
    out.emplace_back(reinterpret_cast<const char*>(b.data.data()) + v.byteOffset + a.byteOffset + i * stride, size);
  return out;
}

struct Baked {
  std::string input, manifest, gltf;
};

// Checks a baked glTF against its manifest and its input. Returns the number of attributes checked.
void checkBaked(const Baked& c) {
  SCOPED_TRACE(c.input);
  prt::BakeFiles bake;
  std::string error;
  ASSERT_TRUE(prt::readBake(c.manifest, &bake, &error)) << error;
  tinygltf::Model in, out;
  ASSERT_TRUE(loadModel(c.input, &in, &error)) << error;
  ASSERT_TRUE(loadModel(c.gltf, &out, &error)) << c.gltf << ": " << error;

  // The rest of the scene survived.
  EXPECT_EQ(out.nodes.size(), in.nodes.size());
  EXPECT_EQ(out.materials.size(), in.materials.size());
  EXPECT_EQ(out.textures.size(), in.textures.size());
  EXPECT_EQ(out.samplers.size(), in.samplers.size());
  EXPECT_EQ(out.animations.size(), in.animations.size());
  EXPECT_EQ(out.skins.size(), in.skins.size());
  EXPECT_EQ(out.cameras.size(), in.cameras.size());
  EXPECT_EQ(out.scenes.size(), in.scenes.size());
  EXPECT_EQ(out.extensionsUsed, in.extensionsUsed);
  EXPECT_EQ(out.buffers.size(), 1u);
  ASSERT_EQ(out.images.size(), in.images.size());
  for (const tinygltf::Image& im : out.images) {
    EXPECT_TRUE(im.uri.empty());
    ASSERT_GE(im.bufferView, 0);
    EXPECT_GT(out.bufferViews[size_t(im.bufferView)].byteLength, 0u);
    EXPECT_FALSE(im.mimeType.empty());
  }
  for (size_t a = 0; a < in.accessors.size(); ++a) {
    ASSERT_LT(a, out.accessors.size());
    EXPECT_EQ(elements(out, int(a)), elements(in, int(a))) << "accessors[" << a << "]";
  }
  for (size_t n = 0; n < in.nodes.size(); ++n) {
    EXPECT_EQ(out.nodes[n].skin, in.nodes[n].skin);
    EXPECT_EQ(out.nodes[n].children, in.nodes[n].children);
    EXPECT_EQ(out.nodes[n].mesh >= 0, in.nodes[n].mesh >= 0);
  }

  // Conventions in asset.extras.prtbake.
  const tinygltf::Value& conv = out.asset.extras.Get("prtbake");
  ASSERT_TRUE(conv.IsObject());
  EXPECT_EQ(conv.Get("bands").GetNumberAsInt(), bake.bands);
  EXPECT_EQ(conv.Get("samples").GetNumberAsInt(), bake.samples);
  EXPECT_EQ(conv.Get("projection").Get<std::string>(), bake.projection);
  EXPECT_EQ(conv.Get("frame").Get<std::string>(), bake.frame);
  EXPECT_EQ(conv.Get("basis").Get("phase").Get<std::string>(), "condon-shortley");

  // Every baked node has its own mesh; the attributes equal the manifest's buffer bit for bit.
  const int nc = bake.coefficientCount;
  const auto attrs = prt::prtAttributes(nc);
  std::map<int, int> meshOwner;
  for (size_t k = 0; k < bake.instances.size(); ++k) {
    const prt::InstanceRange& r = bake.instances[k];
    const int mesh = out.nodes[size_t(r.node)].mesh;
    ASSERT_GE(mesh, 0);
    const auto owner = meshOwner.emplace(mesh, r.node);
    EXPECT_EQ(owner.first->second, r.node) << "meshes[" << mesh << "] is drawn by two baked nodes";
    const tinygltf::Primitive& prim = out.meshes[size_t(mesh)].primitives[size_t(r.primitive)];
    const tinygltf::Primitive& orig = in.meshes[size_t(r.mesh)].primitives[size_t(r.primitive)];
    for (const auto& kv : orig.attributes) EXPECT_EQ(prim.attributes.at(kv.first), kv.second) << kv.first;
    EXPECT_EQ(prim.indices, orig.indices);
    EXPECT_EQ(prim.material, orig.material);
    EXPECT_EQ(prim.extras.Get("prtbake").Get("instance").GetNumberAsInt(), int(k));
    for (size_t g = 0; g < attrs.size(); ++g) {
      const auto it = prim.attributes.find(attrs[g].first);
      ASSERT_NE(it, prim.attributes.end()) << attrs[g].first;
      const tinygltf::Accessor& acc = out.accessors[size_t(it->second)];
      EXPECT_EQ(acc.componentType, TINYGLTF_COMPONENT_TYPE_FLOAT);
      EXPECT_EQ(tinygltf::GetNumComponentsInType(uint32_t(acc.type)), attrs[g].second);
      ASSERT_EQ(acc.count, r.vertexCount);
      const std::vector<std::string> el = elements(out, it->second);
      for (size_t v = 0; v < r.vertexCount; ++v)
        ASSERT_EQ(std::memcmp(el[v].data(), &bake.coefficients[(r.firstVertex + v) * size_t(nc) + 4 * g],
                              sizeof(float) * size_t(attrs[g].second)), 0)
            << attrs[g].first << " of vertex " << v << " of instance " << k;
    }
  }
}

// Runs the validator on all files at once; expects zero errors in each.
void validate(const std::vector<std::string>& files) {
  ASSERT_TRUE(std::filesystem::exists(kValidatorDir + "/node_modules/gltf-validator/package.json"))
      << "the Khronos glTF-Validator is not installed in " << kValidatorDir
      << ": run the CTest fixture gltf_validator_install (tools/install_gltf_validator.sh " << kValidatorDir << ")";
  std::string cmd = "node " + quote(kValidateJs) + " " + quote(kValidatorDir);
  for (const std::string& f : files) cmd += " " + quote(f);
  const auto r = run(cmd);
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

std::string bakeCommand(const std::string& in, const std::string& manifest, const std::string& gltf, int bands) {
  return quote(kExe) + " bake " + quote(in) + " -o " + quote(manifest) + " --gltf " + quote(gltf) +
         " --samples 16 --quiet --bands " + std::to_string(bands);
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
}

TEST(BakedGltf, BundledAssetsValidateAndMatchTheManifest) {
  testutil::TempDir dir;
  std::vector<Baked> cases;
  int k = 0;
  for (const auto& e : std::filesystem::directory_iterator(kAssets)) {
    const std::string ext = e.path().extension().string();
    if (ext != ".glb" && ext != ".gltf") continue;
    for (const char* outExt : {".glb", ".gltf"}) {
      Baked c{e.path().string(), dir.file(std::to_string(k) + ".json"), dir.file(std::to_string(k) + outExt)};
      const auto r = run(bakeCommand(c.input, c.manifest, c.gltf, 1 + k % 4));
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
    if (ext == ".glb" || ext == ".gltf") inputs.push_back(e.path().string());
  }
  std::sort(inputs.begin(), inputs.end());
  testutil::TempDir dir;
  std::vector<Baked> cases;
  std::vector<std::string> refused;
  for (size_t k = 0; k < inputs.size(); ++k) {
    const std::string& in = inputs[k];
    Baked c{in, dir.file(std::to_string(k) + ".json"), dir.file(std::to_string(k) + (k % 3 == 0 ? ".gltf" : ".glb"))};
    const auto r = run(bakeCommand(in, c.manifest, c.gltf, 1 + int(k % 4)));
    if (r.status == 0) {
      cases.push_back(c);
      continue;
    }
    // Only compressed inputs (issue 3) and scenes without triangles may fail, and then write nothing.
    const bool compressed = in.find("Draco") != std::string::npos || in.find("Meshopt") != std::string::npos;
    const bool noTriangles = r.output.find("no triangle primitives") != std::string::npos;
    EXPECT_TRUE(compressed || noTriangles) << in << "\n" << r.output;
    EXPECT_FALSE(std::filesystem::exists(c.manifest) || std::filesystem::exists(c.gltf)) << in;
    refused.push_back(in);
  }
  std::printf("baked %zu sample files, %zu refused (compressed or no triangles)\n", cases.size(), refused.size());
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
  const auto r = run(bakeCommand(in, dir.file("b.json"), dir.file("b.glb"), 2));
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
  ASSERT_EQ(run(bakeCommand(asset, m, g, 2)).status, 0);
  const std::string oldManifest = testutil::readAll(m), oldGltf = testutil::readAll(g);
  // A wrong extension, a Draco input, and an unwritable glTF path: errors, previous files untouched.
  auto bad = run(quote(kExe) + " bake " + quote(asset) + " -o " + quote(m) + " --gltf " + quote(dir.file("o.obj")) + " --samples 8 --quiet");
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find(".glb or .gltf"), std::string::npos) << bad.output;
  const std::string draco = kShared + "/gltf-samples/Box/glTF-Draco/Box.gltf";
  auto d = run(bakeCommand(draco, m, g, 2));
  EXPECT_NE(d.status, 0);
  EXPECT_NE(d.output.find("Box.gltf"), std::string::npos) << d.output;
  auto u = run(bakeCommand(asset, m, dir.file("missing/dir/o.glb"), 2));
  EXPECT_NE(u.status, 0);
  EXPECT_NE(u.output.find("missing/dir/o.glb"), std::string::npos) << u.output;
  auto s = run(quote(kExe) + " bake " + quote(asset) + " -o " + quote(m) + " --gltf " + quote(g) + " --shard 0/2 --samples 8 --quiet");
  EXPECT_NE(s.status, 0);
  // Output names that collide: -o o.gltf --gltf o.gltf.
  auto same = run(quote(kExe) + " bake " + quote(asset) + " -o " + quote(dir.file("o.gltf")) + " --gltf " +
                  quote(dir.file("./o.gltf")) + " --samples 8 --quiet");
  EXPECT_NE(same.status, 0);
  EXPECT_NE(same.output.find("two outputs"), std::string::npos) << same.output;
  EXPECT_EQ(testutil::readAll(m), oldManifest);
  EXPECT_EQ(testutil::readAll(g), oldGltf);
  std::set<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir.path)) names.insert(e.path().filename().string());
  EXPECT_EQ(names, (std::set<std::string>{"o.json", "o.bin", "o.glb"}));
}

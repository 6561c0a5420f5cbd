// Interreflected transfer (bake.h, Interreflection; albedo.h): closed forms of a spherical cavity, convex and
// closed scenes, cut-outs, channels, determinism, bad input.
#include "test_util.h"

#include <nlohmann/json.hpp>

#include "prt/files/output.h"
#include "prt/math/sh.h"
#include "prt/scene/image.h"
#include "prt/testing/procedural.h"

using namespace testutil;

namespace {

// The spherical cavity (procedural.h) with a cap of 60 degrees removed: F = (1 + cos a) / 2 = 0.75.
constexpr double kCap = kPi / 3.0;
const double kWall = (1.0 + std::cos(kCap)) / 2.0;

// The closed form (the issue's, derived from the sphere's uniform form factor): under a constant sky,
//   t_0 = (sqrt(pi)/2) (1 - F) sum_{k=0..N} (rho F)^k
// for a uniform albedo rho, and for a spatially varying one with rho its area mean (each pass's t is then
// uniform over the wall).
double cavityT0(double rho, int bounces) {
  double sum = 0.0, term = 1.0;
  for (int k = 0; k <= bounces; ++k, term *= rho * kWall) sum += term;
  return kT0 * (1.0 - kWall) * sum;
}

prt::Material diffuse(float r, float g, float b) {
  prt::Material m;
  m.name = "diffuse";
  m.baseColorFactor = {r, g, b, 1.0f};
  m.metallicFactor = 0.0f;
  return m;
}

prt::Scene cavityScene(const prt::Material& m, int rings = 24, int segments = 48) {
  prt::Scene s;
  prt::GltfPrimitiveData d = prt::sphericalCavity({0, 0, 0}, 1.0, kCap, rings, segments);
  d.material = 0;
  addInstance(s, d);
  s.materials.push_back(m);
  return s;
}

prt::BakeSettings bounceSettings(int bounces, int samples = 1024) {
  prt::BakeSettings s;
  s.bands = 3;
  s.samples = samples;
  s.projection = prt::Projection::Standard;
  s.bounces = bounces;
  return s;
}

// The mean over the vertices of t_0 of channel c.
double meanT0(const prt::BakeResult& r, int c) {
  const size_t stride = size_t(r.channels) * size_t(r.coefficientCount);
  double sum = 0.0;
  for (size_t v = 0; v < r.vertices; ++v) sum += r.coefficients[v * stride + size_t(c) * size_t(r.coefficientCount)];
  return sum / double(r.vertices);
}

}  // namespace

TEST(Bounce, CavityGreyMatchesTheClosedForm) {
  const prt::Scene scene = cavityScene(diffuse(0.8f, 0.8f, 0.8f));
  for (int bounces : {0, 1, 3}) {
    const prt::BakeResult r = bakeScene(scene, bounceSettings(bounces));
    ASSERT_EQ(r.channels, 1);
    EXPECT_EQ(r.unbakeableVertices, 0u);
    const double want = cavityT0(0.8, bounces);
    EXPECT_NEAR(meanT0(r, 0), want, 0.02 * want) << bounces << " bounces";
  }
}

TEST(Bounce, CavityUnderAMirroringNodeIsTheSame) {
  // det W < 0: the mesh's counter-clockwise side is still its front (its inside), seen from the world.
  prt::Scene scene = cavityScene(diffuse(0.8f, 0.8f, 0.8f), 16, 32);
  scene.instances[0].world = prt::Mat4::scale(-1, 1, 1);
  const prt::BakeResult r = bakeScene(scene, bounceSettings(2, 512));
  EXPECT_NEAR(meanT0(r, 0), cavityT0(0.8, 2), 0.02 * cavityT0(0.8, 2));
}

TEST(Bounce, CavityColouredGivesThreeChannels) {
  const float rho[3] = {0.9f, 0.5f, 0.2f};
  const prt::Scene scene = cavityScene(diffuse(rho[0], rho[1], rho[2]));
  for (int bounces : {1, 3}) {
    const prt::BakeResult r = bakeScene(scene, bounceSettings(bounces));
    ASSERT_EQ(r.channels, 3);
    ASSERT_EQ(r.coefficients.size(), r.vertices * 3 * 9);
    for (int c = 0; c < 3; ++c) {
      const double want = cavityT0(rho[c], bounces);
      EXPECT_NEAR(meanT0(r, c), want, 0.02 * want) << bounces << " bounces, channel " << c;
    }
  }
}

TEST(Bounce, CavityTexturedAlbedoIsLookedUpAtTheHits) {
  // Two texels across u (longitude), repeated: the bilinear lookup is a triangle wave between them whose
  // mean over a period is their mean, so the wall's area-mean albedo is (A + B) / 2 per channel.
  prt::Material m = diffuse(1, 1, 1);
  prt::Scene scene = cavityScene(m);
  prt::TextureImage img;
  img.name = "stripes";
  img.width = 2;
  img.height = 1;
  img.rgba = {0.9f, 0.3f, 0.1f, 1.0f, 0.5f, 0.7f, 0.3f, 1.0f};
  img.linear = true;
  scene.images.push_back(img);
  scene.materials[0].baseColorTexture.image = 0;
  scene.materials[0].baseColorTexture.transform = {8, 0, 0, 0, 1, 0};  // 8 periods around
  const double mean[3] = {0.7, 0.5, 0.2};
  const prt::BakeResult r = bakeScene(scene, bounceSettings(3));
  ASSERT_EQ(r.channels, 3);
  for (int c = 0; c < 3; ++c) {
    const double want = cavityT0(mean[c], 3);
    EXPECT_NEAR(meanT0(r, c), want, 0.02 * want) << "channel " << c;
  }
}

TEST(Bounce, EnergyConvergesToTheLimitWithAlbedoOne) {
  // rho = 1: t_0 -> (sqrt(pi)/2) (1 - F) / (1 - F) = sqrt(pi)/2, the sum of the series at 16 bounces is
  // within 0.75^17 / 1 = 0.75% of it.
  const prt::Scene scene = cavityScene(diffuse(1, 1, 1), 12, 24);
  const prt::BakeResult r = bakeScene(scene, bounceSettings(16, 256));
  EXPECT_NEAR(meanT0(r, 0), cavityT0(1.0, 16), 0.02 * cavityT0(1.0, 16));
  EXPECT_NEAR(meanT0(r, 0), kT0, 0.02 * kT0);
  EXPECT_LT(cavityT0(1.0, 16), kT0);
}

TEST(Bounce, MetallicAndMaterialLessSurfacesReflectNothingUnlessAsked) {
  prt::Material metal = diffuse(0.8f, 0.8f, 0.8f);
  metal.metallicFactor = 1.0f;
  const prt::Scene scene = cavityScene(metal);
  const prt::BakeResult direct = bakeScene(scene, bounceSettings(0));
  const prt::BakeResult r = bakeScene(scene, bounceSettings(2));
  for (size_t i = 0; i < r.coefficients.size(); ++i) ASSERT_NEAR(r.coefficients[i], direct.coefficients[i], 1e-6);
  EXPECT_EQ(prt::albedoWarnings(scene, {}).size(), 1u);
  // base-color ignores metallic; constant gives its grey.
  prt::BakeSettings s = bounceSettings(1);
  s.albedo.source = prt::AlbedoSource::BaseColor;
  EXPECT_NEAR(meanT0(bakeScene(scene, s), 0), cavityT0(0.8, 1), 0.02 * cavityT0(0.8, 1));
  s.albedo = {prt::AlbedoSource::Constant, 0.5};
  EXPECT_NEAR(meanT0(bakeScene(scene, s), 0), cavityT0(0.5, 1), 0.02 * cavityT0(0.5, 1));
}

TEST(Bounce, ConvexObjectAloneIsUnchanged) {
  prt::Scene scene;
  // A box seen from outside: flat faces, so no ray of a vertex meets the object (a coarse sphere's smooth
  // normals would let rays below a neighbouring face's plane meet it, and gather its light).
  prt::GltfPrimitiveData d = prt::box({-1, -1, -1}, {1, 1, 1}, 3, false);
  d.material = 0;
  addInstance(scene, d);
  scene.materials.push_back(diffuse(0.9f, 0.2f, 0.2f));
  const prt::BakeResult direct = bakeScene(scene, bounceSettings(0, 256));
  const prt::BakeResult r = bakeScene(scene, bounceSettings(3, 256));
  ASSERT_EQ(r.channels, 3);
  for (size_t v = 0; v < r.vertices; ++v)
    for (int c = 0; c < 3; ++c)
      for (int i = 0; i < 9; ++i)
        ASSERT_NEAR(r.coefficients[(v * 3 + size_t(c)) * 9 + size_t(i)], direct.coefficients[v * 9 + size_t(i)], 1e-6);
}

TEST(Bounce, ClosedBoxStaysExactlyZero) {
  prt::Scene scene;
  // 2 x 2 quads a face: the faces' edge vertices are bitwise equal (at thirds they differ by an ulp
  // between faces, and a ray along the crack escapes).
  prt::GltfPrimitiveData d = prt::box({-1, -1, -1}, {1, 1, 1}, 2, true);
  appendPrimitive(d, prt::uvSphere({0.2, 0, 0}, 0.5, 8, 16));
  d.material = 0;
  addInstance(scene, d);
  scene.materials.push_back(diffuse(0.9f, 0.9f, 0.9f));
  const prt::BakeResult r = bakeScene(scene, bounceSettings(3, 256));
  for (float x : r.coefficients) ASSERT_EQ(x, 0.0f);
}

TEST(Bounce, SameResultForAnyThreadCountAndMeshFrameIsTheRotatedWorldFrame) {
  prt::Scene scene = cavityScene(diffuse(0.9f, 0.5f, 0.2f), 8, 16);
  scene.instances[0].world = prt::Mat4::rotation(0.2, 0.3, 0.1, 0.927) * prt::Mat4::scale(2, 2, 2);
  prt::BakeSettings s = bounceSettings(2, 256);
  s.threads = 1;
  const prt::BakeResult one = bakeScene(scene, s);
  s.threads = 2;
  const prt::BakeResult two = bakeScene(scene, s);
  ASSERT_EQ(one.coefficients, two.coefficients);
  // t_0 does not depend on the frame; the others are rotated (the world bake rotated back by Q^T is the
  // mesh bake, up to rounding).
  s.frame = prt::Frame::World;
  const prt::BakeResult world = bakeScene(scene, s);
  const prt::FrameTransforms ft = prt::frameTransforms(scene.instances[0].world);
  double qt[3][3];
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) qt[a][b] = ft.rotation[b][a];
  for (size_t v = 0; v < one.vertices; ++v)
    for (int c = 0; c < 3; ++c) {
      double in[9], out[9];
      for (int i = 0; i < 9; ++i) in[i] = world.coefficients[(v * 3 + size_t(c)) * 9 + size_t(i)];
      prt::shRotate(3, qt, in, out);
      for (int i = 0; i < 9; ++i) ASSERT_NEAR(out[i], one.coefficients[(v * 3 + size_t(c)) * 9 + size_t(i)], 1e-5);
    }
}

namespace {
// A 1 x 1 plane at y = 0 facing up under a large MASK sheet at y = 0.02 whose texture is a 2 x 2 checker of
// alpha 0 and 1, repeated 200 times across it.
prt::GltfDocument cutoutDocument(const std::string& png, bool mask) {
  prt::GltfDocument doc;
  prt::GltfPrimitiveData ground = prt::grid({-0.5, 0, 0.5}, {1, 0, 0}, {0, 0, -1}, 4, 4);
  prt::GltfPrimitiveData sheet = prt::grid({-50, 0.02, 50}, {100, 0, 0}, {0, 0, -100}, 1, 1);
  for (const prt::Vec3f& p : sheet.positions) sheet.texcoords.push_back({(p[0] + 50.0f) * 2.0f, (p[2] + 50.0f) * 2.0f});
  sheet.material = 0;
  doc.meshes = {{ground}, {sheet}};
  doc.nodes = {{"ground", 0, {}, {}, {}, {}, {}}, {"sheet", 1, {}, {}, {}, {}, {}}};
  doc.scenes = {{0, 1}};
  prt::GltfMaterialData m;
  m.name = "fence";
  m.baseColorTexture = 0;
  m.metallicFactor = 0.0;
  m.doubleSided = true;
  if (mask) m.alphaMode = "MASK";
  doc.materials = {m};
  doc.images = {{png, "image/png", 10497, 10497}};
  return doc;
}
}  // namespace

TEST(Bounce, CutOutSheetLetsTheSkyThroughItsTransparentHalf) {
  TempDir dir;
  const std::string png = pngBytes(2, 2, {1, 1, 1, 0, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 0}, dir);
  for (bool mask : {true, false}) {
    const std::string in = dir.file(mask ? "mask.glb" : "opaque.glb");
    std::string error;
    ASSERT_TRUE(prt::writeGltfFile(cutoutDocument(png, mask), in, &error)) << error;
    prt::BakeSettings s;
    s.samples = 1024;
    s.projection = prt::Projection::Standard;
    const prt::PipelineResult r = bakeFile(in, dir.file("out.json"), s);
    ASSERT_TRUE(r.ok) << r.error;
    // The ground's vertices (instance 0): t_0 / t_0(unoccluded) is the cosine-weighted visible fraction,
    // the checker's transparent half for the MASK sheet (bilinear alpha >= 0.5 on exactly half of it, by
    // symmetry), nothing for an opaque one.
    const prt::InstanceRange& g = r.bake.instances[0];
    double sum = 0.0;
    for (size_t v = 0; v < g.vertexCount; ++v) sum += r.bake.coefficients[(g.firstVertex + v) * 9] / kT0;
    const double fraction = sum / double(g.vertexCount);
    if (mask)
      EXPECT_NEAR(fraction, 0.5, 0.02);
    else
      EXPECT_LT(fraction, 0.01);
  }
  // BLEND is opaque (albedo.h): the sheet blocks the sky like an OPAQUE one.
  prt::GltfDocument blend = cutoutDocument(png, false);
  blend.materials[0].alphaMode = "BLEND";
  const std::string in = dir.file("blend.glb");
  std::string error;
  ASSERT_TRUE(prt::writeGltfFile(blend, in, &error)) << error;
  prt::BakeSettings s;
  s.projection = prt::Projection::Standard;
  const prt::PipelineResult r = bakeFile(in, dir.file("blend.json"), s);
  ASSERT_TRUE(r.ok) << r.error;
  for (size_t v = 0; v < r.bake.instances[0].vertexCount; ++v) EXPECT_LT(r.bake.coefficients[v * 9] / kT0, 0.01);
}

TEST(Bounce, TexturedCavityThroughTheLoaderDecodesSrgb) {
  // The cavity as a .glb with a PNG base colour texture of two sRGB texels across u: the albedo is their
  // linear values (IEC 61966-2-1, written out here), mean over the period.
  TempDir dir;
  const double a[3] = {200 / 255.0, 120 / 255.0, 60 / 255.0}, b[3] = {120 / 255.0, 200 / 255.0, 90 / 255.0};
  auto linear = [](double e) { return e <= 0.04045 ? e / 12.92 : std::pow((e + 0.055) / 1.055, 2.4); };
  const std::string png = pngBytes(2, 1, {float(a[0]), float(a[1]), float(a[2]), 1, float(b[0]), float(b[1]), float(b[2]), 1}, dir);
  prt::GltfDocument doc;
  prt::GltfPrimitiveData d = prt::sphericalCavity({0, 0, 0}, 1.0, kCap, 24, 48);
  for (prt::Vec2f& uv : d.texcoords) uv[0] *= 8.0f;
  d.material = 0;
  doc.meshes = {{d}};
  doc.nodes = {{"cavity", 0, {}, {}, {}, {}, {}}};
  doc.scenes = {{0}};
  prt::GltfMaterialData m;
  m.baseColorTexture = 0;
  m.metallicFactor = 0.0;
  doc.materials = {m};
  doc.images = {{png, "image/png", 10497, 10497}};
  const std::string in = dir.file("cavity.glb"), out = dir.file("cavity.json");
  std::string error;
  ASSERT_TRUE(prt::writeGltfFile(doc, in, &error)) << error;
  const RunResult run1 = run({kExe, "bake", in, "-o", out, "--bounces", "3", "--bands", "2", "-q"});
  ASSERT_EQ(run1.status, 0) << run1.output;
  prt::StoredBake f;
  ASSERT_TRUE(prt::readBake(out, &f, &error)) << error;
  EXPECT_EQ(f.result.channels, 3);
  EXPECT_EQ(f.settings.bounces, 3);
  EXPECT_EQ(std::string(prt::transferQuantity(f.settings)), "interreflected-diffuse-transfer");
  EXPECT_EQ(f.settings.projection, prt::Projection::Standard);  // the default with --bounces
  EXPECT_EQ(f.settings.albedo.source, prt::AlbedoSource::Material);
  for (int c = 0; c < 3; ++c) {
    double sum = 0.0;
    for (size_t v = 0; v < f.result.vertices; ++v) sum += f.result.coefficients[(v * 3 + size_t(c)) * 4];
    const double rho = (linear(a[c]) + linear(b[c])) / 2.0, want = cavityT0(rho, 3);
    EXPECT_NEAR(sum / double(f.result.vertices), want, 0.02 * want) << "channel " << c;
  }
  // The manifest says what it holds.
  const nlohmann::json j = nlohmann::json::parse(readAll(out));
  EXPECT_EQ(j["bounces"], 3);
  EXPECT_EQ(j["albedo"]["source"], "material");
  EXPECT_EQ(j["channels"], 3);
}

TEST(Bounce, BadInputIsRefusedAndNothingIsWritten) {
  TempDir dir;
  // A texture that is not an image, on a MASK material (decoded for its cut-out) and for bounces.
  for (const std::vector<std::string>& extra : std::vector<std::vector<std::string>>{{}, {"--bounces", "1"}}) {
    const std::string in = dir.file("bad.glb"), out = dir.file("bad.json");
    std::string error;
    ASSERT_TRUE(prt::writeGltfFile(cutoutDocument("this is not a PNG", true), in, &error)) << error;
    const RunResult r = run(concat(concat({kExe, "bake", in, "-o", out}, extra), {"-q"}));
    EXPECT_EQ(r.status, 1) << r.output;
    EXPECT_NE(r.output.find("images[0]"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("not a PNG or JPEG"), std::string::npos) << r.output;
    EXPECT_FALSE(std::filesystem::exists(out));
  }
  // Out-of-range and contradictory options: the command line (exit 2), nothing written.
  const std::string in = dir.file("ok.glb"), out = dir.file("ok.json");
  std::string error;
  prt::GltfDocument doc;
  doc.meshes = {{prt::uvSphere({0, 0, 0}, 1, 4, 8)}};
  doc.nodes = {{"s", 0, {}, {}, {}, {}, {}}};
  doc.scenes = {{0}};
  ASSERT_TRUE(prt::writeGltfFile(doc, in, &error)) << error;
  // Each refused for what its message names (after "prtbake: error: ").
  for (const auto& [opts, named] : std::vector<std::pair<std::vector<std::string>, std::string>>{
           {{"--bounces", "17"}, "--bounces: "},
           {{"--bounces", "-1"}, "--bounces: "},
           {{"--bounces", "2", "--projection", "optimal"}, "--bounces needs --projection standard"},
           {{"--albedo-source", "constant"}, "--albedo-source applies to --bounces only"},
           {{"--bounces", "1", "--albedo-constant", "0.3"}, "--albedo-constant applies to --bounces with --albedo-source constant only"},
           {{"--bounces", "1", "--albedo-source", "constant", "--albedo-constant", "1.5"}, "--albedo-constant: "}}) {
    const RunResult r = run(concat(concat({kExe, "bake", in, "-o", out}, opts), {"-q"}));
    EXPECT_EQ(r.status, 2) << commandLine(opts) << ": " << r.output;
    EXPECT_NE(r.output.find("prtbake: error: " + named), std::string::npos) << commandLine(opts) << ": " << r.output;
    EXPECT_FALSE(std::filesystem::exists(out)) << commandLine(opts);
  }
}

TEST(Bounce, ShardsMergeToTheWholeBakeAndInfoAndCompareSayWhatItIs) {
  // Every pass but the last covers the whole scene in each shard, so the merged buffer is the whole bake's,
  // byte for byte.
  TempDir dir;
  const std::string in = std::string(PRTBAKE_ASSETS) + "/cornell_box.glb";
  const std::vector<std::string> opts = {"--bounces", "2", "--samples", "64", "-q"};
  auto r = run(concat({kExe, "bake", in, "-o", dir.file("whole.json")}, opts));
  ASSERT_EQ(r.status, 0) << r.output;
  std::vector<std::string> merge = {kExe, "merge", dir.file("merged.json")};
  for (int i = 0; i < 3; ++i) {
    const std::string s = dir.file("s" + std::to_string(i) + ".json");
    r = run(concat(concat({kExe, "bake", in, "-o", s}, opts), {"--shard", std::to_string(i) + "/3"}));
    ASSERT_EQ(r.status, 0) << r.output;
    merge.push_back(s);
  }
  r = run(merge);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(readAll(dir.file("merged.bin")), readAll(dir.file("whole.bin")));
  r = run({kExe, "compare", dir.file("whole.json"), dir.file("merged.json"), "--max-abs", "0"});
  EXPECT_EQ(r.status, 0) << r.output;
  r = run({kExe, "info", dir.file("merged.json")});
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("3 channel(s)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("interreflected-diffuse-transfer"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("bounces 2, bounceSamples 64, albedo.source material"), std::string::npos)
      << r.output;  // 256, or --samples if fewer
  // A shadowed bake is another quantity: not comparable.
  r = run({kExe, "bake", in, "-o", dir.file("direct.json"), "--samples", "64", "--projection", "standard", "-q"});
  ASSERT_EQ(r.status, 0) << r.output;
  r = run({kExe, "compare", dir.file("whole.json"), dir.file("direct.json")});
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("quantity"), std::string::npos) << r.output;
}

TEST(Texture, BilinearLookupAndWrapModes) {
  // 2 x 2 texels, R = 0, 1 / 2, 3 (row 0 on top), texel centres at 1/4 and 3/4.
  prt::TextureImage img;
  img.width = img.height = 2;
  img.rgba = {0, 0, 0, 1, 1, 0, 0, 1, 2, 0, 0, 1, 3, 0, 0, 1};
  float out[4];
  auto r = [&](prt::Wrap w, float u, float v) {
    prt::sampleTexture(img, w, w, u, v, out);
    return out[0];
  };
  for (prt::Wrap w : {prt::Wrap::Repeat, prt::Wrap::ClampToEdge, prt::Wrap::MirroredRepeat}) {
    EXPECT_FLOAT_EQ(r(w, 0.25f, 0.25f), 0.0f);
    EXPECT_FLOAT_EQ(r(w, 0.75f, 0.25f), 1.0f);
    EXPECT_FLOAT_EQ(r(w, 0.25f, 0.75f), 2.0f);
    EXPECT_FLOAT_EQ(r(w, 0.5f, 0.5f), 1.5f);  // the mean of the four
    EXPECT_FLOAT_EQ(out[3], 1.0f);
  }
  EXPECT_FLOAT_EQ(r(prt::Wrap::Repeat, 0.0f, 0.25f), 0.5f);  // between texel 1 (wrapped) and texel 0
  EXPECT_FLOAT_EQ(r(prt::Wrap::Repeat, 1.25f, 2.25f), 0.0f);
  EXPECT_FLOAT_EQ(r(prt::Wrap::ClampToEdge, 0.0f, 0.25f), 0.0f);
  EXPECT_FLOAT_EQ(r(prt::Wrap::ClampToEdge, -3.0f, 5.0f), 2.0f);
  EXPECT_FLOAT_EQ(r(prt::Wrap::MirroredRepeat, 0.0f, 0.25f), 0.0f);   // the mirror repeats the edge texel
  EXPECT_FLOAT_EQ(r(prt::Wrap::MirroredRepeat, 1.25f, 0.25f), 1.0f);  // 1.25 mirrors to 0.75
  EXPECT_FLOAT_EQ(r(prt::Wrap::MirroredRepeat, -0.25f, 0.25f), 0.0f);
  EXPECT_NEAR(prt::srgbToLinear(0.5), 0.21404, 1e-5);
  EXPECT_EQ(prt::srgbToLinear(0.0), 0.0);
  EXPECT_DOUBLE_EQ(prt::srgbToLinear(1.0), 1.0);
}

TEST(Texture, LoaderReadsTransformsColoursAndMetallicAsARendererWould) {
  // One triangle with TEXCOORD_0 and COLOR_0; base colour texture under KHR_texture_transform (offset,
  // rotation, scale, texCoord), a metallic-roughness texture; the albedo at a vertex is
  // factor x texture(transformed uv) x COLOR_0 x (1 - metallicFactor x metallic texture's blue).
  TempDir dir;
  const std::string base = pngBytes(2, 1, {1, 1, 1, 1, 0.5f, 0.5f, 0.5f, 1}, dir);
  const std::string mr = pngBytes(1, 1, {0, 0, 0.5f, 1}, dir);  // blue 128/255
  prt::GltfDocument doc;
  prt::GltfPrimitiveData d;
  d.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  d.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
  d.indices = {0, 1, 2};
  d.texcoords = {{0.25f, 0.5f}, {0.75f, 0.5f}, {0.25f, 0.5f}};
  d.colors = {{1, 0.5f, 0.25f, 1}, {1, 1, 1, 1}, {1, 1, 1, 1}};
  d.material = 0;
  doc.meshes = {{d}};
  doc.nodes = {{"t", 0, {}, {}, {}, {}, {}}};
  doc.scenes = {{0}};
  prt::GltfMaterialData m;
  m.baseColorFactor = {0.8, 0.8, 0.8, 1};
  m.metallicFactor = 0.5;
  m.baseColorTexture = 0;
  m.metallicRoughnessTexture = 1;
  doc.materials = {m};
  doc.images = {{base, "image/png", 33071, 33071}, {mr, "image/png", 10497, 10497}};
  nlohmann::json j = nlohmann::json::parse(prt::gltfText(doc));
  // u' = 2 cos(r) u - sin(r) v + 0.5, v' = 2 sin(r) u + cos(r) v at r = pi/2: u' = -v + 0.5, v' = 2u.
  j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"]["KHR_texture_transform"] = {
      {"offset", {0.5, 0.0}}, {"rotation", kPi / 2}, {"scale", {2.0, 1.0}}, {"texCoord", 0}};
  j["extensionsUsed"] = {"KHR_texture_transform"};
  const std::string in = dir.file("t.gltf");
  writeAll(in, j.dump());
  prt::Scene scene;
  prt::LoadOptions lo;
  lo.surfaces = prt::Surfaces::All;
  std::string error;
  ASSERT_TRUE(prt::loadGltf(in, lo, &scene, &error)) << error;
  ASSERT_EQ(scene.materials.size(), 1u);
  const prt::Material& mat = scene.materials[0];
  const std::array<float, 6> want = {0.0f, -1.0f, 0.5f, 2.0f, 0.0f, 0.0f};
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(mat.baseColorTexture.transform[size_t(i)], want[size_t(i)], 1e-6) << i;
  EXPECT_EQ(mat.baseColorTexture.wrapS, prt::Wrap::ClampToEdge);
  ASSERT_TRUE(mat.metallicRoughnessTexture.used());
  const prt::Primitive& prim = scene.primitives[0];
  ASSERT_EQ(prim.colors.size(), 3u);
  ASSERT_EQ(prim.texcoords[0].size(), 3u);
  // Vertex 0: uv (0.25, 0.5) -> (0, 0.5): clamped, the left texel, white (sRGB 1 = linear 1).
  float rgb[3];
  const prt::AlbedoSettings material;
  prt::albedoAt(scene, material, prim, prt::surfacePoint(prim, 0, 0, 0), rgb);
  const double metallic = 0.5 * (128 / 255.0);
  const double colour[3] = {1, 0.5, 0.25};
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(rgb[c], 0.8 * 1.0 * colour[c] * (1 - metallic), 1e-3) << c;
  // Vertex 1: uv (0.75, 0.5) -> (0, 1.5): clamped to the left texel too; base-color ignores metallic.
  prt::albedoAt(scene, {prt::AlbedoSource::BaseColor, 0.5}, prim, prt::surfacePoint(prim, 0, 1, 0), rgb);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(rgb[c], 0.8, 1e-3) << c;
  // Without the transform the right texel (sRGB 128) would be read at vertex 1: linear, not 0.5.
  j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"].erase("extensions");
  writeAll(in, j.dump());
  ASSERT_TRUE(prt::loadGltf(in, lo, &scene, &error)) << error;
  prt::albedoAt(scene, {prt::AlbedoSource::BaseColor, 0.5}, scene.primitives[0], prt::surfacePoint(scene.primitives[0], 0, 1, 0), rgb);
  EXPECT_NEAR(rgb[0], 0.8 * prt::srgbToLinear(128 / 255.0), 1e-3);
  // Warnings: fully metallic materials and material-less primitives are named for the bounces.
  scene.materials[0].metallicFactor = 1.0f;
  scene.materials[0].metallicRoughnessTextureIndex = -1;
  const std::vector<std::string> w = prt::albedoWarnings(scene, material);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("materials[0]"), std::string::npos) << w[0];
  EXPECT_TRUE(prt::albedoWarnings(scene, {prt::AlbedoSource::BaseColor, 0.5}).empty());
}

TEST(Texture, RenderShowsTheBaseColourTexture) {
  // An up-facing quad with a 2 x 1 texture, red | green, seen from above under a grey sky: `prtbake render`
  // takes the albedo from the texture at each hit (sRGB 255 = linear 1), so the left half is red, the right
  // green; with --albedo the texture is not used.
  TempDir dir;
  prt::GltfDocument doc;
  prt::GltfPrimitiveData quad = prt::grid({-1, 0, 1}, {2, 0, 0}, {0, 0, -2}, 2, 2);
  for (const prt::Vec3f& p : quad.positions) quad.texcoords.push_back({(p[0] + 1.0f) / 2.0f, (1.0f - p[2]) / 2.0f});
  quad.material = 0;
  doc.meshes = {{quad}};
  doc.nodes = {{"quad", 0, {}, {}, {}, {}, {}}};
  doc.scenes = {{0}};
  prt::GltfMaterialData m;
  m.baseColorTexture = 0;
  doc.materials = {m};
  doc.images = {{pngBytes(2, 1, {1, 0, 0, 1, 0, 1, 0, 1}, dir), "image/png", 33071, 33071}};
  const std::string in = dir.file("quad.glb");
  std::string error;
  ASSERT_TRUE(prt::writeGltfFile(doc, in, &error)) << error;
  const std::string bake = dir.file("quad.json"), sky = dir.file("sky.exr"), light = dir.file("light.json");
  ASSERT_EQ(run({kExe, "bake", in, "-o", bake, "--samples", "64", "-q"}).status, 0);
  ASSERT_EQ(run({kExe, "sky", "-o", sky, "--sun-radiance", "0"}).status, 0);
  ASSERT_EQ(run({kExe, "light", sky, "-o", light}).status, 0);
  for (const std::vector<std::string>& albedo : std::vector<std::vector<std::string>>{{}, {"--albedo", "0.5"}}) {
    const std::string out = dir.file("quad.exr");
    const RunResult r =
        run(concat({kExe, "render",    bake, "--scene", in,      "--light", light, "--width", "64",    "--height", "32", "--supersampling",
                    "1",  "--look-at", "0",  "3",       "0.001", "0",       "0",   "0",       "--fov", "30",       "-o", out},
                   albedo));
    ASSERT_EQ(r.status, 0) << r.output;
    prt::Image img;
    ASSERT_TRUE(prt::readImage(out, &img, &error)) << error;
    const float* left = img.at(20, 16);
    const float* right = img.at(44, 16);
    if (!albedo.empty()) {
      EXPECT_NEAR(left[0] / left[1], right[0] / right[1], 1e-3);  // no texture: the same colour both sides
    } else {
      EXPECT_GT(left[0], 10 * left[1]) << "red half";
      EXPECT_GT(right[1], 10 * right[0]) << "green half";
    }
  }
}

TEST(Bounce, BounceSamplesTraceAPrefixOfTheRays) {
  // --bounce-samples B: each bounce pass gathers over the first B of a vertex's directions. Its default, 256,
  // keeps the cavity's closed form within 1% (the mean over the wall) and, since every vertex of the wall has
  // the same transfer, each vertex's error small; B = samples is the full set.
  const prt::Scene scene = cavityScene(diffuse(0.8f, 0.8f, 0.8f));
  const double want = cavityT0(0.8, 3);
  auto rms = [&](const prt::BakeResult& r) {  // of t_0 against the closed form, relative
    double e = 0;
    for (size_t v = 0; v < r.vertices; ++v) e += std::pow(r.coefficients[v * size_t(r.coefficientCount)] / want - 1.0, 2);
    return std::sqrt(e / double(r.vertices));
  };
  prt::BakeSettings s = bounceSettings(3);
  ASSERT_EQ(prt::resolved(s).bounceSamples, 256);
  const prt::BakeResult fewer = bakeScene(scene, s);
  EXPECT_NEAR(meanT0(fewer, 0), cavityT0(0.8, 3), 0.01 * cavityT0(0.8, 3));
  EXPECT_EQ(fewer.rays, uint64_t(fewer.vertices) * (1024 + 3 * 256));
  s.bounceSamples = 1024;
  const prt::BakeResult all = bakeScene(scene, s);
  EXPECT_EQ(all.rays, uint64_t(all.vertices) * 1024 * 4);
  EXPECT_NE(all.coefficients, fewer.coefficients);
  EXPECT_NEAR(meanT0(all, 0), cavityT0(0.8, 3), 0.01 * cavityT0(0.8, 3));
  std::printf("cavity, 3 bounces: per-vertex RMS error of t_0, bounce samples 256: %.4f, 1024: %.4f\n", rms(fewer), rms(all));
  EXPECT_LT(rms(fewer), 0.01);  // measured 0.0054 (1024: 0.0032)
  // Fewer samples than the default: all of them.
  s.bounceSamples = 0;
  s.samples = 128;
  EXPECT_EQ(prt::resolved(s).bounceSamples, 128);
  s.bounceSamples = 129;
  EXPECT_NE(prt::settingsProblem(s).find("--bounce-samples 129 is more than --samples 128"), std::string::npos) << prt::settingsProblem(s);
}

TEST(Bounce, ManifestsBeforeBounceSamplesReadAsAllSamples) {
  // A bake recorded before --bounce-samples traced every sample in every pass: without the field, the reader takes
  // samples (and stats.rays checks out); more than samples is refused.
  TempDir dir;
  const std::string in = std::string(PRTBAKE_ASSETS) + "/cornell_box.glb";
  auto r = run({kExe, "bake", in, "-o", dir.file("b.json"), "--bounces", "1", "--samples", "32", "--bounce-samples", "32", "-q"});
  ASSERT_EQ(r.status, 0) << r.output;
  nlohmann::json j = nlohmann::json::parse(readAll(dir.file("b.json")));
  ASSERT_EQ(j["bounceSamples"], 32);
  j.erase("bounceSamples");
  writeAll(dir.file("old.json"), j.dump(2));
  std::filesystem::copy_file(dir.file("b.bin"), dir.file("old.bin"));
  r = run({kExe, "compare", dir.file("b.json"), dir.file("old.json"), "--max-abs", "0"});
  EXPECT_EQ(r.status, 0) << r.output;
  j["bounceSamples"] = 33;
  writeAll(dir.file("old.json"), j.dump(2));
  r = run({kExe, "info", dir.file("old.json")});
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("bounceSamples is more than samples"), std::string::npos) << r.output;
}

TEST(Bounce, LeastSquaresFitWithBouncesMatchesTheClosedForm) {
  // --fit least-squares with bounces: each surface point gathers the vertex passes' sum (vertex_fit.h), as a
  // lightmap texel does; the cavity's transfer is the same everywhere, so the fit holds the closed form: within
  // 0.5% (the mean over the wall) for 1 and 3 bounces, grey and RGB. Through the files: the rays add up.
  for (bool rgb : {false, true})
    for (int bounces : {1, 3}) {
      const prt::Scene scene = cavityScene(rgb ? diffuse(0.8f, 0.5f, 0.2f) : diffuse(0.8f, 0.8f, 0.8f));
      prt::BakeSettings s = bounceSettings(bounces, 256);
      s.fit = prt::Fit::LeastSquares;
      const prt::BakeResult r = bakeScene(scene, s);
      ASSERT_EQ(r.channels, rgb ? 3 : 1);
      EXPECT_EQ(r.rays, uint64_t(r.vertices) * (4 * 256 + 256 + uint64_t(bounces) * 256));
      const double rho[3] = {0.8, rgb ? 0.5 : 0.8, rgb ? 0.2 : 0.8};
      for (int c = 0; c < r.channels; ++c) {
        const double want = cavityT0(rho[c], bounces);
        EXPECT_NEAR(meanT0(r, c), want, 0.005 * want) << bounces << " bounces, channel " << c;
      }
    }
  TempDir dir;
  const std::string in = std::string(PRTBAKE_ASSETS) + "/cornell_box.glb";
  auto r = run({kExe, "bake", in, "-o", dir.file("f.json"), "--fit", "least-squares", "--bounces", "2", "--samples", "32", "-q"});
  ASSERT_EQ(r.status, 0) << r.output;
  r = run({kExe, "info", dir.file("f.json")});
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("3 channel(s)"), std::string::npos) << r.output;
}

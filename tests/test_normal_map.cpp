// Normal maps (normal_map.h; lightmap.h, point_tracer.h): generated tangents against the UV gradients of planes,
// mirrored charts and a cylinder; every texel of an unoccluded normal-mapped plane has the clamped-cosine lobe
// about its mapped normal, for both projections and with mirrored UVs; TANGENT from a file used as given; vertex
// bakes and --ignore-normal-maps as without the map.
#include "test_util.h"

#include "prt/bake/engine_transfer.h"
#include "prt/bake/lightmap.h"
#include "prt/math/hemisphere.h"
#include "prt/scene/normal_map.h"
#include "prt/testing/procedural.h"

using namespace testutil;
using prt::Vec2f;
using prt::Vec3d;

namespace {

constexpr int kSize = 8;  // texels of the lightmap and of the normal texture

// A tangent-space normal field with tilts up to about 40 degrees, different at every texel: RGB = (n + 1) / 2.
prt::TextureImage tiltField() {
  prt::TextureImage img;
  img.name = "tilts";
  img.width = img.height = kSize;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      double n[3] = {0.8 * (x - 3.5) / 3.5, 0.5 * std::sin(y + 0.3 * x), 1.0};
      prt::normalizeInPlace(n);
      for (int c = 0; c < 3; ++c) img.rgba.push_back(float((n[c] + 1.0) / 2.0));
      img.rgba.push_back(1.0f);
    }
  return img;
}

// The floor [0, 1]^2 of z = 0 (normal +z) with TEXCOORD_0 = TEXCOORD_1 = (x, y), or (1 - x, y) mirrored, a material
// whose normalTexture is the tilt field at `scale`, and its tangents generated.
prt::Scene normalMappedFloor(bool mirrored, float scale = 1.0f) {
  prt::GltfPrimitiveData p = prt::grid({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 2, 2);
  for (const prt::Vec3f& q : p.positions) p.texcoords.push_back(Vec2f(mirrored ? 1.0f - q[0] : q[0], q[1]));
  p.texcoords1 = p.texcoords;
  p.material = 0;
  prt::Scene scene;
  addInstance(scene, p);
  scene.images.push_back(tiltField());
  prt::Material m;
  m.normalTexture.image = 0;
  m.normalScale = scale;
  scene.materials.push_back(m);
  prt::generateTangents(scene.primitives[0], 0);
  return scene;
}

prt::BakeSettings lightmapBake(prt::Projection projection) {
  prt::BakeSettings s;
  s.projection = projection;
  s.samples = 256;
  s.lightmap.width = s.lightmap.height = kSize;
  s.lightmap.fit = prt::Fit::Point;
  return s;
}

// The mapped normal the normal map gives at a texel's bake point, from the floor's own frame (not the generator's):
// T along dP/du (+x, or -x mirrored), B along dP/dv (+y), N = +z.
Vec3d expectedNormal(const prt::Scene& scene, const prt::TexelPoint& tp, bool mirrored, float scale) {
  const prt::Primitive& prim = scene.primitives[0];
  const auto uv = prt::uvAt(prim, 0, uint32_t(tp.triangle), tp.w);
  float rgba[4];
  prt::sampleTexture(scene.images[0], prt::Wrap::Repeat, prt::Wrap::Repeat, float(uv[0]), float(uv[1]), rgba);
  const double x = (2.0 * rgba[0] - 1.0) * scale, y = (2.0 * rgba[1] - 1.0) * scale, z = 2.0 * rgba[2] - 1.0;
  Vec3d n((mirrored ? -x : x), y, z);
  prt::normalizeInPlace(n);
  return n;
}

// Per band l, the norm of the difference between the sample table's sum (an unoccluded point's transfer in its
// own frame, about +z) and the exact clamped-cosine lobe: a rotation of both about any normal keeps it.
std::vector<double> tableErrorPerBand(int bands, int samples, uint64_t seed) {
  const prt::HemisphereSamples hs(bands, samples, seed);
  const int nc = prt::shCount(bands);
  std::vector<double> sum(size_t(nc), 0.0), err(size_t(bands), 0.0);
  for (int k = 0; k < hs.count; ++k)
    for (int i = 0; i < nc; ++i) sum[size_t(i)] += hs.table[size_t(k) * size_t(nc) + size_t(i)];
  for (int l = 0; l < bands; ++l)
    for (int m = -l; m <= l; ++m) {
      const double exact = m == 0 ? prt::clampedCosineZonal(l) : 0.0;
      err[size_t(l)] += std::pow(sum[size_t(prt::shIndex(l, m))] - exact, 2);
    }
  for (double& e : err) e = std::sqrt(e);
  return err;
}

// The standard coefficients of the clamped-cosine lobe about unit n: sqrt(4 pi / (2l + 1)) z_l Y_lm(n).
std::vector<double> lobeAbout(int bands, const Vec3d& n) {
  std::vector<double> y(size_t(prt::shCount(bands)));
  prt::shEvaluate(bands, n[0], n[1], n[2], y.data());
  for (int l = 0; l < bands; ++l)
    for (int m = -l; m <= l; ++m) y[size_t(prt::shIndex(l, m))] *= std::sqrt(4 * kPi / (2 * l + 1)) * prt::clampedCosineZonal(l);
  return y;
}

// Every texel of the floor's lightmap against the lobe about its expected normal: the texel's normal is that
// normal, and per band the distance to the lobe is the sample table's own (the bake is that table rotated to the
// normal, nothing else). The optimal bake's texels, turned into engine coefficients about their normals, are the
// standard bake's.
void expectLobesAboutTheMappedNormals(bool mirrored, float scale) {
  const prt::Scene scene = normalMappedFloor(mirrored, scale);
  const prt::BakeResult standard = bakeScene(scene, lightmapBake(prt::Projection::Standard));
  const prt::BakeResult optimal = bakeScene(scene, lightmapBake(prt::Projection::Optimal));
  const std::vector<double> tableErr = tableErrorPerBand(3, 256, 0);
  const prt::TexelCoverage cov = prt::coverTexels(scene.primitives[0], 1, kSize, kSize);
  const prt::Lightmap& ls = standard.lightmaps.at(0);
  const prt::Lightmap& lo = optimal.lightmaps.at(0);
  const prt::DenseMatrix gram = prt::hemisphereGram(3);
  double worstTilt = 0.0;
  for (size_t t = 0; t < cov.texels.size(); ++t) {
    ASSERT_GE(cov.texels[t].triangle, 0) << t;
    ASSERT_EQ(ls.state[t], uint8_t(prt::TexelState::Baked)) << t;
    const Vec3d n = expectedNormal(scene, cov.texels[t], mirrored, scale);
    worstTilt = std::max(worstTilt, std::acos(n[2]));
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(ls.normals[3 * t + size_t(a)], n[a], 2e-6) << "texel " << t;
      EXPECT_NEAR(lo.normals[3 * t + size_t(a)], n[a], 2e-6) << "texel " << t;
    }
    const std::vector<double> lobe = lobeAbout(3, n);
    const float* b = &ls.coefficients[9 * t];
    for (int l = 0; l < 3; ++l) {
      double d = 0;
      for (int m = -l; m <= l; ++m) d += std::pow(b[prt::shIndex(l, m)] - lobe[size_t(prt::shIndex(l, m))], 2);
      EXPECT_NEAR(std::sqrt(d), tableErr[size_t(l)], 2e-5) << "texel " << t << ", band " << l;
    }
    const double nn[3] = {lo.normals[3 * t], lo.normals[3 * t + 1], lo.normals[3 * t + 2]};
    double c[9], e[9];
    for (int i = 0; i < 9; ++i) c[i] = lo.coefficients[9 * t + size_t(i)];
    prt::engineFromStoredAt(gram, 3, 3, nn, c, e);
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(e[i], b[i], 1e-4) << "texel " << t << ", coefficient " << i;
  }
  EXPECT_GT(worstTilt, 0.4) << "the field tilts by up to about 40 degrees (25 at scale 0.5)";
}

}  // namespace

// The generated tangents of planes follow dP/du with the handedness of the UV chart, and a cylinder's (whose UV
// seam splits its vertices) its circles.
TEST(NormalMap, GeneratedTangentsFollowTheUvGradient) {
  for (bool mirrored : {false, true}) {
    const prt::Scene scene = normalMappedFloor(mirrored);
    const prt::Primitive& p = scene.primitives[0];
    ASSERT_EQ(p.tangents.size(), p.triangles.size());
    for (const prt::Vec4f& t : p.tangents) {
      EXPECT_NEAR(t[0], mirrored ? -1.0 : 1.0, 1e-6);
      EXPECT_NEAR(t[1], 0.0, 1e-6);
      EXPECT_NEAR(t[2], 0.0, 1e-6);
      EXPECT_EQ(t[3], mirrored ? -1.0f : 1.0f);  // B = w N x T = +y in both
    }
  }
  // A chart mirrored about x = 0.5 (u = |x - 0.5|): the middle column of vertices is shared by both halves, and each
  // side's corners keep their own tangent there.
  prt::GltfPrimitiveData half = prt::grid({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 2, 1);
  for (const prt::Vec3f& q : half.positions) half.texcoords.push_back(Vec2f(std::abs(q[0] - 0.5f), q[1]));
  prt::Primitive hp = toPrimitive(half);
  prt::generateTangents(hp, 0);
  for (size_t c = 0; c < hp.triangles.size(); ++c) {
    const size_t t = c / 3;
    double cx = 0;
    for (int k = 0; k < 3; ++k) cx += hp.positions[hp.triangles[3 * t + size_t(k)]][0] / 3.0;
    const float side = cx < 0.5 ? -1.0f : 1.0f;
    EXPECT_NEAR(hp.tangents[c][0], side, 1e-6) << "corner " << c;
    EXPECT_EQ(hp.tangents[c][3], side) << "corner " << c;
  }
  // A closed cylinder of radius 1 about z, u = the angle / 2 pi, v = z: tangents along the circles, w = +1.
  prt::GltfPrimitiveData cyl;
  const int seg = 24;
  for (int j = 0; j <= 1; ++j)
    for (int i = 0; i <= seg; ++i) {
      const double a = 2 * kPi * i / seg;
      cyl.positions.push_back(prt::Vec3f(float(std::cos(a)), float(std::sin(a)), float(j)));
      cyl.normals.push_back(prt::Vec3f(float(std::cos(a)), float(std::sin(a)), 0.0f));
      cyl.texcoords.push_back(Vec2f(float(i) / seg, float(j)));
    }
  for (uint32_t i = 0; i < uint32_t(seg); ++i) {
    const uint32_t a = i, b = i + 1, c = i + uint32_t(seg) + 2, d = i + uint32_t(seg) + 1;
    for (uint32_t v : {a, b, c, a, c, d}) cyl.indices.push_back(v);
  }
  prt::Primitive cp = toPrimitive(cyl);
  prt::generateTangents(cp, 0);
  for (size_t c = 0; c < cp.triangles.size(); ++c) {
    const prt::Vec3f& q = cp.positions[cp.triangles[c]];
    EXPECT_NEAR(cp.tangents[c][0], -q[1], 1e-5) << "corner " << c;
    EXPECT_NEAR(cp.tangents[c][1], q[0], 1e-5) << "corner " << c;
    EXPECT_NEAR(cp.tangents[c][2], 0.0, 1e-5) << "corner " << c;
    EXPECT_EQ(cp.tangents[c][3], 1.0f);
  }
}

TEST(NormalMap, UnoccludedTexelsHaveTheLobeAboutTheMappedNormal) { expectLobesAboutTheMappedNormals(false, 1.0f); }

TEST(NormalMap, MirroredUvsAndTheScaleTurnTheMappedNormal) {
  expectLobesAboutTheMappedNormals(true, 1.0f);
  expectLobesAboutTheMappedNormals(false, 0.5f);
}

// TANGENT as a file gives it: a tangent turned a quarter about the normal turns the mapped normals with it (the
// texel's normal is the generated-tangent texel's turned by 90 degrees about +z).
TEST(NormalMap, GivenTangentsAreUsed) {
  const prt::Scene generated = normalMappedFloor(false);
  prt::Scene turned = generated;
  for (prt::Vec4f& t : turned.primitives[0].tangents) t = prt::Vec4f(0, 1, 0, 1);  // T = +y, B = N x T = -x
  const prt::BakeResult a = bakeScene(generated, lightmapBake(prt::Projection::Standard));
  const prt::BakeResult b = bakeScene(turned, lightmapBake(prt::Projection::Standard));
  const prt::Lightmap &la = a.lightmaps.at(0), &lb = b.lightmaps.at(0);
  for (size_t t = 0; t < la.state.size(); ++t) {
    const float* na = &la.normals[3 * t];
    const float* nb = &lb.normals[3 * t];
    EXPECT_NEAR(nb[0], -na[1], 2e-6) << t;  // (x, y) -> x' T + y' B = x' (+y) + y' (-x)
    EXPECT_NEAR(nb[1], na[0], 2e-6) << t;
    EXPECT_NEAR(nb[2], na[2], 2e-6) << t;
  }
}

// Vertex bakes never read normal maps, and --ignore-normal-maps bakes the lightmap as if the material had none:
// both bit-identical to the bakes of the same floor without its normalTexture.
TEST(NormalMap, VertexBakesAndIgnoreNormalMapsAreAsWithoutTheMap) {
  const prt::Scene mapped = normalMappedFloor(false);
  prt::Scene plain = mapped;
  plain.materials[0].normalTexture = prt::TextureRef();
  prt::BakeSettings vertices;
  vertices.samples = 256;
  EXPECT_EQ(bakeScene(mapped, vertices).coefficients, bakeScene(plain, vertices).coefficients);
  for (prt::Fit fit : {prt::Fit::Point, prt::Fit::LeastSquares}) {
    prt::BakeSettings s = lightmapBake(prt::Projection::Optimal);
    s.lightmap.fit = fit;
    const prt::BakeResult without = bakeScene(plain, s);
    EXPECT_NE(bakeScene(mapped, s).lightmaps.at(0).coefficients, without.lightmaps.at(0).coefficients);
    s.lightmap.ignoreNormalMaps = true;
    const prt::BakeResult ignored = bakeScene(mapped, s);
    EXPECT_EQ(ignored.lightmaps.at(0).coefficients, without.lightmaps.at(0).coefficients);
    EXPECT_EQ(ignored.lightmaps.at(0).normals, without.lightmaps.at(0).normals);
  }
}

// From a file: the loader reads the normalTexture (linear, not sRGB) and TANGENT, or generates tangents without it,
// only when asked (the lightmap bakes); the bake's manifest records --ignore-normal-maps only when given, and then
// the lightmap is the one of the same file without its normal map.
TEST(NormalMap, FilesWithNormalTexturesAndTangents) {
  TempDir dir;
  const prt::Scene floor = normalMappedFloor(false);
  prt::GltfPrimitiveData p = prt::grid({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 2, 2);
  for (const prt::Vec3f& q : p.positions) p.texcoords.push_back(Vec2f(q[0], q[1]));
  p.texcoords1 = p.texcoords;
  p.material = 0;
  prt::GltfDocument doc;
  doc.meshes = {{p}};
  doc.nodes = {prt::GltfNodeData{}};
  doc.nodes[0].mesh = 0;
  doc.scenes = {{0}};
  prt::GltfMaterialData m;
  m.normalTexture = 0;
  m.normalScale = 0.75;
  doc.materials = {m};
  doc.images = {prt::GltfImageData{}};
  doc.images[0].bytes = pngBytes(kSize, kSize, floor.images[0].rgba, dir);
  std::string err;
  const std::string generated = dir.file("generated.gltf"), given = dir.file("given.gltf"), plain = dir.file("plain.gltf");
  ASSERT_TRUE(prt::writeGltfFile(doc, generated, &err)) << err;
  doc.meshes[0][0].tangents.assign(p.positions.size(), prt::Vec4f(0, 1, 0, -1));
  ASSERT_TRUE(prt::writeGltfFile(doc, given, &err)) << err;
  doc.materials[0].normalTexture = -1;
  doc.meshes[0][0].tangents.clear();
  ASSERT_TRUE(prt::writeGltfFile(doc, plain, &err)) << err;

  prt::LoadOptions lo;
  prt::Scene s;
  ASSERT_TRUE(prt::loadGltf(generated, lo, &s, &err)) << err;
  EXPECT_TRUE(s.primitives[0].tangents.empty());  // not asked
  EXPECT_FALSE(s.materials[0].normalTexture.used());
  lo.normalMaps = true;
  ASSERT_TRUE(prt::loadGltf(generated, lo, &s, &err)) << err;
  ASSERT_TRUE(prt::hasNormalMap(s, s.primitives[0]));
  EXPECT_FLOAT_EQ(s.materials[0].normalScale, 0.75f);
  const prt::TextureImage& img = s.images[size_t(s.materials[0].normalTexture.image)];
  EXPECT_FALSE(img.linear);  // read as stored: 8-bit values / 255
  for (size_t i = 0; i < img.rgba.size(); ++i) EXPECT_NEAR(img.rgba[i], floor.images[0].rgba[i], 0.5 / 255 + 1e-6) << i;
  for (const prt::Vec4f& t : s.primitives[0].tangents) EXPECT_EQ(t, prt::Vec4f(1, 0, 0, 1));
  ASSERT_TRUE(prt::loadGltf(given, lo, &s, &err)) << err;
  for (const prt::Vec4f& t : s.primitives[0].tangents) EXPECT_EQ(t, prt::Vec4f(0, 1, 0, -1));

  prt::BakeSettings bs = lightmapBake(prt::Projection::Auto);
  const prt::PipelineResult withMap = bakeFile(given, dir.file("with.json"), bs);
  ASSERT_TRUE(withMap.ok) << withMap.error;
  EXPECT_EQ(readAll(dir.file("with.json")).find("ignoreNormalMaps"), std::string::npos);
  const prt::PipelineResult without = bakeFile(plain, dir.file("plain.json"), bs);
  ASSERT_TRUE(without.ok) << without.error;
  const RunResult r = run({kExe, "bake", given, "-o", dir.file("ignored.json"), "--samples", "256", "--lightmap", "8", "--lightmap-fit",
                           "point", "--ignore-normal-maps", "--quiet"});
  ASSERT_EQ(r.status, 0) << r.output;
  prt::StoredBake ignored, reference, mapped;
  ASSERT_TRUE(prt::readBake(dir.file("ignored.json"), &ignored, &err)) << err;
  ASSERT_TRUE(prt::readBake(dir.file("plain.json"), &reference, &err)) << err;
  ASSERT_TRUE(prt::readBake(dir.file("with.json"), &mapped, &err)) << err;
  EXPECT_TRUE(ignored.settings.lightmap.ignoreNormalMaps);
  EXPECT_EQ(ignored.result.lightmaps.at(0).coefficients, reference.result.lightmaps.at(0).coefficients);
  EXPECT_NE(mapped.result.lightmaps.at(0).coefficients, reference.result.lightmaps.at(0).coefficients);
}

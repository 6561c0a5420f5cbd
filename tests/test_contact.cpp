// Contacts (bake.h, Contacts): surfaces resting face to face are covered, not lit through each other.
#include "test_util.h"

#include <limits>
#include <memory>

#include "prt/bake/trace.h"
#include "prt/bake/vertex_fit.h"
#include "prt/math/sh.h"
#include "prt/testing/procedural.h"

using namespace testutil;

namespace {

prt::Material grey() {
  prt::Material m;
  m.name = "grey";
  m.baseColorFactor = {0.8f, 0.8f, 0.8f, 1.0f};
  m.metallicFactor = 0.0f;
  return m;
}

// A 4 x 4 floor at y = 0 (8 x 8 quads, facing +y) and a unit box resting on it, centred: two instances, or
// one mesh holding both (merged, as level assets often are).
prt::Scene boxOnFloor(bool merged) {
  prt::Scene s;
  prt::GltfPrimitiveData floor = prt::grid({-2, 0, -2}, {0, 0, 4}, {4, 0, 0}, 8, 8);
  prt::GltfPrimitiveData box = prt::box({-0.5, 0, -0.5}, {0.5, 1, 0.5}, 2, false);
  floor.material = box.material = 0;
  if (merged) {
    prt::appendPrimitive(floor, box);
    addInstance(s, floor);
  } else {
    addInstance(s, floor);
    addInstance(s, box);
  }
  s.materials.push_back(grey());
  return s;
}

// The standard projection: an unoccluded vertex's t_0 is exactly sqrt(pi)/2.
prt::BakeSettings settings(int bounces) {
  prt::BakeSettings s;
  s.bands = 3;
  s.projection = prt::Projection::Standard;
  s.samples = 256;
  s.bounces = bounces;
  return s;
}

// t_0 of channel 0 of every vertex of the scene, with its world position and normal.
struct VertexT0 {
  prt::Vec3f p, n;
  double t0;
};
std::vector<VertexT0> vertexT0(const prt::Scene& scene, const prt::BakeResult& r) {
  std::vector<VertexT0> out;
  const size_t stride = size_t(r.channels) * size_t(r.coefficientCount);
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const prt::Primitive& prim = scene.primitives[size_t(scene.instances[i].primitive)];
    for (size_t v = 0; v < prim.positions.size(); ++v)
      out.push_back({prim.positions[v], prim.normals[v], r.coefficients[(r.instances[i].firstVertex + v) * stride]});
  }
  return out;
}

bool under(const prt::Vec3f& p) { return std::abs(p[0]) < 0.49f && std::abs(p[2]) < 0.49f && p[1] == 0.0f; }

}  // namespace

TEST(Contact, TheFacesABoxRestsOnAreDarkInEveryPass) {
  for (bool merged : {false, true})
    for (int bounces : {0, 1, 3}) {
      const prt::Scene scene = boxOnFloor(merged);
      const prt::BakeResult r = bakeScene(scene, settings(bounces));
      EXPECT_EQ(r.unbakeableVertices, 0u);
      size_t bottom = 0, buried = 0, top = 0;
      for (const VertexT0& v : vertexT0(scene, r)) {
        const std::string what = std::string(merged ? "merged" : "two instances") + ", " + std::to_string(bounces) +
                                 " bounces, vertex at (" + std::to_string(v.p[0]) + ", " + std::to_string(v.p[1]) + ", " +
                                 std::to_string(v.p[2]) + ")";
        if (v.n[1] < -0.5f) {  // the box's bottom face, on the floor
          EXPECT_EQ(v.t0, 0.0) << what;
          ++bottom;
        } else if (v.n[1] > 0.5f && under(v.p)) {  // floor vertices under the box
          EXPECT_EQ(v.t0, 0.0) << what;
          ++buried;
        } else if (v.n[1] > 0.5f && v.p[1] == 1.0f) {  // the box's top sees the whole sky: exactly the total
          EXPECT_NEAR(v.t0, kT0, 1e-6) << what;
          ++top;
        }
      }
      EXPECT_EQ(bottom, 9u);
      EXPECT_EQ(buried, 1u);  // the floor's vertex at the centre (the others lie on the box's outline)
      EXPECT_EQ(top, 9u);
    }
}

TEST(Contact, ACoincidentSurfaceFacingTheSameWayIsNoContact) {
  // A decal: a second grid on the floor, facing up as it does. Neither covers the other.
  prt::Scene s;
  prt::GltfPrimitiveData floor = prt::grid({-2, 0, -2}, {0, 0, 4}, {4, 0, 0}, 4, 4);
  prt::GltfPrimitiveData decal = prt::grid({-1, 0, -1}, {0, 0, 2}, {2, 0, 0}, 2, 2);
  floor.material = decal.material = 0;
  addInstance(s, floor);
  addInstance(s, decal);
  s.materials.push_back(grey());
  const prt::BakeResult r = bakeScene(s, settings(0));
  for (const VertexT0& v : vertexT0(s, r)) {
    EXPECT_NEAR(v.t0, kT0, 1e-6) << v.p[0] << " " << v.p[2];
  }
}

TEST(Contact, TheLeastSquaresFitLeavesTheRestingFaceOut) {
  // Its points on the bottom face are in contact (buried): the fit gets no light from them.
  prt::BakeSettings s = settings(0);
  s.fit = prt::Fit::LeastSquares;
  const prt::Scene scene = boxOnFloor(false);
  const prt::BakeResult r = bakeScene(scene, s);
  for (const VertexT0& v : vertexT0(scene, r)) {
    if (v.n[1] > -0.5f) continue;
    EXPECT_LT(std::abs(v.t0), 0.01 * kT0) << v.p[0] << " " << v.p[2];
  }
}

namespace {
prt::Scene sphereScene(bool reversed, bool duplicated) {
  prt::Scene s;
  prt::GltfPrimitiveData d = prt::uvSphere({0, 0, 0}, 1.0, 8, 12);
  if (reversed)
    for (size_t t = 0; t + 2 < d.indices.size(); t += 3) std::swap(d.indices[t + 1], d.indices[t + 2]);
  if (duplicated) {  // the first 5 triangles again, the other way round (5 of 173: above the 1% that warns)
    for (size_t t = 0; t < 15; t += 3) {
      d.indices.push_back(d.indices[t]);
      d.indices.push_back(d.indices[t + 2]);
      d.indices.push_back(d.indices[t + 1]);
    }
  }
  addInstance(s, d);
  return s;
}
}  // namespace

TEST(MeshWarnings, NameThePrimitiveAndCountWindingAgainstTheNormalsAndDuplicates) {
  EXPECT_TRUE(prt::meshWarnings(sphereScene(false, false)).empty());
  {
    // One triangle of 168 turned (below 1%: a fold, as real models have a few) is not worth a warning.
    prt::Scene one = sphereScene(false, false);
    std::swap(one.primitives[0].triangles[1], one.primitives[0].triangles[2]);
    EXPECT_TRUE(prt::meshWarnings(one).empty());
    std::swap(one.primitives[0].triangles[4], one.primitives[0].triangles[5]);
    EXPECT_EQ(prt::meshWarnings(one).size(), 1u);  // 2 of 168
  }
  const size_t triangles = prt::uvSphere({0, 0, 0}, 1.0, 8, 12).indices.size() / 3;
  const std::vector<std::string> reversed = prt::meshWarnings(sphereScene(true, false));
  ASSERT_EQ(reversed.size(), 1u);
  EXPECT_EQ(reversed[0].rfind("mesh 0 primitive 0: " + std::to_string(triangles) + " of " + std::to_string(triangles) +
                                  " triangles are wound against their vertex normals",
                              0),
            0u)
      << reversed[0];
  const std::vector<std::string> duplicated = prt::meshWarnings(sphereScene(false, true));
  ASSERT_EQ(duplicated.size(), 2u);  // the 5 copies are wound against the normals, and duplicates
  EXPECT_NE(duplicated[0].find("5 of " + std::to_string(triangles + 5) + " triangles are wound against"), std::string::npos)
      << duplicated[0];
  EXPECT_NE(duplicated[1].find("5 of " + std::to_string(triangles + 5) + " triangles duplicate another"), std::string::npos)
      << duplicated[1];
}

namespace {
// An independent reference: t_0 at point o (unit normal n) with up to `bounces` reflections, by a path
// tracer over the scene's triangles (flat surfaces: the geometric normal shades), albedo rho everywhere:
//   L(o, n, k) = sqrt(pi)/2 if a cosine-weighted ray escapes, rho L(q, n_q, k - 1) if it meets a front face
//   and k > 0, else 0;   t_0 = E[L(o, n, bounces)].
double pathTracedT0(const prt::Tracer& tracer, const prt::Vec3d& o, const prt::Vec3d& n, int bounces, double rho, int paths,
                    uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double eps = 1e-4;
  double sum = 0.0;
  for (int p = 0; p < paths; ++p) {
    prt::Vec3d org = o, nrm = n;
    double weight = 1.0;
    for (int k = 0;; ++k) {
      // A cosine-weighted direction about nrm.
      const double r1 = u01(rng), r2 = u01(rng), r = std::sqrt(r1), phi = 2.0 * kPi * r2;
      const prt::Vec3d a = std::abs(nrm[0]) < 0.9 ? prt::Vec3d(1, 0, 0) : prt::Vec3d(0, 1, 0);
      const prt::Vec3d t = glm::normalize(glm::cross(a, nrm)), b = glm::cross(nrm, t);
      const prt::Vec3d d = r * std::cos(phi) * t + r * std::sin(phi) * b + std::sqrt(std::max(0.0, 1.0 - r1)) * nrm;
      const prt::Ray ray = prt::rayFrom(org[0], org[1], org[2], d[0], d[1], d[2]);
      prt::Tracer::Hit h;
      tracer.intersect(&ray, 1, &h);
      if (h.instance < 0) {
        sum += weight * std::sqrt(kPi) / 2.0;
        break;
      }
      const prt::Vec3d ng = glm::normalize(prt::Vec3d(h.ng[0], h.ng[1], h.ng[2]));
      if (glm::dot(ng, d) > 0.0 || k == bounces) break;  // a back face, or no more bounces
      weight *= rho;
      nrm = ng;
      org = org + double(h.t) * d + eps * ng;
    }
  }
  return sum / paths;
}
}  // namespace

TEST(Contact, TheFootOfABoxSideMatchesAPathTracer) {
  // A box resting on a floor fine enough to resolve the light beside it (0.1 apart; the box's outline falls
  // between floor vertices, so floor vertices just inside it are buried): the bottom row of the box's +x
  // side against an independent path tracer, with 1 and 3 bounces. Buried floor vertices used to feed the
  // bounce gathers with zero, 10-15% too dark there.
  prt::Scene s;
  prt::GltfPrimitiveData floor = prt::grid({-2, 0, -2}, {0, 0, 4}, {4, 0, 0}, 40, 40);
  prt::GltfPrimitiveData box = prt::box({-0.55, 0, -0.55}, {0.55, 1.1, 0.55}, 4, false);
  floor.material = box.material = 0;
  addInstance(s, floor);
  addInstance(s, box);
  s.materials.push_back(grey());
  std::string error;
  const std::unique_ptr<prt::Tracer> tracer = prt::Tracer::build(s, 0, &error);
  ASSERT_TRUE(tracer) << error;
  for (int bounces : {1, 3}) {
    prt::BakeSettings st = settings(bounces);
    st.samples = 4096;
    const prt::BakeResult r = bakeScene(s, st);
    double bakedSum = 0.0, referenceSum = 0.0;
    int count = 0;
    for (const VertexT0& v : vertexT0(s, r)) {
      if (!(v.n[0] > 0.5f && v.p[1] == 0.0f)) continue;  // the +x side's bottom row
      // Just above the floor's plane, off the side and off the neighbouring sides' planes, where the bake's
      // origins lie too.
      const prt::Vec3d o(double(v.p[0]) + 1e-4, 1e-4, double(v.p[2]) * (1.0 - 2e-4));
      const double want = pathTracedT0(*tracer, o, {1, 0, 0}, bounces, 0.8, 20000, 7 + uint64_t(count));
      EXPECT_NEAR(v.t0, want, 0.05 * want) << bounces << " bounces, z = " << v.p[2];
      std::printf("  %d bounces, foot at z = %+.3f: baked %.4f, path traced %.4f (%+.1f%%)\n", bounces, double(v.p[2]), v.t0, want,
                  100.0 * (v.t0 / want - 1.0));
      bakedSum += v.t0;
      referenceSum += want;
      ++count;
    }
    ASSERT_EQ(count, 5);
    EXPECT_NEAR(bakedSum, referenceSum, 0.03 * referenceSum) << bounces << " bounces, the row's mean";
  }
}

TEST(MeshWarnings, TheBakeReportsAndRecordsThem) {
  // A reversed sphere in a file: the bake warns (its summary, the manifest's warnings), and bakes.
  testutil::TempDir dir;
  prt::GltfDocument doc;
  prt::GltfPrimitiveData d = prt::uvSphere({0, 0, 0}, 1.0, 8, 12);
  for (size_t t = 0; t + 2 < d.indices.size(); t += 3) std::swap(d.indices[t + 1], d.indices[t + 2]);
  doc.meshes.push_back({d});
  prt::GltfNodeData node;
  node.mesh = 0;
  doc.nodes.push_back(node);
  doc.scenes.push_back({0});
  std::string error;
  ASSERT_TRUE(prt::writeGltfFile(doc, (dir.path / "reversed.glb").string(), &error)) << error;
  const prt::PipelineResult r = bakeFile((dir.path / "reversed.glb").string(), (dir.path / "reversed.json").string(), settings(0));
  ASSERT_TRUE(r.error.empty()) << r.error;
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("mesh 0 primitive 0: 168 of 168 triangles are wound against their vertex normals"), std::string::npos)
      << r.warnings[0];
  EXPECT_NE(readAll((dir.path / "reversed.json").string()).find("wound against their vertex normals"), std::string::npos);
}

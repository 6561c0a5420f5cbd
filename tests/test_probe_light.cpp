// Shading from a lit probe grid (probe_light.h) and `render --probes`: the irradiance against an independent
// quadrature of the light, the sampling rule (half a cell along the normal, clamped to the grid, nothing
// outside its box), the grid's box, the spheres a render draws, and the command's refusals.
#include "test_util.h"

#include <cmath>
#include <tuple>

#include "prt/shade/probe_light.h"
#include "prt/shade/render.h"
#include "prt/testing/procedural.h"

using namespace testutil;

namespace {

// A lit grid whose every probe holds the same radiance coefficients (a grid in the open, T = I, lit by them).
prt::LitProbes uniformGrid(const prt::ProbeGrid& g, const prt::ShLight& light) {
  prt::LitProbes lit;
  lit.bands = light.bands;
  lit.probes = size_t(g.n[0]) * size_t(g.n[1]) * size_t(g.n[2]);
  for (size_t k = 0; k < lit.probes; ++k)
    for (const auto& rgb : light.rgb)
      for (double v : rgb) lit.rgb.push_back(float(v));
  return lit;
}

prt::ShLight randomLight(int bands, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  prt::ShLight light;
  light.bands = bands;
  for (int i = 0; i < bands * bands; ++i)
    light.rgb.push_back({u(rng) + (i == 0 ? 3 : 0), u(rng) + (i == 0 ? 2 : 0), u(rng) + (i == 0 ? 4 : 0)});
  return light;
}

// integral over the sphere of L(w) max(0, n.w) dw by the midpoint rule on a fine (theta, phi) grid, from the
// light's radiance in each direction (evaluateLight): nothing of probe_light.h's convolution.
std::array<double, 3> quadratureIrradiance(const prt::ShLight& light, const prt::Vec3d& n) {
  const int rows = 300, cols = 600;
  std::array<double, 3> e{0, 0, 0};
  for (int r = 0; r < rows; ++r) {
    const double theta = kPi * (r + 0.5) / rows;
    for (int c = 0; c < cols; ++c) {
      const double phi = 2 * kPi * (c + 0.5) / cols;
      const double w[3] = {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
      const double cosine = n.x * w[0] + n.y * w[1] + n.z * w[2];
      if (cosine <= 0) continue;
      const std::array<double, 3> radiance = prt::evaluateLight(light, w);
      const double dw = std::sin(theta) * (kPi / rows) * (2 * kPi / cols);
      for (size_t k = 0; k < 3; ++k) e[k] += radiance[k] * cosine * dw;
    }
  }
  return e;
}

prt::ProbeGrid cubeGrid(int n) {
  prt::ProbeGrid g;
  g.lo = {-1, -1, -1};
  g.hi = {1, 1, 1};
  g.n = {n, n, n};
  return g;
}

}  // namespace

TEST(ProbeLight, IrradianceFromAUniformGridIsTheLightsIrradianceByQuadrature) {
  // Normals along the axes and off them: a wrong sign of an odd-m coefficient, a wrong A_l or a swapped axis
  // each moves E by far more than the quadrature's error.
  for (int bands : {2, 3, 5}) {
    const prt::ShLight light = randomLight(bands, uint64_t(bands));
    const prt::ProbeGrid g = cubeGrid(3);
    const prt::LitProbes lit = uniformGrid(g, light);
    const prt::ProbeVolume v = prt::probeVolume(g);
    std::mt19937_64 rng(7);
    std::vector<prt::Vec3d> normals{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, -1, 0}};
    for (int k = 0; k < 6; ++k) {
      const auto d = randomUnit(rng);
      normals.push_back({d[0], d[1], d[2]});
    }
    for (const prt::Vec3d& n : normals) {
      const std::array<double, 3> e = prt::probeIrradiance(g, v, lit, {0.1, -0.2, 0.3}, n), ref = quadratureIrradiance(light, n);
      for (size_t c = 0; c < 3; ++c)
        EXPECT_NEAR(e[c], std::max(ref[c], 0.0), 2e-4 * std::abs(ref[c]) + 1e-5) << bands << " bands, channel " << c;
    }
  }
}

TEST(ProbeLight, SampledHalfACellAlongTheNormalClampedToTheGridNothingOutsideItsBox) {
  // Probes whose L_00 is linear in x, 1 + x (3 x 2 x 2 over [-1, 1]^3: cells of 1 x 2 x 2): with the normal +x
  // the grid is read half a cell further along x, so E = A_0 Y_00 (1 + x + 0.5), up to the last probe (x = 1),
  // and a point whose sample falls outside the box (grown by 1% of a cell) gets nothing.
  prt::ProbeGrid g = cubeGrid(2);
  g.n = {3, 2, 2};
  const prt::ProbeVolume v = prt::probeVolume(g);
  EXPECT_EQ(v.cell, (std::array<double, 3>{1, 2, 2}));
  EXPECT_EQ(v.min, (std::array<double, 3>{-1.5, -2, -2}));
  EXPECT_EQ(v.max, (std::array<double, 3>{1.5, 2, 2}));
  prt::LitProbes lit;
  lit.bands = 1;
  lit.probes = 12;
  for (const auto& p : prt::gridPoints(g)) lit.rgb.insert(lit.rgb.end(), {float(1 + p[0]), float(1 + p[0]), float(1 + p[0])});
  const double a0y0 = kPi / std::sqrt(4 * kPi);  // A_0 Y_00
  const prt::Vec3d x{1, 0, 0};
  EXPECT_NEAR(prt::probeIrradiance(g, v, lit, {-0.9, 0.3, 0}, x)[0], a0y0 * (1 - 0.9 + 0.5), 1e-6);
  EXPECT_NEAR(prt::probeIrradiance(g, v, lit, {0.7, 0.3, 0}, x)[0], a0y0 * 2, 1e-6);      // clamped at the last probe
  EXPECT_NEAR(prt::probeIrradiance(g, v, lit, {0.99, 0.3, 0}, x)[0], a0y0 * 2, 1e-6);     // q = 1.49: inside the box
  EXPECT_EQ(prt::probeIrradiance(g, v, lit, {1.02, 0.3, 0}, x)[0], 0.0);                  // q = 1.52: outside
  EXPECT_NEAR(prt::probeIrradiance(g, v, lit, {-1.1, 0.3, 0}, -x)[0], a0y0 * 0.0, 1e-6);  // q = -1.6: outside
  // An axis of one probe: its box is the bounds; with no extent, a cell as wide as the widest other axis's.
  prt::ProbeGrid flat = g;
  flat.n = {3, 1, 2};
  flat.lo[1] = flat.hi[1] = 0.25;
  const prt::ProbeVolume fv = prt::probeVolume(flat);
  EXPECT_EQ(fv.cell[1], 2.0);
  EXPECT_EQ(fv.min[1], -0.75);
  EXPECT_EQ(fv.max[1], 1.25);
}

TEST(ProbeLight, RenderDrawsProbeLitSpheresAsTheGridShadesThem) {
  // A sphere in front of a floor, seen head on through the image's central pixel (odd size: its ray is the
  // camera's axis): that pixel is albedo/pi * E at the sphere's point facing the camera, its normal towards the
  // eye; a pixel beside the sphere shows the floor as it does without spheres.
  prt::Scene scene;
  addInstance(scene, prt::grid({-3, 0, -3}, {0, 0, 6}, {6, 0, 0}, 6, 6));
  prt::BakeSettings bs;
  bs.samples = 64;
  const prt::StoredBake bake = bakeStored(scene, bs);
  const prt::ShLight light = randomLight(3, 11);
  prt::ProbeSpheres spheres;
  spheres.grid = cubeGrid(3);
  spheres.grid.lo[1] = 0;
  spheres.grid.hi[1] = 2;
  spheres.lit = uniformGrid(spheres.grid, light);
  spheres.centres = {{0, 1, 0}};
  spheres.radius = 0.5;
  prt::RenderSettings rs;
  rs.width = 41;
  rs.height = 31;
  rs.supersampling = 1;
  rs.lookAt = true;
  rs.eye = {0, 1.5, 4};
  rs.target = {0, 1, 0};
  prt::Image with, without;
  std::string error;
  ASSERT_TRUE(prt::render(scene, bake, &light, rs, nullptr, &with, &error, &spheres)) << error;
  ASSERT_TRUE(prt::render(scene, bake, &light, rs, nullptr, &without, &error)) << error;
  const prt::Vec3d toEye = glm::normalize(rs.eye - rs.target);
  const prt::Vec3d p = spheres.centres[0] + spheres.radius * toEye;
  const std::array<double, 3> e = prt::probeIrradiance(spheres.grid, prt::probeVolume(spheres.grid), spheres.lit, p, toEye);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(with.at(20, 15)[c], spheres.albedo / kPi * e[size_t(c)], 1e-5 * e[size_t(c)]) << c;
  EXPECT_NE(with.at(20, 15)[0], without.at(20, 15)[0]);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(with.at(20, 29)[c], without.at(20, 29)[c]);  // the floor below the sphere
  // Shaded renders only, with a radius and a lit probe for every grid point.
  rs.show = prt::RenderShow::Ao;
  EXPECT_FALSE(prt::render(scene, bake, &light, rs, nullptr, &with, &error, &spheres));
  EXPECT_NE(error.find("shaded renders only"), std::string::npos) << error;
}

TEST(ProbeLight, RenderProbesDrawsSpheresAndRefusesProbesItCannotUse) {
  TempDir dir;
  const std::string cb = kAssets + "/cornell_box.glb";
  ASSERT_EQ(run({kExe, "bake", cb, "-o", dir.file("b.json"), "--samples", "64", "-q"}).status, 0);
  ASSERT_EQ(run({kExe, "probes", cb, "-o", dir.file("p.json"), "--grid", "2", "2", "2", "--samples", "256", "-q"}).status, 0);
  ASSERT_EQ(run({kExe, "probes", cb, "-o", dir.file("s.json"), "--grid", "2", "2", "2", "--samples", "256", "--shard", "0/2", "-q"}).status,
            0);
  { std::ofstream(dir.file("pts.json")) << "[[0, 1, 0]]"; }
  ASSERT_EQ(run({kExe, "probes", cb, "-o", dir.file("l.json"), "--points", dir.file("pts.json"), "--samples", "256", "-q"}).status, 0);
  ASSERT_EQ(
      run({kExe, "probes", kAssets + "/sphere_on_plane.glb", "-o", dir.file("o.json"), "--grid", "2", "2", "2", "--samples", "256", "-q"})
          .status,
      0);
  ASSERT_EQ(run({kExe, "sky", "-o", dir.file("sky.exr")}).status, 0);
  ASSERT_EQ(run({kExe, "light", dir.file("sky.exr"), "-o", dir.file("light.json"), "--bands", "3"}).status, 0);
  const std::vector<std::string> base{kExe,      "render", dir.file("b.json"), "--scene", cb, "--light", dir.file("light.json"),
                                      "--width", "64",     "--height",         "48"};
  auto r = run(concat(
      base, {"--probes", dir.file("p.json"), "--sphere-at", "0", "1", "0", "--sphere-at", "0.5", "0.5", "0", "-o", dir.file("r.png")}));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("2 probe-lit sphere(s)"), std::string::npos) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir.file("r.png")));
  for (const auto& [args, status, named] : std::vector<std::tuple<std::vector<std::string>, int, std::string>>{
           {{"--sphere-at", "0", "1", "0"}, 2, "need --probes"},
           {{"--probes", dir.file("p.json"), "--show", "ao"}, 2, "shaded renders only"},
           {{"--probes", dir.file("p.json"), "--sphere-at", "0", "1"}, 2, "--sphere-at"},
           {{"--probes", dir.file("l.json")}, 1, "a point list"},
           {{"--probes", dir.file("s.json")}, 1, "merge the shards first"},
           {{"--probes", dir.file("o.json")}, 1, "baked from sphere_on_plane.glb"},
           {{"--probes", dir.file("missing.json")}, 1, "missing.json"}}) {
    r = run(concat(base, concat(args, {"-o", dir.file("x.png")})));
    EXPECT_EQ(r.status, status) << commandLine(args) << "\n" << r.output;
    EXPECT_NE(r.output.find(named), std::string::npos) << commandLine(args) << "\n" << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir.file("x.png"))) << commandLine(args);
  }
  // Not over the probes it reads.
  r = run(concat(base, {"--probes", dir.file("p.json"), "-o", dir.file("p.bin")}));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("p.bin: is one of the files this command reads"), std::string::npos) << r.output;
  EXPECT_EQ(readAll(dir.file("p.bin")).size(), 8u * 81 * 4);
}

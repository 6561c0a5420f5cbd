// Lighting: equirect projection against analytic environments, the light file, the procedural sky.
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/stat.h>

#include <cassert>
#include <chrono>
#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>

#include "prt/scene/image.h"
#include "prt/shade/light.h"
#include "prt/app/pipeline.h"
#include "prt/math/sampling.h"
#include "prt/math/sh.h"
#include "test_util.h"

using testutil::kPi;

namespace {

prt::Image constantImage(int w, int h, float r, float g, float b) {
  prt::Image img(w, h, 3);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      float* p = img.at(i, j);
      p[0] = r;
      p[1] = g;
      p[2] = b;
    }
  return img;
}

// A PNG of w x h 8-bit RGB pixels (x, y, 10 x + y) with an oFFs chunk placing it at (ox, oy), written by
// hand (the tools here cannot write oFFs): zlib data of stored deflate blocks, so no compressor is needed.
std::string pngWithOffset(int w, int h, int ox, int oy) {
  auto be32 = [](uint32_t v) { return std::string{char(v >> 24), char(v >> 16), char(v >> 8), char(v)}; };
  auto crc32 = [](const std::string& bytes) {
    uint32_t c = 0xffffffffu;
    for (unsigned char b : bytes) {
      c ^= b;
      for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
    }
    return c ^ 0xffffffffu;
  };
  auto chunk = [&](const std::string& type, const std::string& data) {
    return be32(uint32_t(data.size())) + type + data + be32(crc32(type + data));
  };
  std::string raw;  // filter byte 0, then the row's pixels
  for (int y = 0; y < h; ++y) {
    raw += char(0);
    for (int x = 0; x < w; ++x) raw += {char(x), char(y), char(10 * x + y)};
  }
  assert(raw.size() < 65536);
  uint32_t a = 1, b = 0;  // Adler-32
  for (unsigned char c : raw) {
    a = (a + c) % 65521;
    b = (b + a) % 65521;
  }
  const uint16_t len = uint16_t(raw.size());
  const std::string zlib =
      std::string{char(0x78), char(0x01), char(1), char(len & 0xff), char(len >> 8), char(~len & 0xff), char((~len >> 8) & 0xff)} + raw +
      be32((b << 16) | a);
  const std::string ihdr = be32(uint32_t(w)) + be32(uint32_t(h)) + std::string{char(8), char(2), char(0), char(0), char(0)};
  return std::string("\x89PNG\r\n\x1a\n", 8) + chunk("IHDR", ihdr) +
         chunk("oFFs", be32(uint32_t(ox)) + be32(uint32_t(oy)) + std::string(1, char(0))) + chunk("IDAT", zlib) + chunk("IEND", "");
}

}  // namespace

TEST(Light, EquirectOrientation) {
  double d[3];
  prt::equirectDirection(0.0, 0.5, d);
  EXPECT_NEAR(d[0], 1.0, 1e-12);
  prt::equirectDirection(0.25, 0.5, d);
  EXPECT_NEAR(d[2], 1.0, 1e-12);
  prt::equirectDirection(0.5, 0.5, d);
  EXPECT_NEAR(d[0], -1.0, 1e-12);
  prt::equirectDirection(0.75, 0.5, d);
  EXPECT_NEAR(d[2], -1.0, 1e-12);
  prt::equirectDirection(0.3, 0.0, d);
  EXPECT_NEAR(d[1], 1.0, 1e-12);
  prt::equirectDirection(0.3, 1.0, d);
  EXPECT_NEAR(d[1], -1.0, 1e-12);
}

// A constant sky c: l_0 = c sqrt(4 pi), everything else zero, at every band count.
TEST(Light, ConstantSky) {
  const prt::Image img = constantImage(64, 32, 0.5f, 1.0f, 2.0f);
  const prt::ShLight l = prt::projectEquirect(img, prt::kMaxBands);
  ASSERT_EQ(int(l.rgb.size()), prt::kMaxCoefficients);
  const double c[3] = {0.5, 1.0, 2.0};
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(l.rgb[0][k], c[k] * std::sqrt(4 * kPi), 1e-9 * c[k]);
  for (int i = 1; i < prt::kMaxCoefficients; ++i)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(l.rgb[i][k], 0.0, 1e-11) << "coefficient " << i;
}

// Bright above the horizon only: l_i = c integral_{y > 0} Y_i, computed independently by the exact
// product quadrature of the zone z in [0, 1] with the axes permuted so that the zone is y > 0.
TEST(Light, SkyAboveHorizon) {
  const int w = 96, h = 48;
  prt::Image img(w, h, 1);
  for (int j = 0; j < h / 2; ++j)
    for (int i = 0; i < w; ++i) img.at(i, j)[0] = 3.0f;
  const int bands = prt::kMaxBands, nc = prt::shCount(bands);
  const prt::ShLight l = prt::projectEquirect(img, bands);
  const prt::SphereQuadrature q(prt::kMaxBands, 2 * prt::kMaxBands, 0.0, 1.0);
  std::vector<double> expect(nc, 0.0);
  double y[prt::kMaxCoefficients];
  for (int k = 0; k < q.size(); ++k) {
    prt::shEvaluate(bands, q.x[k], q.z[k], q.y[k], y);  // world (x, y, z) = (qx, qz, qy): y >= 0
    for (int i = 0; i < nc; ++i) expect[i] += 3.0 * q.w[k] * y[i];
  }
  EXPECT_NEAR(expect[0], 3.0 * 2 * kPi / std::sqrt(4 * kPi), 1e-12);  // closed form of l_0
  // Zonal about +Y: Y_1,-1 = -0.4886 y, so l_1 = -3 * 0.4886 * pi.
  EXPECT_NEAR(expect[1], -3.0 * std::sqrt(3.0 / (4 * kPi)) * kPi, 1e-12);
  for (int i = 0; i < nc; ++i)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(l.rgb[i][c], expect[i], 1e-10) << "coefficient " << i;
}

// evaluateLight is the SH expansion sum_i l_i Y_i(d): a constant sky evaluates to its constant in every
// direction. A sky of radiance 3 above the horizon only, at 8 bands, is its Legendre series truncated at
// l = 7, whose coefficients are c_l = (2l + 1)/2 integral_0^1 P_l = 1/2, 3/4, 0, -7/16, 0, 11/32, 0,
// -75/256; at the poles P_l(+-1) = (+-1)^l, so straight up it is 3 * 221/256 and straight down 3 * 35/256.
TEST(Light, EvaluateLightReconstructsTheEnvironment) {
  const prt::ShLight c = prt::projectEquirect(constantImage(32, 16, 0.5f, 1.0f, 2.0f), 3);
  const double dirs[4][3] = {{0, 1, 0}, {0, -1, 0}, {1, 0, 0}, {0.6, 0, -0.8}};
  for (const auto& d : dirs) {
    const std::array<double, 3> v = prt::evaluateLight(c, d);
    EXPECT_NEAR(v[0], 0.5, 1e-9);
    EXPECT_NEAR(v[1], 1.0, 1e-9);
    EXPECT_NEAR(v[2], 2.0, 1e-9);
  }
  prt::Image img(64, 32, 1);
  for (int j = 0; j < 16; ++j)
    for (int i = 0; i < 64; ++i) img.at(i, j)[0] = 3.0f;
  const prt::ShLight sky = prt::projectEquirect(img, prt::kMaxBands);
  const double up[3] = {0, 1, 0}, down[3] = {0, -1, 0};
  EXPECT_NEAR(prt::evaluateLight(sky, up)[0], 3.0 * 221 / 256, 1e-9);
  EXPECT_NEAR(prt::evaluateLight(sky, down)[0], 3.0 * 35 / 256, 1e-9);
}

// Images narrower than the band count: phi is integrated exactly for every width (before, a
// Gauss-Legendre rule per pixel aliased: a constant 1x1 image gave l_6 = 0.5 at 3 bands, l_i up to 3.1 at
// 8). A constant image of any size gives exactly c sqrt(4 pi) and zeros; a 2-column image bright in its
// left column (phi in [0, pi]: z >= 0) gives the +Z hemisphere's integrals, from the exact product
// quadrature of that zone.
TEST(Light, NarrowImagesIntegratePhiExactly) {
  for (const auto& size : std::vector<std::pair<int, int>>{{1, 1}, {2, 1}, {3, 2}, {4, 2}, {7, 3}}) {
    const prt::ShLight l = prt::projectEquirect(constantImage(size.first, size.second, 0.5f, 1.0f, 2.0f), prt::kMaxBands);
    const double c[3] = {0.5, 1.0, 2.0};
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(l.rgb[0][k], c[k] * std::sqrt(4 * kPi), 1e-12) << size.first << "x" << size.second;
    for (int i = 1; i < prt::kMaxCoefficients; ++i)
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(l.rgb[i][k], 0.0, 1e-12) << size.first << "x" << size.second << " coefficient " << i;
  }
  const int h = 256, bands = prt::kMaxBands, nc = prt::shCount(bands);
  prt::Image img(2, h, 1);
  for (int j = 0; j < h; ++j) img.at(0, j)[0] = 1.0f;
  const prt::ShLight l = prt::projectEquirect(img, bands);
  const prt::SphereQuadrature q(bands, 2 * bands, 0.0, 1.0);
  std::vector<double> expect(nc, 0.0);
  double y[prt::kMaxCoefficients];
  for (int k = 0; k < q.size(); ++k) {
    prt::shEvaluate(bands, q.x[k], q.y[k], q.z[k], y);
    for (int i = 0; i < nc; ++i) expect[i] += q.w[k] * y[i];
  }
  EXPECT_NEAR(expect[0], 2 * kPi / std::sqrt(4 * kPi), 1e-12);
  double worst = 0.0;
  for (int i = 0; i < nc; ++i) worst = std::max(worst, std::abs(l.rgb[i][0] - expect[i]));
  EXPECT_LT(worst, 1e-12) << "worst coefficient error";  // (a Gauss-Legendre rule per pixel: 1.09)
}

// Any image, not only one constant per row, is projected exactly (to rounding): against an independent
// rule, a 24 x 24 Gauss-Legendre product rule in (theta, phi) over each pixel with the sin(theta) weight
// (exact for these trigonometric integrands far below rounding), on small images of arbitrary values, where
// a pixel spans up to 2 pi / 3 in phi and pi / 2 in theta.
TEST(Light, ArbitraryImagesAreProjectedExactly) {
  const int bands = prt::kMaxBands, nc = prt::shCount(bands);
  for (const auto& size : std::vector<std::pair<int, int>>{{3, 2}, {5, 3}, {2, 1}, {16, 8}}) {
    const int w = size.first, h = size.second;
    prt::Image img(w, h, 3);
    uint32_t state = 12345;
    for (float& v : img.pixels) {
      state = state * 1664525u + 1013904223u;
      v = float(state >> 8) / float(1 << 24);
    }
    const prt::ShLight l = prt::projectEquirect(img, bands);
    std::vector<double> ref(size_t(nc) * 3, 0.0);
    double y[prt::kMaxCoefficients];
    for (int j = 0; j < h; ++j)
      for (int i = 0; i < w; ++i) {
        const prt::GaussLegendre gt(24, kPi * j / h, kPi * (j + 1) / h), gp(24, 2 * kPi * i / w, 2 * kPi * (i + 1) / w);
        for (int a = 0; a < 24; ++a)
          for (int b = 0; b < 24; ++b) {
            const double t = gt.node(a), p = gp.node(b), wt = gt.weight(a) * gp.weight(b) * std::sin(t);
            prt::shEvaluate(bands, std::sin(t) * std::cos(p), std::cos(t), std::sin(t) * std::sin(p), y);
            for (int n = 0; n < nc; ++n)
              for (int c = 0; c < 3; ++c) ref[size_t(n) * 3 + size_t(c)] += wt * y[n] * img.at(i, j)[c];
          }
      }
    double worst = 0.0;
    for (int n = 0; n < nc; ++n)
      for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(l.rgb[size_t(n)][size_t(c)] - ref[size_t(n) * 3 + size_t(c)]));
    EXPECT_LT(worst, 1e-12) << w << "x" << h;
  }
}

// A single bright texel: l_i = I * integral over the texel of Y_i, approximately I * Omega * Y_i(centre).
// The reference integral uses a fine midpoint rule over the texel in (cos theta, phi), independent of the
// Gauss-Legendre rule of the projection.
TEST(Light, SingleBrightTexel) {
  const int w = 128, h = 64, ti = 37, tj = 20;
  const double intensity = 1000.0;
  prt::Image img(w, h, 3);
  for (int c = 0; c < 3; ++c) img.at(ti, tj)[c] = float(intensity * (c + 1));
  const int bands = 4, nc = prt::shCount(bands);
  const prt::ShLight l = prt::projectEquirect(img, bands);
  const double z0 = std::cos(kPi * (tj + 1) / h), z1 = std::cos(kPi * tj / h);
  const double p0 = 2 * kPi * ti / w, p1 = 2 * kPi * (ti + 1) / w;
  const double omega = (z1 - z0) * (p1 - p0);
  const int n = 64;
  std::vector<double> ref(nc, 0.0);
  double y[prt::kMaxCoefficients];
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b) {
      const double z = z0 + (a + 0.5) / n * (z1 - z0), phi = p0 + (b + 0.5) / n * (p1 - p0);
      const double s = std::sqrt(1 - z * z);
      prt::shEvaluate(bands, s * std::cos(phi), z, s * std::sin(phi), y);
      for (int i = 0; i < nc; ++i) ref[i] += intensity * omega / (n * n) * y[i];
    }
  double centre[3];
  prt::equirectDirection((ti + 0.5) / w, (tj + 0.5) / h, centre);
  prt::shEvaluate(bands, centre[0], centre[1], centre[2], y);
  for (int i = 0; i < nc; ++i)
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(l.rgb[i][c], (c + 1) * ref[i], 1e-5 * intensity * omega) << i;
      EXPECT_NEAR(l.rgb[i][c], (c + 1) * intensity * omega * y[i], 0.02 * intensity * omega) << i;
    }
  // l_0 exactly I Omega / sqrt(4 pi).
  EXPECT_NEAR(l.rgb[0][0], intensity * omega / std::sqrt(4 * kPi), 1e-9 * intensity * omega);
}

// The sun of the procedural sky is where SkySettings says: the sky with the sun minus the sky without it
// is the sun's disk, l_i ~ radiance * Omega_sun * Y_i(sun direction).
TEST(Light, ProceduralSkySun) {
  prt::SkySettings s;
  s.width = 512;
  s.height = 256;
  s.sunElevationDeg = 30;
  s.sunAzimuthDeg = 100;
  s.sunRadiusDeg = 4;
  ASSERT_EQ(prt::skyProblem(s), "");
  const prt::ShLight with = prt::projectEquirect(prt::makeSky(s), 3);
  s.sunRadiance = 0.0;
  const prt::ShLight without = prt::projectEquirect(prt::makeSky(s), 3);
  const double el = 30 * kPi / 180, az = 100 * kPi / 180;
  const double d[3] = {std::cos(el) * std::cos(az), std::sin(el), std::cos(el) * std::sin(az)};
  double y[9];
  prt::shEvaluate(3, d[0], d[1], d[2], y);
  const double omega = 2 * kPi * (1 - std::cos(4 * kPi / 180)), e = 300.0 * omega;
  for (int i = 0; i < 9; ++i)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(with.rgb[i][c] - without.rgb[i][c], e * y[i], 0.01 * e) << i;
  // The sky is brighter above than below: l_1 (-0.49 y) negative.
  EXPECT_LT(without.rgb[1][2], 0.0);
}

// Images are read in strips, memory growing only as pixels decode: a truncated or forged header fails at
// its first strip, fast and small, while a valid image compressed far beyond what its header suggests
// reads whole. Images that cannot be mapped are refused, naming the file; at most 4 channels are read.
TEST(Light, ImagesTheReaderRefusesOrTrims) {
  testutil::TempDir dir;
  prt::Image img;
  std::string err;
  // A 53-byte Radiance header declaring 16384 x 16384 pixels (3.2 GB of zeros were allocated, 9 s).
  testutil::writeAll(dir.file("huge.hdr"), "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 16384 +X 16384\n");
  struct rusage before, after;
  ::getrusage(RUSAGE_SELF, &before);
  EXPECT_FALSE(prt::readImage(dir.file("huge.hdr"), &img, &err));
  ::getrusage(RUSAGE_SELF, &after);
  EXPECT_LT(after.ru_maxrss - before.ru_maxrss, 1 << 20) << "KiB of peak memory for a 53-byte file";  // (the module: ~130 MiB)
  EXPECT_EQ(err.rfind(dir.file("huge.hdr") + ": ", 0), 0u) << err;
  // A valid 8192 x 4096 EXR of 14 KB (DWAB, constant: 28,000:1 as float) reads whole (DWAB is lossy: 0.2%).
  ASSERT_EQ(testutil::run({"oiiotool", "--pattern", "constant:color=1,2,3", "8192x4096", "3", "-d", "half", "--compression", "dwab", "-o",
                           dir.file("dwab.exr")})
                .status,
            0);
  ASSERT_TRUE(prt::readImage(dir.file("dwab.exr"), &img, &err)) << err;
  ASSERT_EQ(img.pixels.size(), size_t(8192) * 4096 * 3);
  for (const auto& [x, y] : std::vector<std::pair<int, int>>{{0, 0}, {1234, 2000}, {8191, 4095}})
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(img.at(x, y)[c], c + 1.0, 0.005 * (c + 1)) << x << ", " << y;
  // A FIFO would block the reader for ever.
  ASSERT_EQ(::mkfifo(dir.file("pipe.exr").c_str(), 0600), 0);
  EXPECT_FALSE(prt::readImage(dir.file("pipe.exr"), &img, &err));
  EXPECT_EQ(err, dir.file("pipe.exr") + ": not a regular file");
  // Six channels: the first four are read.
  ASSERT_EQ(
      testutil::run({"oiiotool", "--pattern", "constant:color=1,2,3,4,5,6", "8x4", "6", "-d", "float", "-o", dir.file("six.exr")}).status,
      0);
  ASSERT_TRUE(prt::readImage(dir.file("six.exr"), &img, &err)) << err;
  EXPECT_EQ(img.channels, 4);
  EXPECT_EQ(std::vector<float>(img.at(5, 2), img.at(5, 2) + 4), (std::vector<float>{1, 2, 3, 4}));
  // A cropped EXR (data window 16x8 of a 32x16 display window) was projected as if it were the whole sphere.
  ASSERT_EQ(testutil::run({"oiiotool", "--pattern", "constant:color=1,1,1", "32x16", "3", "-d", "float", "--crop", "16x8+0+0", "-o",
                           dir.file("crop.exr")})
                .status,
            0);
  EXPECT_FALSE(prt::readImage(dir.file("crop.exr"), &img, &err));
  EXPECT_NE(err.find("crop.exr: its data window (16x8 at 0, 0) is not its display window (32x16 at 0, 0)"), std::string::npos) << err;
  // A PNG placed at an offset (oFFs): a data window of its own size elsewhere, which is still the whole image,
  // read from the window's first row.
  testutil::writeAll(dir.file("offset.png"), pngWithOffset(8, 4, 5, 3));
  ASSERT_TRUE(prt::readImage(dir.file("offset.png"), &img, &err)) << err;
  ASSERT_EQ(img.width, 8);
  ASSERT_EQ(img.height, 4);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 8; ++x)
      for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(img.at(x, y)[c], float(c == 0 ? x : c == 1 ? y : 10 * x + y) / 255.0f) << x << ", " << y;
}

// Negative pixel values (resampling filters leave them beside a sun in real HDRIs) are projected as they
// are and reported with their count and the lowest value; an image without any gives no warning.
TEST(Light, NegativePixelsAreReported) {
  testutil::TempDir dir;
  prt::Image img = constantImage(16, 8, 1, 1, 1);
  img.at(3, 2)[1] = -2.5f;
  img.at(9, 5)[0] = -0.25f;
  std::string err;
  ASSERT_TRUE(prt::writeImage(dir.file("n.exr"), img, &err)) << err;
  prt::ShLight l;
  ASSERT_TRUE(prt::lightFromEnvironment(dir.file("n.exr"), 3, &l, &err)) << err;
  ASSERT_EQ(l.warnings.size(), 1u);
  EXPECT_EQ(l.warnings[0],
            dir.file("n.exr") + ": 2 negative pixel value(s), down to -2.500000 (radiance is not negative: projected as they are)");
  const prt::ShLight direct = prt::projectEquirect(img, 3);
  for (int i = 0; i < 9; ++i)
    for (int c = 0; c < 3; ++c) EXPECT_EQ(l.rgb[i][c], direct.rgb[i][c]);
  ASSERT_TRUE(prt::writeImage(dir.file("p.exr"), constantImage(16, 8, 1, 1, 1), &err)) << err;
  ASSERT_TRUE(prt::lightFromEnvironment(dir.file("p.exr"), 3, &l, &err)) << err;
  EXPECT_TRUE(l.warnings.empty());
}

TEST(Light, FileRoundTripAndErrors) {
  testutil::TempDir dir;
  prt::ShLight l = prt::projectEquirect(constantImage(16, 8, 1, 2, 3), 2);
  l.rgb[3] = {0.125, -0.5, 1e-7};
  l.source = "x.exr";
  std::string err;
  ASSERT_TRUE(prt::writeLight(dir.file("l.json"), l, &err)) << err;
  prt::ShLight r;
  ASSERT_TRUE(prt::readLight(dir.file("l.json"), &r, &err)) << err;
  EXPECT_EQ(r.bands, 2);
  EXPECT_EQ(r.source, "x.exr");
  for (int i = 0; i < 4; ++i)
    for (int c = 0; c < 3; ++c) EXPECT_EQ(r.rgb[i][c], l.rgb[i][c]);
  EXPECT_FALSE(prt::readLight(dir.file("missing.json"), &r, &err));
  EXPECT_NE(err.find("missing.json"), std::string::npos);
  // Damaged files, each refused naming the file and the field (before, only frame was checked: "up": "+z",
  // "quantity": "irradiance" or no basis were used as they were, and bands 3.5 was read as 3).
  const nlohmann::json good = nlohmann::json::parse(testutil::readAll(dir.file("l.json")));
  const std::vector<std::pair<std::function<void(nlohmann::json&)>, std::string>> cases = {
      {[](nlohmann::json& j) {
         j["rgb"] = {{1, 2, 3}};
       },
       "bands^2"},
      {[](nlohmann::json& j) { j["up"] = "+z"; }, "up \"+z\" is not \"+y\""},
      {[](nlohmann::json& j) { j["quantity"] = "irradiance"; }, "quantity \"irradiance\" is not \"radiance\""},
      {[](nlohmann::json& j) { j.erase("basis"); }, "basis is missing"},
      {[](nlohmann::json& j) { j["basis"]["phase"] = "none"; }, "basis.phase \"none\" is not \"condon-shortley\""},
      {[](nlohmann::json& j) { j["bands"] = 3.5; }, "bands 3.5 is not an integer in [1, 8]"},
      {[](nlohmann::json& j) {
         j["rgb"][1] = {1, "2", 3};
       },
       "each rgb entry must be [r, g, b] numbers"},
      {[](nlohmann::json& j) { j["frame"] = "mesh"; }, "frame \"mesh\" is not \"world\""},
  };
  for (const auto& [damage, message] : cases) {
    nlohmann::json j = good;
    damage(j);
    testutil::writeAll(dir.file("bad.json"), j.dump());
    EXPECT_FALSE(prt::readLight(dir.file("bad.json"), &r, &err));
    EXPECT_EQ(err.rfind(dir.file("bad.json") + ": ", 0), 0u) << err;
    EXPECT_NE(err.find(message), std::string::npos) << err;
  }
  ASSERT_EQ(::mkfifo(dir.file("fifo.json").c_str(), 0600), 0);
  EXPECT_FALSE(prt::readLight(dir.file("fifo.json"), &r, &err));
  EXPECT_EQ(err, dir.file("fifo.json") + ": not a regular file");
}

TEST(Light, ImageRoundTripExr) {
  testutil::TempDir dir;
  prt::Image img(8, 4, 3);
  for (size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = float(i) * 0.25f;
  std::string err;
  ASSERT_TRUE(prt::writeImage(dir.file("a.exr"), img, &err)) << err;
  prt::Image back;
  ASSERT_TRUE(prt::readImage(dir.file("a.exr"), &back, &err)) << err;
  ASSERT_EQ(back.width, 8);
  ASSERT_EQ(back.height, 4);
  ASSERT_EQ(back.channels, 3);
  for (size_t i = 0; i < img.pixels.size(); ++i) EXPECT_EQ(back.pixels[i], img.pixels[i]);  // 32-bit float: exact
  // Values past half's 65504 (a sun's radiance) and below its precision survive too.
  prt::Image bright(2, 1, 3);
  bright.pixels = {1e5f, 3.4e38f, 1.0f + 1e-6f, 1e-30f, 0.0f, 123456.789f};
  ASSERT_TRUE(prt::writeImage(dir.file("b.exr"), bright, &err)) << err;
  ASSERT_TRUE(prt::readImage(dir.file("b.exr"), &back, &err)) << err;
  EXPECT_EQ(back.pixels, bright.pixels);
  EXPECT_FALSE(prt::readImage(dir.file("nope.hdr"), &back, &err));
  EXPECT_NE(err.find("nope.hdr"), std::string::npos);
  testutil::writeAll(dir.file("junk.exr"), "not an image");
  EXPECT_FALSE(prt::readImage(dir.file("junk.exr"), &back, &err));
  EXPECT_NE(err.find("junk.exr"), std::string::npos);
}

// OpenImageIO (with the ~250 libraries it pulls in: 0.2 s and 125 MiB at every start) lives in the module
// libprtbake-image.so, loaded by the first image read or write: a bake maps none of it, and the CLI starts
// without it. (Each test runs in a process of its own, so nothing else has loaded it before.)
// In a process of its own (the test binary runs itself with only this test), so that no test before it in
// the same process has loaded the module already.
TEST(Light, OpenImageIOIsLoadedOnlyForImages) {
  if (!std::getenv("PRTBAKE_OIIO_CHILD")) {
    testutil::RunOptions childEnv;
    childEnv.env = {"PRTBAKE_OIIO_CHILD=1"};
    const auto child = testutil::run({testutil::selfExe(), "--gtest_filter=Light.OpenImageIOIsLoadedOnlyForImages"}, childEnv);
    EXPECT_EQ(child.status, 0) << child.output;
    EXPECT_NE(child.output.find("[  PASSED  ] 1 test"), std::string::npos) << child.output;
    return;
  }
  auto mapped = [](const std::string& lib) { return testutil::readAll("/proc/self/maps").find(lib) != std::string::npos; };
  EXPECT_FALSE(mapped("libOpenImageIO"));
  testutil::TempDir dir;
  ASSERT_TRUE(testutil::bakeFileShard(std::string(PRTBAKE_ASSETS) + "/box_room.glb", dir.file("o.json"), 4).ok);
  EXPECT_FALSE(mapped("libOpenImageIO")) << "a bake must not load OpenImageIO";
  EXPECT_FALSE(mapped("libprtbake-image"));
  prt::Image img(2, 2, 3);
  std::string err;
  ASSERT_TRUE(prt::writeImage(dir.file("a.exr"), img, &err)) << err;
  EXPECT_TRUE(mapped("libprtbake-image"));
  EXPECT_TRUE(mapped("libOpenImageIO"));
  // The CLI itself does not link it: its start maps a dozen libraries, not hundreds.
  const auto r = testutil::run({"ldd", testutil::kExe});
  EXPECT_EQ(r.output.find("libOpenImageIO"), std::string::npos) << r.output;
}

// light.cpp - see light.h.
#include "prt/shade/light.h"
#include "prt/scene/input_error.h"
#include "prt/math/vec.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>

#include "prt/scene/input_file.h"
#include "prt/scene/paths.h"
#include "prt/files/json_read.h"
#include "prt/files/output.h"
#include "prt/math/sampling.h"
#include "prt/math/sh.h"

namespace prt {

namespace {
using json = nlohmann::json;
}  // namespace

void equirectDirection(double u, double v, double dir[3]) {
  const double theta = kPi * v, phi = 2.0 * kPi * u;
  dir[0] = std::sin(theta) * std::cos(phi);
  dir[1] = std::cos(theta);
  dir[2] = std::sin(theta) * std::sin(phi);
}

ShLight projectEquirect(const Image& img, int bands) {
  ShLight light;
  light.bands = bands;
  const int nc = shCount(bands);
  light.rgb.assign(nc, {0.0, 0.0, 0.0});
  const int w = img.width, h = img.height;
  // On a circle of latitude (y fixed) every Y_i of band l <= L = bands - 1 is a trigonometric polynomial of
  // degree <= L in phi: a_0 + sum_k (a_k cos(k phi) + b_k sin(k phi)). Its coefficients come exactly from M =
  // 2L + 1 equally spaced samples (a discrete Fourier transform, no aliasing at that degree), and its
  // integral over a pixel's [phi_0, phi_1] is then closed-form. So a row's pixels reduce to 2L + 1 sums
  // (radiance times the pixel's integral of 1, cos(k phi), sin(k phi)), and phi is integrated exactly
  // for every image width (a Gauss-Legendre rule per pixel aliased when the image had fewer columns than
  // bands: a constant 1x1 image gave l_6 = 0.5 at 3 bands).
  const int L = bands - 1, M = 2 * L + 1;
  // The column boundaries' cos(phi_i) and sin(phi_i), i = 0 .. w (16 bytes a column, less than a column of
  // pixels); their multiples cos(k phi_i), sin(k phi_i) by angle addition, as the pixels are visited.
  std::vector<double> cb(size_t(w) + 1), sb(size_t(w) + 1);
  for (int i = 0; i <= w; ++i) {
    cb[size_t(i)] = std::cos(2.0 * kPi * i / w);
    sb[size_t(i)] = std::sin(2.0 * kPi * i / w);
  }
  auto multiples = [L](double c1, double s1, double* c, double* s) {
    c[0] = 1.0;
    s[0] = 0.0;
    for (int k = 1; k <= L; ++k) {
      c[k] = c[k - 1] * c1 - s[k - 1] * s1;
      s[k] = s[k - 1] * c1 + c[k - 1] * s1;
    }
  };
  double left[2][kMaxBands], right[2][kMaxBands];  // [cos, sin][k] at a pixel's two boundaries
  // The DFT's sample angles.
  std::vector<double> cs(M), sn(M);
  for (int t = 0; t < M; ++t) {
    cs[t] = std::cos(2.0 * kPi * t / M);
    sn[t] = std::sin(2.0 * kPi * t / M);
  }
  // Per row: R[k][c] = sum over pixels of radiance_c * integral of cos(k phi) (k = 0 .. L), and
  // S[k][c] the same with sin(k phi).
  std::vector<std::array<double, 3>> R(L + 1), S(L + 1);
  // Per theta node: f[t][i] = Y_i at sample t.
  std::vector<double> f(size_t(M) * nc);
  // theta: each row's integral is one of theta in [theta_j, theta_j+1] (solid angle sin(theta) dtheta
  // dphi), whose integrands, Y_i's Fourier coefficients times sin(theta), are trigonometric polynomials of
  // degree <= D = bands in theta. A q-point Gauss-Legendre rule on an interval of length d errs by at most
  // d^(2q+1) (q!)^4 / ((2q+1) ((2q)!)^3) max|g^(2q)| (Abramowitz and Stegun 25.4.30), and |g^(2q)| <= D^2q
  // max|g| here: q is the least (at least 4) that takes that below 1e-15 of the integrand, 4 for the usual
  // 1024 rows and up to 22 for a single row. (In y = cos(theta) the odd Fourier terms carry sqrt(1 - y^2),
  // which no polynomial rule integrates exactly: a 4-point rule there was up to 0.4 off on a 2 x 1 image.)
  const double rowAngle = kPi / h;
  auto errorBound = [&](int n) {
    return std::exp((2 * n + 1) * std::log(rowAngle) + 4 * std::lgamma(n + 1.0) + 2 * n * std::log(double(bands)) - std::log(2.0 * n + 1) -
                    3 * std::lgamma(2 * n + 1.0));
  };
  int q = 4;
  while (q < 64 && errorBound(q) > 1e-15) ++q;
  const GaussLegendre gt(q, 0.0, rowAngle);  // every row's rule, shifted by rowAngle * j
  for (int j = 0; j < h; ++j) {
    std::fill(R.begin(), R.end(), std::array<double, 3>{0.0, 0.0, 0.0});
    std::fill(S.begin(), S.end(), std::array<double, 3>{0.0, 0.0, 0.0});
    const double width = 2.0 * kPi / w;
    multiples(cb[0], sb[0], right[0], right[1]);
    for (int i = 0; i < w; ++i) {
      const float* p = img.at(i, j);
      const double rgb[3] = {p[0], img.channels >= 3 ? p[1] : p[0], img.channels >= 3 ? p[2] : p[0]};
      std::copy(right[0], right[0] + L + 1, left[0]);
      std::copy(right[1], right[1] + L + 1, left[1]);
      multiples(cb[size_t(i) + 1], sb[size_t(i) + 1], right[0], right[1]);
      for (int c = 0; c < 3; ++c) R[0][c] += rgb[c] * width;
      for (int k = 1; k <= L; ++k) {
        const double ic = (right[1][k] - left[1][k]) / k, is = (left[0][k] - right[0][k]) / k;
        for (int c = 0; c < 3; ++c) {
          R[k][c] += rgb[c] * ic;
          S[k][c] += rgb[c] * is;
        }
      }
    }
    for (int a = 0; a < q; ++a) {
      const double theta = rowAngle * j + gt.node(a);
      const double y = std::cos(theta), r = std::sin(theta), weight = gt.weight(a) * r;
      for (int t = 0; t < M; ++t) shEvaluate(bands, r * cs[t], y, r * sn[t], &f[size_t(t) * nc]);
      for (int n = 0; n < nc; ++n) {
        // The Fourier coefficients of Y_n on this circle, and its integral against the row.
        double acc[3] = {0.0, 0.0, 0.0};
        for (int k = 0; k <= L; ++k) {
          double ak = 0.0, bk = 0.0;
          for (int t = 0; t < M; ++t) {
            // cos(k phi_t), sin(k phi_t) from the table: k t mod M.
            const int kt = int((int64_t(k) * t) % M);
            ak += f[size_t(t) * nc + n] * cs[kt];
            bk += f[size_t(t) * nc + n] * sn[kt];
          }
          ak *= (k == 0 ? 1.0 : 2.0) / M;
          bk *= 2.0 / M;
          for (int c = 0; c < 3; ++c) acc[c] += ak * R[k][c] + (k == 0 ? 0.0 : bk * S[k][c]);
        }
        for (int c = 0; c < 3; ++c) light.rgb[n][c] += weight * acc[c];
      }
    }
  }
  return light;
}

std::array<double, 3> evaluateLight(const ShLight& light, const double dir[3]) {
  double y[kMaxCoefficients];
  shEvaluate(light.bands, dir[0], dir[1], dir[2], y);
  std::array<double, 3> out{0, 0, 0};
  for (int n = 0; n < shCount(light.bands); ++n)
    for (int c = 0; c < 3; ++c) out[c] += light.rgb[n][c] * y[n];
  return out;
}

bool writeLight(const std::string& path, const ShLight& light, std::string* error) {
  json j;
  j["format"] = "prtbake-light";
  j["version"] = kLightVersion;
  j["generator"] = std::string("prtbake ") + PRTBAKE_VERSION;
  j["source"] = light.source;
  j["basis"] = {{"type", "real-sh"}, {"phase", "condon-shortley"}, {"index", "l*(l+1)+m"}, {"normalization", "orthonormal"}};
  j["frame"] = "world";
  j["up"] = "+y";
  j["quantity"] = "radiance";
  j["equirect"] = "u=0 and u=1: +x, u=1/4: +z, u=1/2: -x, u=3/4: -z; v=0 (top row): +y, v=1: -y";
  j["bands"] = light.bands;
  j["coefficients"] = shCount(light.bands);
  j["channels"] = 3;
  json rgb = json::array();
  for (const auto& c : light.rgb) rgb.push_back({c[0], c[1], c[2]});
  j["rgb"] = rgb;
  return writeFilesAtomically({FileContent(path, j.dump(2, ' ', false, json::error_handler_t::replace) + "\n")}, error);
}

bool readLight(const std::string& path, ShLight* out, std::string* error) {
  *out = ShLight();
  *error = inputFileProblem(path, "a light file");
  if (!error->empty()) return false;
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    *error = path + ": cannot open the file";
    return false;
  }
  try {
    const json j = json::parse(f);
    // Exact types and the values this version writes (json_read.h: no conversions, bands 3.5 is not 3).
    using namespace jsonread;
    if (!j.is_object()) throwInputError("not a prtbake-light file");
    oneOf(j, "", "format", {"prtbake-light"});
    if (integer(j, "", "version", 0, INT32_MAX) != kLightVersion) throwInputError("light version not supported");
    oneOf(j, "", "frame", {"world"});
    oneOf(j, "", "up", {"+y"});
    oneOf(j, "", "quantity", {"radiance"});
    const json& basis = field(j, "", "basis");
    oneOf(basis, "basis", "type", {"real-sh"});
    oneOf(basis, "basis", "phase", {"condon-shortley"});
    oneOf(basis, "basis", "index", {"l*(l+1)+m"});
    oneOf(basis, "basis", "normalization", {"orthonormal"});
    out->bands = int(integer(j, "", "bands", 1, kMaxBands));
    integer(j, "", "channels", 3, 3);
    integer(j, "", "coefficients", shCount(out->bands), shCount(out->bands));
    const json& rgb = field(j, "", "rgb");
    if (!rgb.is_array() || int(rgb.size()) != shCount(out->bands))
      throwInputError("rgb must hold bands^2 = " + std::to_string(shCount(out->bands)) + " coefficients");
    for (const json& c : rgb) {
      if (!c.is_array() || c.size() != 3 || !c[0].is_number() || !c[1].is_number() || !c[2].is_number())
        throwInputError("each rgb entry must be [r, g, b] numbers");
      out->rgb.push_back({c[0].get<double>(), c[1].get<double>(), c[2].get<double>()});
    }
    if (j.contains("source")) out->source = text(j, "", "source");
  } catch (const InputError& e) {
    *error = path + ": " + e.message;
    return false;
  } catch (const std::exception& e) {  // nlohmann's own (a parse error), bad_alloc
    *error = path + ": " + e.what();
    return false;
  }
  return true;
}

bool lightFromEnvironment(const std::string& envPath, int bands, ShLight* out, std::string* error) {
  if (bands < 1 || bands > kMaxBands) {
    *error = "bands must be between 1 and " + std::to_string(kMaxBands);
    return false;
  }
  Image img;
  if (!readImage(envPath, &img, error)) return false;
  *out = projectEquirect(img, bands);
  out->source = fileName(envPath);
  // Radiance is not negative, but resampling filters leave small negative lobes in real HDRIs (beside a
  // sun): projected as they are, and reported.
  size_t negative = 0;
  float lowest = 0.0f;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      for (int c = 0; c < std::min(img.channels, 3); ++c) {
        const float v = img.at(x, y)[c];
        if (v < 0.0f) {
          ++negative;
          lowest = std::min(lowest, v);
        }
      }
  if (negative)
    out->warnings.push_back(envPath + ": " + std::to_string(negative) + " negative pixel value(s), down to " + std::to_string(lowest) +
                            " (radiance is not negative: projected as they are)");
  return true;
}

std::string skyProblem(const SkySettings& s) {
  if (s.width < 4 || s.height < 2 || s.width > 16384 || s.height > 8192) return "--width and --height must be 4x2 to 16384x8192";
  if (!(s.sunElevationDeg >= -90 && s.sunElevationDeg <= 90)) return "--sun-elevation must be in [-90, 90] degrees";
  if (!(s.sunRadiusDeg > 0 && s.sunRadiusDeg < 45)) return "--sun-radius must be in (0, 45) degrees";
  // The image is float: radiance (glow included) must stay far inside its range (1e30 < 3.4e38).
  if (!(s.sunRadiance >= 0) || !(s.sunRadiance <= 1e30)) return "--sun-radiance must be in [0, 1e30]";
  if (!std::isfinite(s.sunAzimuthDeg)) return "--sun-azimuth must be finite";
  return {};
}

Image makeSky(const SkySettings& s) {
  Image img(s.width, s.height, 3);
  const double el = s.sunElevationDeg * kPi / 180, az = s.sunAzimuthDeg * kPi / 180;
  const double sun[3] = {std::cos(el) * std::cos(az), std::sin(el), std::cos(el) * std::sin(az)};
  const double cosRadius = std::cos(s.sunRadiusDeg * kPi / 180);
  // Supersample 4x4 per pixel so the sun disk's edge is antialiased.
  constexpr int ss = 4;
  for (int j = 0; j < s.height; ++j)
    for (int i = 0; i < s.width; ++i) {
      double acc[3] = {0, 0, 0};
      for (int a = 0; a < ss; ++a)
        for (int b = 0; b < ss; ++b) {
          double d[3];
          equirectDirection((i + (b + 0.5) / ss) / s.width, (j + (a + 0.5) / ss) / s.height, d);
          double c[3];
          if (d[1] >= 0.0) {
            const double t = std::sqrt(d[1]);
            for (int k = 0; k < 3; ++k) c[k] = s.horizon[k] + (s.zenith[k] - s.horizon[k]) * t;
          } else {
            for (int k = 0; k < 3; ++k) c[k] = s.ground[k];
          }
          const double cs = d[0] * sun[0] + d[1] * sun[1] + d[2] * sun[2];
          if (d[1] >= 0.0) {
            // A soft glow around the sun: a narrow power lobe, warm.
            const double glow = 0.6 * std::pow(std::max(0.0, cs), 64.0);
            c[0] += glow * 1.0;
            c[1] += glow * 0.85;
            c[2] += glow * 0.6;
            if (cs >= cosRadius)
              for (double& v : c) v += s.sunRadiance;
          }
          for (int k = 0; k < 3; ++k) acc[k] += c[k];
        }
      float* p = img.at(i, j);
      for (int k = 0; k < 3; ++k) p[k] = float(acc[k] / (ss * ss));
    }
  return img;
}

}  // namespace prt

// light.cpp - see light.h.
#include "prt/light.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "prt/output.h"
#include "prt/sampling.h"
#include "prt/sh.h"

namespace prt {

namespace {
constexpr double kPi = 3.14159265358979323846;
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
  constexpr int q = 4;  // Gauss-Legendre points per pixel and dimension (see light.h)
  // Column nodes: cos and sin of phi, and the weights, for every column.
  std::vector<double> cphi(size_t(w) * q), sphi(size_t(w) * q), wphi(size_t(w) * q);
  for (int i = 0; i < w; ++i) {
    const GaussLegendre g(q, 2.0 * kPi * i / w, 2.0 * kPi * (i + 1) / w);
    for (int k = 0; k < q; ++k) {
      cphi[size_t(i) * q + k] = std::cos(g.node(k));
      sphi[size_t(i) * q + k] = std::sin(g.node(k));
      wphi[size_t(i) * q + k] = g.weight(k);
    }
  }
  double y[kMaxCoefficients];
  std::vector<std::array<double, 3>> row(nc);
  for (int j = 0; j < h; ++j) {
    const double zTop = std::cos(kPi * j / h), zBottom = std::cos(kPi * (j + 1) / h);
    const GaussLegendre gz(q, zBottom, zTop);
    std::fill(row.begin(), row.end(), std::array<double, 3>{0.0, 0.0, 0.0});
    for (int i = 0; i < w; ++i) {
      const float* p = img.at(i, j);
      const double r = p[0], g = img.channels >= 3 ? p[1] : p[0], b = img.channels >= 3 ? p[2] : p[0];
      for (int a = 0; a < q; ++a) {
        const double cz = gz.node(a), s = std::sqrt(std::max(0.0, 1.0 - cz * cz));
        for (int k = 0; k < q; ++k) {
          const size_t c = size_t(i) * q + k;
          const double wt = gz.weight(a) * wphi[c];
          shEvaluate(bands, s * cphi[c], cz, s * sphi[c], y);
          for (int n = 0; n < nc; ++n) {
            const double f = wt * y[n];
            row[n][0] += f * r;
            row[n][1] += f * g;
            row[n][2] += f * b;
          }
        }
      }
    }
    for (int n = 0; n < nc; ++n)
      for (int c = 0; c < 3; ++c) light.rgb[n][c] += row[n][c];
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
  return writeFilesAtomically({FileContent(path, j.dump(2) + "\n")}, error);
}

bool readLight(const std::string& path, ShLight* out, std::string* error) {
  *out = ShLight();
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    *error = path + ": cannot open the file";
    return false;
  }
  try {
    const json j = json::parse(f);
    if (j.value("format", "") != "prtbake-light") throw std::runtime_error("not a prtbake-light file");
    if (j.at("version").get<int>() != kLightVersion) throw std::runtime_error("light version not supported");
    if (j.at("frame").get<std::string>() != "world") throw std::runtime_error("frame must be world");
    out->bands = j.at("bands").get<int>();
    if (out->bands < 1 || out->bands > kMaxBands) throw std::runtime_error("bands must be 1 to " + std::to_string(kMaxBands));
    if (j.at("channels").get<int>() != 3) throw std::runtime_error("channels must be 3");
    const json& rgb = j.at("rgb");
    if (!rgb.is_array() || int(rgb.size()) != shCount(out->bands) || j.at("coefficients").get<int>() != shCount(out->bands))
      throw std::runtime_error("rgb must hold bands^2 = " + std::to_string(shCount(out->bands)) + " coefficients");
    for (const json& c : rgb) {
      if (!c.is_array() || c.size() != 3) throw std::runtime_error("each rgb entry must be [r, g, b]");
      std::array<double, 3> v{c[0].get<double>(), c[1].get<double>(), c[2].get<double>()};
      for (double x : v)
        if (!std::isfinite(x)) throw std::runtime_error("non-finite coefficient");
      out->rgb.push_back(v);
    }
    out->source = j.value("source", "");
  } catch (const std::exception& e) {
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
  out->source = std::filesystem::path(envPath).filename().string();
  return true;
}

std::string validateSky(const SkySettings& s) {
  if (s.width < 4 || s.height < 2 || s.width > 16384 || s.height > 8192) return "sky size must be 4x2 to 16384x8192";
  if (!(s.sunElevationDeg >= -90 && s.sunElevationDeg <= 90)) return "sun elevation must be in [-90, 90] degrees";
  if (!(s.sunRadiusDeg > 0 && s.sunRadiusDeg < 45)) return "sun radius must be in (0, 45) degrees";
  // The image is float: radiance (glow included) must stay far inside its range (1e30 < 3.4e38).
  if (!(s.sunRadiance >= 0) || !(s.sunRadiance <= 1e30)) return "sun radiance must be in [0, 1e30]";
  if (!std::isfinite(s.sunAzimuthDeg)) return "sun azimuth must be finite";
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

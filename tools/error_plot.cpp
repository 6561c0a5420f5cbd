// prtbake-error-plot: the projection error against the band count, for the standard, optimal and
// regularised optimal projections, on the given scenes (the bundled assets by default). Writes a PNG plot
// (two panels: relative hemisphere L2 error, and RMS coefficient norm, both against bands 1..8) and a CSV
// with every number. The error of a projection is the mean over the scenes of each scene's overall
// relative error (projection_error.h).
//
//   build/prtbake-error-plot -o assets/readme/error_vs_bands.png [--samples 1024] [scene.glb ...]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "prt/gltf/gltf_loader.h"
#include "prt/scene/image.h"
#include "prt/files/output.h"
#include "prt/bake/projection_error.h"
#include "prt/scene/paths.h"

namespace {

struct Series {
  std::string name;
  float rgb[3];
  std::vector<double> error, norm;  // per band count (index bands - 1)
};

void disc(prt::Image& img, double cx, double cy, double r, const float rgb[3]) {
  for (int y = int(cy - r - 1); y <= int(cy + r + 1); ++y)
    for (int x = int(cx - r - 1); x <= int(cx + r + 1); ++x) {
      if (x < 0 || y < 0 || x >= img.width || y >= img.height) continue;
      const double d = std::hypot(x + 0.5 - cx, y + 0.5 - cy);
      const double a = std::min(1.0, std::max(0.0, r + 0.5 - d));
      float* p = img.at(x, y);
      for (int c = 0; c < 3; ++c) p[c] = float(p[c] * (1 - a) + rgb[c] * a);
    }
}

void line(prt::Image& img, double x0, double y0, double x1, double y1, double r, const float rgb[3]) {
  const int n = int(std::hypot(x1 - x0, y1 - y0) * 2) + 1;
  for (int i = 0; i <= n; ++i) disc(img, x0 + (x1 - x0) * i / n, y0 + (y1 - y0) * i / n, r, rgb);
}

struct Panel {
  int x, y, w, h;  // plot area in pixels
  double ylo, yhi;
  bool logY;
  double px(double bands) const { return x + (bands - 1) / 7.0 * w; }
  double py(double v) const {
    const double t = logY ? (std::log10(v) - std::log10(ylo)) / (std::log10(yhi) - std::log10(ylo)) : (v - ylo) / (yhi - ylo);
    return y + h - t * h;
  }
};

void drawPanel(prt::Image& img, const Panel& p, const std::vector<Series>& series, bool norm, const std::string& title,
               const std::vector<double>& ticks) {
  const float grey[3] = {0.8f, 0.8f, 0.8f}, black[3] = {0.1f, 0.1f, 0.1f};
  for (double t : ticks) {
    line(img, p.x, p.py(t), p.x + p.w, p.py(t), 0.4, grey);
    const std::string label = p.logY ? prt::formatted("%g", t) : prt::formatted("%.2f", t);
    prt::drawText(img, p.x - 8 - 8 * int(label.size()), int(p.py(t)) - 9, label, 13, black);
  }
  for (int b = 1; b <= 8; ++b) {
    line(img, p.px(b), p.y + p.h, p.px(b), p.y + p.h + 5, 0.6, black);
    prt::drawText(img, int(p.px(b)) - 4, p.y + p.h + 6, std::to_string(b), 13, black);
  }
  line(img, p.x, p.y + p.h, p.x + p.w, p.y + p.h, 0.7, black);
  line(img, p.x, p.y, p.x, p.y + p.h, 0.7, black);
  prt::drawText(img, p.x, p.y - 26, title, 15, black);
  prt::drawText(img, p.x + p.w / 2 - 20, p.y + p.h + 24, "bands", 13, black);
  for (const Series& s : series) {
    const std::vector<double>& v = norm ? s.norm : s.error;
    for (size_t i = 0; i < v.size(); ++i) {
      const double yv = std::min(std::max(v[i], p.ylo), p.yhi);
      if (i > 0) {
        const double yp = std::min(std::max(v[i - 1], p.ylo), p.yhi);
        line(img, p.px(double(i)), p.py(yp), p.px(double(i + 1)), p.py(yv), 1.2, s.rgb);
      }
      disc(img, p.px(double(i + 1)), p.py(yv), 3.0, s.rgb);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string output = "error_vs_bands.png";
  int samples = 1024;
  std::vector<std::string> scenes;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-o" && i + 1 < argc)
      output = argv[++i];
    else if (a == "--samples" && i + 1 < argc)
      samples = std::atoi(argv[++i]);
    else
      scenes.push_back(a);
  }
  if (scenes.empty()) {
    std::fprintf(stderr, "usage: prtbake-error-plot -o OUT.png [--samples N] scene.glb ...\n");
    return 2;
  }
  const double lambdas[2] = {1e-3, 1e-2};
  std::vector<Series> series = {{"standard", {0.85f, 0.35f, 0.1f}, {}, {}},
                                {"optimal", {0.1f, 0.35f, 0.8f}, {}, {}},
                                {"regularised, lambda = 0.001", {0.2f, 0.65f, 0.3f}, {}, {}},
                                {"regularised, lambda = 0.01", {0.6f, 0.3f, 0.7f}, {}, {}}};
  const std::string csvPath = std::filesystem::path(output).replace_extension(".csv").string();
  std::string csv =
      "scene,bands,samples,lambda,standard_error,optimal_error,regularized_error,standard_norm,optimal_norm,regularized_norm\n";
  std::vector<prt::Scene> loaded(scenes.size());
  for (size_t s = 0; s < scenes.size(); ++s) {
    std::string err;
    if (!prt::loadGltf(scenes[s], prt::LoadOptions(), &loaded[s], &err)) {
      std::fprintf(stderr, "prtbake-error-plot: error: %s\n", err.c_str());
      return 1;
    }
  }
  for (int bands = 1; bands <= 8; ++bands) {
    double acc[4][2] = {};
    for (size_t s = 0; s < scenes.size(); ++s)
      for (int li = 0; li < 2; ++li) {
        prt::BakeSettings bs;
        bs.bands = bands;
        bs.samples = samples;
        prt::ProjectionErrorResult r;
        std::string err;
        if (!prt::computeProjectionError(loaded[s], bs, lambdas[li], &r, &err)) {
          std::fprintf(stderr, "prtbake-error-plot: error: %s: %s\n", scenes[s].c_str(), err.c_str());
          return 1;
        }
        const prt::ErrorSummary& e = r.overall;
        if (li == 0) {
          acc[0][0] += e.standard;
          acc[0][1] += e.normStandard;
          acc[1][0] += e.optimal;
          acc[1][1] += e.normOptimal;
        }
        acc[2 + li][0] += e.regularized;
        acc[2 + li][1] += e.normRegularized;
        csv += prt::formatted("%s,%d,%d,%g,%.6f,%.6f,%.6f,%.6g,%.6g,%.6g\n", prt::fileName(scenes[s]).c_str(), bands, samples, lambdas[li],
                              e.standard, e.optimal, e.regularized, e.normStandard, e.normOptimal, e.normRegularized);
      }
    for (int k = 0; k < 4; ++k) {
      series[k].error.push_back(acc[k][0] / double(scenes.size()));
      series[k].norm.push_back(acc[k][1] / double(scenes.size()));
    }
    std::fprintf(stderr, "bands %d: error std %.4f opt %.4f reg %.4f %.4f | norm std %.3g opt %.3g reg %.3g %.3g\n", bands,
                 series[0].error.back(), series[1].error.back(), series[2].error.back(), series[3].error.back(), series[0].norm.back(),
                 series[1].norm.back(), series[2].norm.back(), series[3].norm.back());
  }

  prt::Image img(960, 400, 3);  // white background
  std::fill(img.pixels.begin(), img.pixels.end(), 1.0f);
  double emax = 0;
  for (const Series& s : series)
    for (double e : s.error) emax = std::max(emax, e);
  emax = std::ceil(emax * 10) / 10;
  std::vector<double> eticks;
  for (double t = 0; t <= emax + 1e-9; t += 0.1) eticks.push_back(t);
  drawPanel(img, Panel{70, 60, 380, 250, 0.0, emax, false}, series, false, "relative hemisphere L2 error |T - c.Y| / |T|", eticks);
  double nmax = 1;
  for (const Series& s : series)
    for (double n : s.norm) nmax = std::max(nmax, n);
  std::vector<double> nticks;
  for (double t = 0.1; t <= nmax * 10; t *= 10) nticks.push_back(t);
  drawPanel(img, Panel{560, 60, 380, 250, 0.1, nticks.back(), true}, series, true, "RMS coefficient norm |c| (log)", nticks);
  const float black[3] = {0.1f, 0.1f, 0.1f};
  for (size_t k = 0; k < series.size(); ++k) {
    const int x = 70 + int(k) * 220, y = 372;
    line(img, x, y, x + 24, y, 1.2, series[k].rgb);
    disc(img, x + 12, y, 3.0, series[k].rgb);
    prt::drawText(img, x + 30, y - 10, series[k].name, 13, black);
  }
  prt::drawText(
      img, 70, 2,
      prt::formatted("standard vs optimal vs regularised projection: mean over %zu scenes, %d samples per vertex", scenes.size(), samples),
      14, black);
  std::string err;
  if (!prt::writeImage(output, img, &err) || !prt::writeFilesAtomically({prt::FileContent(csvPath, csv)}, &err)) {
    std::fprintf(stderr, "prtbake-error-plot: error: %s\n", err.c_str());
    return 1;
  }
  std::fprintf(stderr, "-> %s, %s\n", output.c_str(), csvPath.c_str());
  return 0;
}

// texture.cpp - see texture.h.
#include "prt/scene/texture.h"

#include <cassert>
#include <cmath>

namespace prt {

double srgbToLinear(double e) { return e <= 0.04045 ? e / 12.92 : std::pow((e + 0.055) / 1.055, 2.4); }

namespace {
// Texel index i (any integer) mapped into [0, n) by the wrap mode.
int wrapIndex(long long i, int n, Wrap w) {
  switch (w) {
    case Wrap::ClampToEdge:
      return int(i < 0 ? 0 : (i >= n ? n - 1 : i));
    case Wrap::MirroredRepeat: {
      const long long period = 2LL * n;
      long long m = i % period;
      if (m < 0) m += period;
      return int(m < n ? m : period - 1 - m);
    }
    case Wrap::Repeat:
    default: {
      long long m = i % n;
      if (m < 0) m += n;
      return int(m);
    }
  }
}
// A coordinate far outside [0, 1] (a transform's large offset) is brought near it first, so that the texel
// index stays exact in a float; the wrap modes are periodic (period 1 or 2), clamping is not.
float reduce(float t, Wrap w) {
  if (!std::isfinite(t)) return 0.0f;
  if (w == Wrap::ClampToEdge) return t < -1.0f ? -1.0f : (t > 2.0f ? 2.0f : t);
  const float period = w == Wrap::MirroredRepeat ? 2.0f : 1.0f;
  return t - period * std::floor(t / period);
}
}  // namespace

void sampleTexture(const TextureImage& img, Wrap wrapS, Wrap wrapT, float u, float v, float out[4]) {
  assert(img.width > 0 && img.height > 0 && img.rgba.size() == size_t(img.width) * size_t(img.height) * 4);
  const double x = double(reduce(u, wrapS)) * img.width - 0.5, y = double(reduce(v, wrapT)) * img.height - 0.5;
  const double fx = std::floor(x), fy = std::floor(y);
  const double ax = x - fx, ay = y - fy;
  const int x0 = wrapIndex((long long)fx, img.width, wrapS), x1 = wrapIndex((long long)fx + 1, img.width, wrapS);
  const int y0 = wrapIndex((long long)fy, img.height, wrapT), y1 = wrapIndex((long long)fy + 1, img.height, wrapT);
  const float* p00 = &img.rgba[(size_t(y0) * img.width + x0) * 4];
  const float* p10 = &img.rgba[(size_t(y0) * img.width + x1) * 4];
  const float* p01 = &img.rgba[(size_t(y1) * img.width + x0) * 4];
  const float* p11 = &img.rgba[(size_t(y1) * img.width + x1) * 4];
  for (int c = 0; c < 4; ++c) {
    const double top = p00[c] + ax * (p10[c] - p00[c]);
    const double bottom = p01[c] + ax * (p11[c] - p01[c]);
    out[c] = float(top + ay * (bottom - top));
  }
}

}  // namespace prt

// probe_light.cpp - see probe_light.h.
#include "prt/shade/probe_light.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "prt/math/sh.h"

namespace prt {

void lightProbes(const ProbeResult& p, const ShLight& light, LitProbes* out) {
  const size_t ni = size_t(p.bands * p.bands), nj = size_t(p.lightBands * p.lightBands);
  const size_t shared = std::min(nj, light.rgb.size());
  out->bands = p.bands;
  out->probes = p.probes;
  out->rgb.assign(p.probes * ni * 3, 0.0f);
  for (size_t k = 0; k < p.probes; ++k)
    for (size_t c = 0; c < 3; ++c) {
      const float* t = &p.matrices[(k * size_t(p.channels) + (p.channels == 3 ? c : 0)) * ni * nj];
      for (size_t i = 0; i < ni; ++i) {
        double sum = 0.0;
        for (size_t j = 0; j < shared; ++j) sum += double(t[i * nj + j]) * light.rgb[j][c];
        out->rgb[(k * ni + i) * 3 + c] = float(sum);
      }
    }
}

ProbeVolume probeVolume(const ProbeGrid& g) {
  ProbeVolume v;
  double widest = 0.0;
  for (size_t a = 0; a < 3; ++a) {
    const double span = g.hi[a] - g.lo[a];
    v.cell[a] = g.n[a] > 1 ? span / (g.n[a] - 1) : span;
    widest = std::max(widest, v.cell[a]);
  }
  for (size_t a = 0; a < 3; ++a) {
    if (!(v.cell[a] > 0)) v.cell[a] = widest > 0 ? widest : 1.0;
    const double centre = 0.5 * (g.lo[a] + g.hi[a]), half = 0.5 * (g.hi[a] - g.lo[a]);
    // n probes at cell centres: the box is the span plus half a cell each side (one probe: the cell itself).
    const double extent = g.n[a] > 1 ? half + 0.5 * v.cell[a] : 0.5 * v.cell[a];
    v.min[a] = centre - extent;
    v.max[a] = centre + extent;
  }
  return v;
}

std::array<double, 3> probeIrradiance(const ProbeGrid& g, const ProbeVolume& v, const LitProbes& lit, const Vec3d& p, const Vec3d& n) {
  assert(lit.probes == size_t(g.n[0]) * size_t(g.n[1]) * size_t(g.n[2]));
  std::array<double, 3> q;
  for (size_t a = 0; a < 3; ++a) {
    q[a] = p[int(a)] + 0.5 * v.cell[a] * n[int(a)];
    const double margin = 0.01 * v.cell[a];
    if (!(q[a] >= v.min[a] - margin && q[a] <= v.max[a] + margin)) return {0.0, 0.0, 0.0};
  }
  const int bands = std::min(lit.bands, kMaxBands);
  const size_t count = size_t(bands * bands);
  double y[kMaxBands * kMaxBands];
  shEvaluate(bands, n.x, n.y, n.z, y);
  double weight[kMaxBands * kMaxBands];
  for (int l = 0; l < bands; ++l)
    for (int m = -l; m <= l; ++m) weight[shIndex(l, m)] = std::sqrt(4 * kPi / (2 * l + 1)) * clampedCosineZonal(l) * y[shIndex(l, m)];
  const ProbeStencil st = probeStencil(g, q);
  std::array<double, 3> e{0.0, 0.0, 0.0};
  for (size_t corner = 0; corner < 8; ++corner) {
    if (st.weight[corner] == 0.0) continue;
    const float* rgb = &lit.rgb[st.probe[corner] * count * 3];
    for (size_t i = 0; i < count; ++i)
      for (size_t c = 0; c < 3; ++c) e[c] += st.weight[corner] * weight[i] * double(rgb[3 * i + c]);
  }
  for (double& x : e) x = std::max(x, 0.0);
  return e;
}

}  // namespace prt

// lightmap.cpp - see lightmap.h: the UV-space side of lightmaps (coverage, checks, filtering, gutters).
#include "prt/bake/lightmap.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "prt/math/sampling.h"
#include "prt/math/sh.h"
#include "prt/scene/paths.h"

namespace prt {

namespace {

struct P2 {
  double x, y;
};
double cross(const P2& o, const P2& a, const P2& b) { return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x); }

// Sutherland-Hodgman: the part of the convex polygon poly on the inner side of the triangle tri (either
// orientation).
std::vector<P2> clipByTriangle(std::vector<P2> poly, const P2 tri[3]) {
  const double orient = cross(tri[0], tri[1], tri[2]) > 0 ? 1.0 : -1.0;
  for (int e = 0; e < 3 && !poly.empty(); ++e) {
    const P2 &a = tri[e], &b = tri[(e + 1) % 3];
    std::vector<P2> out;
    for (size_t i = 0; i < poly.size(); ++i) {
      const P2 &p = poly[i], &q = poly[(i + 1) % poly.size()];
      const double dp = orient * cross(a, b, p), dq = orient * cross(a, b, q);
      if (dp >= 0) out.push_back(p);
      if ((dp >= 0) != (dq >= 0)) {
        const double t = dp / (dp - dq);
        out.push_back({p.x + t * (q.x - p.x), p.y + t * (q.y - p.y)});
      }
    }
    poly.swap(out);
  }
  return poly;
}

// Area and centroid of a simple polygon (shoelace).
double polygonArea(const std::vector<P2>& poly, P2* centroid) {
  double a = 0, cx = 0, cy = 0;
  for (size_t i = 0; i < poly.size(); ++i) {
    const P2 &p = poly[i], &q = poly[(i + 1) % poly.size()];
    const double c = p.x * q.y - q.x * p.y;
    a += c;
    cx += (p.x + q.x) * c;
    cy += (p.y + q.y) * c;
  }
  if (centroid && std::abs(a) > 0) *centroid = {cx / (3 * a), cy / (3 * a)};
  return 0.5 * std::abs(a);
}

// The triangle's UVs scaled to (sx, sy).
void uvTriangle(const Primitive& prim, int uvSet, size_t t, double sx, double sy, P2 out[3]) {
  for (int k = 0; k < 3; ++k) {
    const Vec2f& uv = prim.texcoords[uvSet][prim.triangles[3 * t + size_t(k)]];
    out[k] = {double(uv[0]) * sx, double(uv[1]) * sy};
  }
}

}  // namespace

TexelCoverage coverTexels(const Primitive& prim, int uvSet, int width, int height) {
  TexelCoverage c;
  c.width = width;
  c.height = height;
  c.texels.assign(size_t(width) * size_t(height), TexelPoint());
  const size_t nt = prim.triangles.size() / 3;
  if (prim.texcoords[uvSet].size() != prim.positions.size()) return c;
  for (size_t t = 0; t < nt; ++t) {
    P2 tri[3];
    uvTriangle(prim, uvSet, t, width, height, tri);
    const double area2 = cross(tri[0], tri[1], tri[2]);
    if (!(std::abs(area2) > 1e-12)) {
      ++c.zeroAreaTriangles;
      continue;
    }
    const double lo[2] = {std::min({tri[0].x, tri[1].x, tri[2].x}), std::min({tri[0].y, tri[1].y, tri[2].y})};
    const double hi[2] = {std::max({tri[0].x, tri[1].x, tri[2].x}), std::max({tri[0].y, tri[1].y, tri[2].y})};
    const int x0 = std::max(0, int(std::floor(lo[0]))), x1 = std::min(width - 1, int(std::floor(hi[0])));
    const int y0 = std::max(0, int(std::floor(lo[1]))), y1 = std::min(height - 1, int(std::floor(hi[1])));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const std::vector<P2> square{{double(x), double(y)}, {x + 1.0, double(y)}, {x + 1.0, y + 1.0}, {double(x), y + 1.0}};
        P2 g{0, 0};
        const double a = polygonArea(clipByTriangle(square, tri), &g);
        TexelPoint& tp = c.texels[size_t(y) * size_t(width) + size_t(x)];
        if (!(a > 1e-9) || a <= tp.coverage) continue;
        // Barycentrics of the centroid g in the UV triangle.
        const double w1 = cross(tri[0], g, tri[2]) / cross(tri[0], tri[1], tri[2]);
        const double w2 = cross(tri[0], tri[1], g) / cross(tri[0], tri[1], tri[2]);
        const double w0 = 1.0 - w1 - w2;
        tp.triangle = int32_t(t);
        tp.w = {std::max(0.0, w0), std::max(0.0, w1), std::max(0.0, w2)};
        const double sum = tp.w[0] + tp.w[1] + tp.w[2];
        for (double& wk : tp.w) wk /= sum;
        tp.coverage = a;
      }
  }
  for (const TexelPoint& tp : c.texels) c.covered += tp.triangle >= 0 ? 1 : 0;
  return c;
}

std::vector<SurfaceSample> texelStratifiedPoints(const Scene& scene, size_t instance, int uvSet, int width, int height, int perTexel,
                                                 uint64_t seed) {
  const Instance& inst = scene.instances[instance];
  const Primitive& prim = scene.primitives[size_t(inst.primitive)];
  std::vector<SurfaceSample> out;
  if (prim.texcoords[uvSet].size() != prim.positions.size()) return out;
  int gy = int(std::floor(std::sqrt(double(perTexel))));  // a gx x gy grid of gx gy = perTexel cells
  while (perTexel % gy) --gy;
  const int gx = perTexel / gy;
  for (size_t t = 0; 3 * t + 2 < prim.triangles.size(); ++t) {
    P2 tri[3];
    uvTriangle(prim, uvSet, t, width, height, tri);
    const double area2 = cross(tri[0], tri[1], tri[2]);
    if (!(std::abs(area2) > 1e-12)) continue;
    Vec3d p[3];
    for (int k = 0; k < 3; ++k) p[k] = inst.world.transformPoint(Vec3d(prim.positions[prim.triangles[3 * t + size_t(k)]]));
    // A cell's share of the surface: its texel-space area 1/perTexel, times world area per texel-space area.
    const double weight = 0.5 * glm::length(glm::cross(p[1] - p[0], p[2] - p[0])) / (0.5 * std::abs(area2)) / perTexel;
    const int x0 = std::max(0, int(std::floor(std::min({tri[0].x, tri[1].x, tri[2].x})))),
              x1 = std::min(width - 1, int(std::floor(std::max({tri[0].x, tri[1].x, tri[2].x}))));
    const int y0 = std::max(0, int(std::floor(std::min({tri[0].y, tri[1].y, tri[2].y})))),
              y1 = std::min(height - 1, int(std::floor(std::max({tri[0].y, tri[1].y, tri[2].y}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x)
        for (int k = 0; k < perTexel; ++k) {
          const uint64_t h = hashCombine(hashCombine(seed, uint64_t(y) * uint64_t(width) + uint64_t(x)), uint64_t(k));
          const P2 q{x + ((k % gx) + hashToUnit(h)) / gx, y + ((k / gx) + hashToUnit(hashCombine(h, 1))) / gy};
          const double w1 = cross(tri[0], q, tri[2]) / area2, w2 = cross(tri[0], tri[1], q) / area2, w0 = 1.0 - w1 - w2;
          if (w0 < 0 || w1 < 0 || w2 < 0) continue;
          out.push_back({uint32_t(t), {w0, w1, w2}, weight});
        }
  }
  return out;
}

double uvOverlapArea(const Primitive& prim, int uvSet, int* triangleA, int* triangleB, bool* partial, double stopAbove) {
  *triangleA = *triangleB = -1;
  if (partial) *partial = false;
  const size_t nt = prim.triangles.size() / 3;
  if (prim.texcoords[uvSet].size() != prim.positions.size() || nt < 2) return 0.0;
  // Triangles bucketed by the cells of a G x G grid their UV bounds touch; a pair is measured in the cell of
  // the lower corner of their bounds' intersection only, so once. G about sqrt(triangles), made coarser while
  // the buckets would hold more than 4 entries a triangle (large triangles, or UVs tiled over the square).
  std::vector<std::array<double, 4>> box(nt);
  std::vector<double> area(nt, 0.0);
  for (size_t t = 0; t < nt; ++t) {
    P2 tri[3];
    uvTriangle(prim, uvSet, t, 1.0, 1.0, tri);
    area[t] = 0.5 * std::abs(cross(tri[0], tri[1], tri[2]));
    box[t] = {std::min({tri[0].x, tri[1].x, tri[2].x}), std::min({tri[0].y, tri[1].y, tri[2].y}), std::max({tri[0].x, tri[1].x, tri[2].x}),
              std::max({tri[0].y, tri[1].y, tri[2].y})};
  }
  int g = std::min(1024, std::max(1, int(std::ceil(std::sqrt(double(nt))))));
  const auto cellOf = [](double v, int n) { return std::min(n - 1, std::max(0, int(std::floor(v * n)))); };
  const auto entries = [&](int n) {
    uint64_t e = 0;
    for (size_t t = 0; t < nt; ++t)
      if (area[t] > 0)
        e += uint64_t(cellOf(box[t][2], n) - cellOf(box[t][0], n) + 1) * uint64_t(cellOf(box[t][3], n) - cellOf(box[t][1], n) + 1);
    return e;
  };
  while (g > 1 && entries(g) > 4 * uint64_t(nt) + 1024) g /= 2;
  const auto cell = [&](double v) { return cellOf(v, g); };
  std::vector<std::vector<uint32_t>> cells(size_t(g) * size_t(g));
  for (size_t t = 0; t < nt; ++t) {
    if (!(area[t] > 0)) continue;
    for (int y = cell(box[t][1]); y <= cell(box[t][3]); ++y)
      for (int x = cell(box[t][0]); x <= cell(box[t][2]); ++x) cells[size_t(y) * size_t(g) + size_t(x)].push_back(uint32_t(t));
  }
  double total = 0.0;
  uint64_t tests = 0;
  for (size_t ci = 0; ci < cells.size(); ++ci) {
    const std::vector<uint32_t>& list = cells[ci];
    for (size_t i = 0; i < list.size(); ++i)
      for (size_t j = i + 1; j < list.size(); ++j) {
        if (++tests > (uint64_t(1) << 28)) {  // measured enough (UVs piled up): report what was found
          if (partial) *partial = true;
          return total;
        }
        const std::array<double, 4>&a = box[list[i]], &b = box[list[j]];
        const double lx = std::max(a[0], b[0]), ly = std::max(a[1], b[1]);
        if (lx > std::min(a[2], b[2]) || ly > std::min(a[3], b[3])) continue;
        if (size_t(cell(ly)) * size_t(g) + size_t(cell(lx)) != ci) continue;
        P2 ta[3], tb[3];
        uvTriangle(prim, uvSet, list[i], 1.0, 1.0, ta);
        uvTriangle(prim, uvSet, list[j], 1.0, 1.0, tb);
        const double o = polygonArea(clipByTriangle({ta[0], ta[1], ta[2]}, tb), nullptr);
        if (!(o > 1e-6 * std::min(area[list[i]], area[list[j]]))) continue;  // a shared edge, up to rounding
        total += o;
        if (*triangleA < 0) {
          *triangleA = int(list[i]);
          *triangleB = int(list[j]);
        }
        if (total > stopAbove) {  // enough to refuse: the rest is not measured
          if (partial) *partial = true;
          return total;
        }
      }
  }
  return total;
}

std::string uvProblem(const Primitive& prim, int uvSet, int width, int height, const std::string& who, std::string* warning) {
  const std::string set = "TEXCOORD_" + std::to_string(uvSet);
  if (prim.texcoords[uvSet].size() != prim.positions.size())
    return who + ": has no " + set + " for the lightmap (lightmaps need a UV set without overlaps: " + set +
           " from an unwrapper such as xatlas or Blender's lightmap pack" + (uvSet == 1 ? "; --lightmap-uv 0 uses TEXCOORD_0" : "") + ")";
  size_t outside = 0;
  int first = -1;
  std::vector<uint8_t> used(prim.positions.size(), 0);  // vertices on no triangle are never looked up
  for (uint32_t v : prim.triangles) used[v] = 1;
  for (size_t v = 0; v < prim.texcoords[uvSet].size(); ++v) {
    if (!used[v]) continue;
    const Vec2f& uv = prim.texcoords[uvSet][v];
    if (uv[0] >= -1e-6f && uv[0] <= 1.0f + 1e-6f && uv[1] >= -1e-6f && uv[1] <= 1.0f + 1e-6f) continue;
    if (first < 0) first = int(v);
    ++outside;
  }
  if (outside > 0) {
    const Vec2f& uv = prim.texcoords[uvSet][size_t(first)];
    return who + ": " + std::to_string(outside) + " " + set + " coordinate(s) lie outside [0, 1] (vertex " + std::to_string(first) + ": (" +
           formatted("%g", uv[0]) + ", " + formatted("%g", uv[1]) + ")); a lightmap needs every triangle inside the texture";
  }
  size_t flat = 0;  // triangles without area in UV space: no texel is theirs
  for (size_t t = 0; t < prim.triangles.size() / 3; ++t) {
    P2 tri[3];
    uvTriangle(prim, uvSet, t, width, height, tri);
    flat += std::abs(cross(tri[0], tri[1], tri[2])) > 1e-12 ? 0 : 1;
  }
  if (flat > 0 && warning)
    *warning = who + ": " + std::to_string(flat) + " of its " + std::to_string(prim.triangles.size() / 3) + " triangles have no area in " +
               set + ": no texel is theirs, and a lookup there reads their neighbours'";
  int a = -1, b = -1;
  bool partial = false;
  // Measured exactly up to 100 x the tolerance; beyond, the message says "at least".
  const double overlap = uvOverlapArea(prim, uvSet, &a, &b, &partial, 100.0 * kUvOverlapTolerance / (double(width) * double(height)));
  if (a < 0) return {};
  double uvArea = 0.0;
  for (size_t t = 0; t < prim.triangles.size() / 3; ++t) {
    P2 tri[3];
    uvTriangle(prim, uvSet, t, 1.0, 1.0, tri);
    uvArea += 0.5 * std::abs(cross(tri[0], tri[1], tri[2]));
  }
  const double texels = overlap * double(width) * double(height);
  const std::string measured = (partial ? "at least " : "") + formatted("%.4g", texels) + " texels at " + std::to_string(width) + "x" +
                               std::to_string(height) + ", " + formatted("%.3g", 100.0 * overlap / std::max(uvArea, 1e-300)) +
                               "% of the UV area; e.g. triangles " + std::to_string(a) + " and " + std::to_string(b);
  if (texels <= kUvOverlapTolerance) {
    if (warning)
      *warning += (warning->empty() ? "" : "; ") + who + ": triangles overlap in " + set + " by " + measured +
                  ", within the tolerance of " + formatted("%g", kUvOverlapTolerance) + " texel: baked, the texels there shared";
    return {};
  }
  return who + ": triangles overlap in " + set + " (" + measured + "): they would share texels; a lightmap needs a unique UV set";
}

BilinearStencil bilinearStencil(double u, double v, int width, int height) {
  const double fu = u * width - 0.5, fv = v * height - 0.5;
  const double x0f = std::floor(fu), y0f = std::floor(fv);
  const double fx = fu - x0f, fy = fv - y0f;
  const auto clampi = [](double a, int n) { return uint32_t(std::min(double(n - 1), std::max(0.0, a))); };
  const uint32_t xs[2] = {clampi(x0f, width), clampi(x0f + 1, width)}, ys[2] = {clampi(y0f, height), clampi(y0f + 1, height)};
  BilinearStencil s;
  for (int b = 0; b < 2; ++b)
    for (int a = 0; a < 2; ++a) {
      s.texel[b * 2 + a] = ys[b] * uint32_t(width) + xs[a];
      s.weight[b * 2 + a] = (a ? fx : 1.0 - fx) * (b ? fy : 1.0 - fy);
    }
  return s;
}

void sampleLightmap(const Lightmap& map, double u, double v, double* out) {
  const size_t n = size_t(map.channels) * size_t(map.coefficientCount);
  std::fill(out, out + n, 0.0);
  const BilinearStencil s = bilinearStencil(u, v, map.width, map.height);
  for (int k = 0; k < 4; ++k)
    for (size_t i = 0; i < n; ++i) out[i] += s.weight[k] * map.coefficients[size_t(s.texel[k]) * n + i];
}

std::array<double, 2> uvAt(const Primitive& prim, int uvSet, uint32_t tri, const std::array<double, 3>& w) {
  std::array<double, 2> uv{0, 0};
  for (int k = 0; k < 3; ++k) {
    const Vec2f& t = prim.texcoords[uvSet][prim.triangles[3 * size_t(tri) + size_t(k)]];
    uv[0] += w[size_t(k)] * t[0];
    uv[1] += w[size_t(k)] * t[1];
  }
  return uv;
}

void fillGutters(Lightmap* map, const std::vector<uint8_t>& mustFill, int padding) {
  const int w = map->width, h = map->height;
  const size_t n = size_t(map->channels) * size_t(map->coefficientCount);
  const auto empty = [&](size_t t) { return map->state[t] == uint8_t(TexelState::Empty); };
  // fn(q) for the 8 neighbours q of texel t.
  const auto neighbours = [&](size_t t, const auto& fn) {
    const int x = int(t % size_t(w)), y = int(t / size_t(w));
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if ((dx || dy) && x + dx >= 0 && y + dy >= 0 && x + dx < w && y + dy < h) fn(size_t(y + dy) * size_t(w) + size_t(x + dx));
  };
  // One Jacobi pass over the frontier (Empty texels next to non-empty ones): each gets the mean of its
  // neighbours that were not Empty before the pass. Returns the next frontier (only mustFill texels if onlyMust).
  const auto pass = [&](std::vector<uint32_t> frontier, bool onlyMust) {
    std::vector<float> values(frontier.size() * (n + 3), 0.0f);
    for (size_t f = 0; f < frontier.size(); ++f) {
      std::vector<double> sum(n + 3, 0.0);
      int count = 0;
      size_t firstFull = 0;
      neighbours(frontier[f], [&](size_t q) {
        if (empty(q)) return;
        for (size_t i = 0; i < n; ++i) sum[i] += map->coefficients[q * n + i];
        for (int k = 0; k < 3; ++k) sum[n + size_t(k)] += map->normals[q * 3 + size_t(k)];
        if (count++ == 0) firstFull = q;
      });
      double nrm[3] = {sum[n], sum[n + 1], sum[n + 2]};
      if (!normalizeInPlace(nrm))  // neighbours of opposite faces (a gutter between two charts): the first one's
        for (int k = 0; k < 3; ++k) nrm[k] = map->normals[firstFull * 3 + size_t(k)];
      for (size_t i = 0; i < n; ++i) values[f * (n + 3) + i] = float(sum[i] / count);
      for (int k = 0; k < 3; ++k) values[f * (n + 3) + n + size_t(k)] = float(nrm[k]);
    }
    for (size_t f = 0; f < frontier.size(); ++f) {
      const size_t t = frontier[f];
      std::copy(&values[f * (n + 3)], &values[f * (n + 3)] + n, &map->coefficients[t * n]);
      std::copy(&values[f * (n + 3)] + n, &values[f * (n + 3)] + n + 3, &map->normals[t * 3]);
      map->state[t] = uint8_t(TexelState::Filled);
    }
    std::vector<uint32_t> next;
    for (uint32_t t : frontier)
      neighbours(t, [&](size_t q) {
        if (empty(q) && (!onlyMust || mustFill[q])) next.push_back(uint32_t(q));
      });
    std::sort(next.begin(), next.end());
    next.erase(std::unique(next.begin(), next.end()), next.end());
    return next;
  };
  // The first frontier: the Empty texels (of mustFill) with a non-empty neighbour.
  const auto start = [&](bool onlyMust) {
    std::vector<uint32_t> frontier;
    for (size_t t = 0; t < map->state.size(); ++t) {
      if (!empty(t) || (onlyMust && !mustFill[t])) continue;
      bool next = false;
      neighbours(t, [&](size_t q) { next = next || !empty(q); });
      if (next) frontier.push_back(uint32_t(t));
    }
    return frontier;
  };
  for (std::vector<uint32_t> f = start(true); !f.empty();) f = pass(std::move(f), true);
  std::vector<uint32_t> f = start(false);
  for (int p = 0; p < padding && !f.empty(); ++p) f = pass(std::move(f), false);
}

std::vector<std::string> lightmapChannelNames(int coefficients, int channels) {
  std::vector<std::string> names;
  const char* rgb[3] = {"R.", "G.", "B."};
  for (int c = 0; c < channels; ++c)
    for (int i = 0; i < coefficients; ++i) names.push_back((channels == 3 ? rgb[c] : "") + std::string("t") + std::to_string(i));
  for (const char* n : {"N.X", "N.Y", "N.Z", "state"}) names.push_back(n);
  return names;
}

std::string lightmapSettingsProblem(const BakeSettings& s) {
  const LightmapSettings& l = s.lightmap;
  if (l.width == 0 && l.height == 0) return {};
  if (l.width < 1 || l.height < 1 || l.width > kMaxLightmapSize || l.height > kMaxLightmapSize)
    return "--lightmap: the size must be 1.." + std::to_string(kMaxLightmapSize) + " texels each way (got " + std::to_string(l.width) +
           "x" + std::to_string(l.height) + ")";
  if (uint64_t(l.width) * uint64_t(l.height) * uint64_t(shCount(s.bands) * 3 + 4) > (uint64_t(1) << 31))
    return "--lightmap: " + std::to_string(l.width) + "x" + std::to_string(l.height) + " at " + std::to_string(s.bands) +
           " bands exceeds 2^31 values per lightmap";
  if (l.uvSet != 0 && l.uvSet != 1) return "--lightmap-uv: must be 0 or 1 (TEXCOORD_0 or TEXCOORD_1)";
  if (l.padding < 0 || l.padding > kMaxLightmapPadding) return "--lightmap-padding: must be 0.." + std::to_string(kMaxLightmapPadding);
  return {};
}

std::string lightmapSceneProblem(const Scene& scene, const BakeSettings& settings, std::vector<std::string>* warnings) {
  if (settings.lightmap.width == 0) return {};
  // Every lightmap of the bake (of the shard) is held in memory until the atomic write, with its EXR encoding.
  const uint64_t maps = shardRange(scene.instances.size(), settings.shard, settings.shards).count;
  const uint64_t texels = uint64_t(settings.lightmap.width) * uint64_t(settings.lightmap.height);
  const double channels = settings.bounces > 0 ? 3.0 : 1.0;  // at most
  double need = double(maps) * double(texels) * (2.0 * 4.0 * (channels * shCount(settings.bands) + 4) + 1.0);
  if (settings.lightmap.fit == Fit::LeastSquares)  // one texture's system at a time: its points' entries, triplets, factor
    need += double(texels) * settings.surfaceSamples * (16.0 * (16 + 24) + 8.0 * (channels * shCount(settings.bands) + 12) + 200.0);
  const double ram = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGESIZE));
  if (ram > 0 && need > 0.75 * ram)
    return "--lightmap: " + std::to_string(maps) + " lightmaps of " + std::to_string(settings.lightmap.width) + "x" +
           std::to_string(settings.lightmap.height) + " need about " + formatted("%.1f", need / 1073741824.0) +
           " GiB of memory (their texels and files), more than 3/4 of this machine's " + formatted("%.1f", ram / 1073741824.0) +
           " GiB: use a smaller size, or --shard to bake them on several machines";
  std::set<int> checked;
  for (const Instance& inst : scene.instances) {
    if (!checked.insert(inst.primitive).second) continue;
    const Primitive& prim = scene.primitives[size_t(inst.primitive)];
    const std::string who =
        "mesh " + std::to_string(prim.mesh) + " primitive " + std::to_string(prim.primitive) + " (node " + std::to_string(inst.node) + ")";
    std::string warning;
    const std::string bad = uvProblem(prim, settings.lightmap.uvSet, settings.lightmap.width, settings.lightmap.height, who, &warning);
    if (!bad.empty()) return bad;
    if (warnings && !warning.empty()) warnings->push_back(warning);
  }
  return {};
}

}  // namespace prt

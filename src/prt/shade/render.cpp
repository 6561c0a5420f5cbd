// render.cpp - see render.h.
#include "prt/shade/render.h"
#include "prt/math/vec.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "prt/math/hemisphere.h"
#include "prt/math/sampling.h"
#include "prt/math/sh.h"
#include "prt/bake/engine_transfer.h"
#include "prt/bake/lightmap.h"
#include "prt/bake/trace.h"

namespace prt {

namespace {

// A perceptual ramp for the error view: dark blue - purple - orange - yellow.
void falseColour(double t, float out[3]) {
  static const float stops[5][3] = {
      {0.05f, 0.03f, 0.35f}, {0.45f, 0.05f, 0.55f}, {0.85f, 0.25f, 0.3f}, {0.98f, 0.6f, 0.1f}, {0.98f, 0.98f, 0.3f}};
  t = std::min(std::max(t, 0.0), 1.0) * 4.0;
  const int i = std::min(int(t), 3);
  const double f = t - i;
  for (int c = 0; c < 3; ++c) out[c] = float(stops[i][c] * (1 - f) + stops[i + 1][c] * f);
}

double srgbEncode(double x) {
  x = std::min(std::max(x, 0.0), 1.0);
  return x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
}

double aces(double x) {  // Narkowicz's fit of the ACES filmic curve
  x = std::max(x, 0.0);
  return std::min(1.0, (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14));
}
}  // namespace

std::string renderSettingsProblem(const RenderSettings& s) {
  if (s.width < 1 || s.height < 1 || s.width > 16384 || s.height > 16384) return "--width and --height must be 1 to 16384 pixels";
  if (s.supersampling < 1 || s.supersampling > 8) return "--supersampling must be 1 to 8";
  if (!(s.fovDeg > 1 && s.fovDeg < 170)) return "--fov must be in (1, 170) degrees";
  if (!std::isfinite(s.albedo) || s.albedo > 1.0) return "--albedo must be at most 1 (or negative for the materials' base colour)";
  if (!std::isfinite(s.exposure)) return "--exposure must be finite";
  if (!(s.errorScale >= 0) || !std::isfinite(s.errorScale)) return "--error-scale must be finite and >= 0";
  if (s.lookAt && s.eye == s.target) return "--look-at: the eye and the target coincide";
  return {};
}

std::string bakeSceneProblem(const StoredBake& bake, const Scene& scene) {
  if (bake.result.instances.size() != scene.instances.size())
    return "the bake has " + std::to_string(bake.result.instances.size()) + " instances, the scene " +
           std::to_string(scene.instances.size());
  if (bake.result.channels != 1 && bake.result.channels != 3)
    return "the bake has " + std::to_string(bake.result.channels) + " channels (1 or 3 can be rendered)";
  if (!bake.result.lightmaps.empty() && bake.result.lightmaps.size() != scene.instances.size())
    return "the bake has " + std::to_string(bake.result.lightmaps.size()) + " lightmaps for " + std::to_string(scene.instances.size()) +
           " instances";
  for (const Lightmap& map : bake.result.lightmaps) {
    const Primitive& p = scene.primitives[size_t(scene.instances[map.instance].primitive)];
    if (p.texcoords[map.uvSet].size() != p.positions.size())
      return "the lightmap of instance " + std::to_string(map.instance) + " is in TEXCOORD_" + std::to_string(map.uvSet) +
             ", which the scene's mesh " + std::to_string(p.mesh) + " primitive " + std::to_string(p.primitive) + " does not have";
  }
  // Every vertex's coefficients must be there: a shard holds only its range (render indexed past the end).
  const size_t vertices = scene.vertexCount();
  if (bake.sharded && bake.shard.vertexCount != vertices)
    return "a shard (" + std::to_string(bake.shard.index) + "/" + std::to_string(bake.shard.count) + ", vertices " +
           std::to_string(bake.shard.firstVertex) + " to " + std::to_string(bake.shard.firstVertex + bake.shard.vertexCount) + " of " +
           std::to_string(vertices) + ") holds only part of the bake: merge the shards first (prtbake merge)";
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const InstanceRange& r = bake.result.instances[i];
    const Instance& inst = scene.instances[i];
    const Primitive& p = scene.primitives[inst.primitive];
    if (r.node != inst.node || r.mesh != p.mesh || r.primitive != p.primitive || r.vertexCount != p.positions.size())
      return "instance " + std::to_string(i) + " (node " + std::to_string(r.node) + ", mesh " + std::to_string(r.mesh) + ", primitive " +
             std::to_string(r.primitive) + ", " + std::to_string(r.vertexCount) + " vertices) does not match the scene's (node " +
             std::to_string(inst.node) + ", mesh " + std::to_string(p.mesh) + ", primitive " + std::to_string(p.primitive) + ", " +
             std::to_string(p.positions.size()) + " vertices)";
  }
  if (bake.result.coefficients.size() != vertices * size_t(bake.result.coefficientCount) * size_t(bake.result.channels))
    return "the bake has " + std::to_string(bake.result.coefficients.size()) + " coefficients, not " + std::to_string(vertices) +
           " vertices x " + std::to_string(bake.result.channels) + " channel(s) x " + std::to_string(bake.result.coefficientCount);
  return {};
}

std::vector<double> renderTransfer(const Scene& scene, const StoredBake& bake, bool naiveDot, int bands) {
  // The naive dot product takes the stored coefficients as they are (as a standard bake's).
  return engineCoefficients(scene, bake.result.instances, bake.result.bands, bake.result.channels,
                            naiveDot ? Projection::Standard : bake.settings.projection, bake.settings.frame, bake.result.coefficients,
                            bands);
}

int shadingBands(const StoredBake& bake, const ShLight* light, RenderShow show, bool naiveDot) {
  if (show != RenderShow::Shaded || !light) return bake.result.bands;
  // Full-band shading (engine_transfer.h): an optimal bake's reconstruction is shaded with every band of the
  // light; a standard bake's coefficients beyond its bands are unknown.
  return bake.settings.projection == Projection::Optimal && !naiveDot ? light->bands : std::min(light->bands, bake.result.bands);
}

namespace {
// The light's first `bands` bands as the instance's transfer sees them ([coefficient][rgb]): in the world frame,
// or turned into the instance's mesh frame, l_mesh = M(Q^T) l_world.
std::vector<std::array<double, 3>> instanceLight(const Scene& scene, const StoredBake& bake, const ShLight& light, size_t instance,
                                                 int bands) {
  std::vector<std::array<double, 3>> l(size_t(shCount(bands)), {0.0, 0.0, 0.0});
  const int lb = std::min(light.bands, bands), ln = shCount(lb);
  if (bake.settings.frame == Frame::World) {
    for (int k = 0; k < ln; ++k) l[size_t(k)] = light.rgb[size_t(k)];
    return l;
  }
  const FrameTransforms ft = frameTransforms(scene.instances[instance].world);
  double qt[3][3];
  for (int p = 0; p < 3; ++p)
    for (int q = 0; q < 3; ++q) qt[p][q] = ft.rotation[q][p];
  const ShRotation m(lb, qt);
  for (int c = 0; c < 3; ++c) {
    double in[kMaxCoefficients], o[kMaxCoefficients];
    for (int k = 0; k < ln; ++k) in[k] = light.rgb[size_t(k)][size_t(c)];
    m.apply(in, o);
    for (int k = 0; k < ln; ++k) l[size_t(k)][size_t(c)] = o[k];
  }
  return l;
}

// sum_k l_k t_k per colour, t [channel][coefficient] (one channel serves all three).
std::array<double, 3> dotLight(const std::vector<std::array<double, 3>>& l, const double* t, int nc, int channels) {
  std::array<double, 3> out{0.0, 0.0, 0.0};
  for (int c = 0; c < 3; ++c) {
    const double* tc = t + (channels == 3 ? size_t(c) * size_t(nc) : 0);
    double sum = 0.0;
    for (int k = 0; k < nc; ++k) sum += l[size_t(k)][size_t(c)] * tc[k];
    out[size_t(c)] = sum;
  }
  return out;
}
}  // namespace

std::vector<std::array<double, 3>> vertexIrradiance(const Scene& scene, const StoredBake& bake, const ShLight& light, bool naiveDot) {
  const int sb = shadingBands(bake, &light, RenderShow::Shaded, naiveDot), nc = shCount(sb);
  const std::vector<double> transfer = renderTransfer(scene, bake, naiveDot, sb);
  std::vector<std::array<double, 3>> out(bake.result.vertices, {0.0, 0.0, 0.0});
  const size_t stride = size_t(nc) * size_t(bake.result.channels);
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const InstanceRange& r = bake.result.instances[i];
    const std::vector<std::array<double, 3>> l = instanceLight(scene, bake, light, i, sb);
    for (size_t v = r.firstVertex; v < r.firstVertex + r.vertexCount; ++v)
      out[v] = dotLight(l, &transfer[v * stride], nc, bake.result.channels);
  }
  return out;
}

std::vector<float> lightmapRadiance(const Scene& scene, const StoredBake& bake, const Lightmap& map, const ShLight* light,
                                    const RenderSettings& s) {
  const bool shaded = s.show == RenderShow::Shaded;
  const int sb = shaded ? shadingBands(bake, light, s.show, s.naiveDot) : bake.result.bands, on = shCount(sb),
            nc = bake.result.coefficientCount;
  const bool optimal = bake.settings.projection == Projection::Optimal && !(shaded && s.naiveDot);
  const DenseMatrix gram = hemisphereGram(std::max(bake.result.bands, sb));
  std::vector<std::array<double, 3>> l;
  if (shaded) l = instanceLight(scene, bake, *light, map.instance, sb);
  std::vector<float> out(map.state.size() * 3, 0.0f);
  std::vector<double> engine(size_t(on) * size_t(map.channels));
  for (size_t t = 0; t < map.state.size(); ++t) {
    if (map.state[t] == uint8_t(TexelState::Empty)) continue;
    const size_t per = size_t(nc) * size_t(map.channels);
    double n[3] = {map.normals[3 * t], map.normals[3 * t + 1], map.normals[3 * t + 2]};
    const bool useNormal = optimal && normalizeInPlace(n);
    for (int ch = 0; ch < map.channels; ++ch) {
      double c[kMaxCoefficients];
      for (int i = 0; i < nc; ++i) c[i] = map.coefficients[t * per + size_t(ch) * size_t(nc) + size_t(i)];
      double* e = &engine[size_t(ch) * size_t(on)];
      if (useNormal) {
        engineFromStoredAt(gram, bake.result.bands, sb, n, c, e);
      } else {
        for (int i = 0; i < on; ++i) e[i] = i < nc ? c[i] : 0.0;
      }
    }
    std::array<double, 3> v{0.0, 0.0, 0.0};
    if (shaded) {
      v = dotLight(l, engine.data(), on, map.channels);
      for (double& x : v) x /= kPi;
    } else {
      for (int c = 0; c < 3; ++c)
        v[size_t(c)] = std::min(std::max(engine[map.channels == 3 ? size_t(c) * size_t(on) : 0] / (std::sqrt(kPi) / 2), 0.0), 1.0);
    }
    for (int c = 0; c < 3; ++c) out[3 * t + size_t(c)] = float(v[size_t(c)]);
  }
  return out;
}

namespace {

// Per global vertex, the value the image interpolates (RGB): exit radiance without the albedo (E / pi), ao,
// or the error's false colour.
std::vector<std::array<float, 3>> vertexColours(const Scene& scene, const StoredBake& bake, const ShLight* light, const RenderSettings& s,
                                                const std::vector<float>* vertexValues) {
  std::vector<std::array<float, 3>> vertex(bake.result.vertices, {0.0f, 0.0f, 0.0f});
  if (s.show == RenderShow::Shaded) {
    const std::vector<std::array<double, 3>> e = vertexIrradiance(scene, bake, *light, s.naiveDot);
    for (size_t v = 0; v < vertex.size(); ++v)
      for (int c = 0; c < 3; ++c) vertex[v][size_t(c)] = float(e[v][size_t(c)] / kPi);
    return vertex;
  }
  const int nc = bake.result.coefficientCount;
  const std::vector<double> transfer = renderTransfer(scene, bake, false);
  double errorTop = s.errorScale;
  if (s.show == RenderShow::Error && errorTop <= 0.0) {
    for (float e : *vertexValues) errorTop = std::max(errorTop, double(e));
    if (errorTop <= 0.0) errorTop = 1.0;
  }
  const size_t stride = size_t(nc) * size_t(bake.result.channels);
  for (size_t v = 0; v < vertex.size(); ++v) {
    std::array<float, 3>& out = vertex[v];
    if (s.show == RenderShow::Ao) {
      // t_0 / (sqrt(pi)/2): the visible fraction, plus what the bounces bring (clamped to 1).
      for (int c = 0; c < 3; ++c) {
        const double* t = &transfer[v * stride + (bake.result.channels == 3 ? size_t(c) * nc : 0)];
        out[size_t(c)] = float(std::min(std::max(t[0] / (std::sqrt(kPi) / 2), 0.0), 1.0));
      }
    } else {
      falseColour((*vertexValues)[v] / errorTop, out.data());
    }
  }
  return vertex;
}

// A pinhole camera: the eye, the unit forward, right and up directions, and the half extents of the image
// plane at distance 1 (tan of half the vertical field of view, times the aspect for the horizontal).
struct Camera {
  double eye[3];
  Vec3d fwd, right, up;
  double th = 0, tw = 0;
};

// The camera of s: its --look-at, else framing the scene's world bounds from the (+x, +y, +z) octant.
bool makeCamera(const Scene& scene, const RenderSettings& s, Camera* cam, std::string* error) {
  double* eye = cam->eye;
  double target[3];
  if (s.lookAt) {
    for (int k = 0; k < 3; ++k) {
      eye[k] = s.eye[k];
      target[k] = s.target[k];
    }
  } else {
    const Bounds bb = worldBounds(scene);
    if (bb.empty()) {
      *error = "the scene has no geometry to frame";
      return false;
    }
    const double radius = std::max(0.5 * bb.diagonal(), 1e-6);
    double dir[3] = {0.75, 0.55, 1.0};
    normalizeInPlace(dir);
    const double aspect = double(s.width) / s.height;
    const double half = std::tan(0.5 * s.fovDeg * kPi / 180) * std::min(1.0, aspect);
    const double dist = radius / std::sin(std::atan(half)) * 0.85;
    for (int k = 0; k < 3; ++k) {
      target[k] = 0.5 * (bb.lo[k] + bb.hi[k]);
      eye[k] = target[k] + dir[k] * dist;
    }
  }
  for (const double* point : {eye, target})
    if (!(std::abs(point[0]) <= kMaxTraceCoordinate && std::abs(point[1]) <= kMaxTraceCoordinate &&
          std::abs(point[2]) <= kMaxTraceCoordinate)) {
      char at[96];
      std::snprintf(at, sizeof at, "(%.6g, %.6g, %.6g)", point[0], point[1], point[2]);
      *error = std::string("the camera's ") + (point == eye ? "eye" : "target") + " " + at + " is beyond the +-1e18 that can be traced" +
               (s.lookAt ? "" : " (the scene is too large to frame automatically: give --look-at)");
      return false;
    }
  Vec3d& fwd = cam->fwd;
  fwd = Vec3d{target[0] - eye[0], target[1] - eye[1], target[2] - eye[2]};
  if (!normalizeInPlace(fwd)) {
    *error = "the camera's eye and target coincide";
    return false;
  }
  Vec3d& right = cam->right;
  right = glm::cross(fwd, Vec3d{0, 1, 0});
  if (!normalizeInPlace(right)) {
    right = glm::cross(fwd, Vec3d{0, 0, -1});
    normalizeInPlace(right);
  }
  cam->up = glm::cross(right, fwd);
  cam->th = std::tan(0.5 * s.fovDeg * kPi / 180);
  cam->tw = cam->th * s.width / s.height;
  return true;
}

// The nearest of the spheres that ray (unit direction) meets in front of the eye, before tMax: its index and
// distance, or false. A sphere around the eye is not drawn.
bool nearestSphere(const ProbeSpheres& spheres, const Vec3d& o, const Vec3d& d, double tMax, size_t* index, double* t) {
  bool found = false;
  for (size_t k = 0; k < spheres.centres.size(); ++k) {
    const Vec3d oc = spheres.centres[k] - o;
    const double b = glm::dot(d, oc), c = glm::dot(oc, oc) - spheres.radius * spheres.radius;
    const double disc = b * b - c;
    if (c <= 0 || disc < 0) continue;
    const double near = b - std::sqrt(disc);
    if (near > 0 && near < tMax) {
      tMax = near;
      *index = k;
      *t = near;
      found = true;
    }
  }
  return found;
}

// What one camera ray sees, added into acc (RGB): a probe-lit sphere, the scene through its lightmaps or vertex
// values (vertex: per global vertex, texel: per lightmap), or the background.
struct PixelShader {
  const Scene& scene;
  const StoredBake& bake;
  const RenderSettings& s;
  const ProbeSpheres* spheres;
  ProbeVolume volume;
  const std::vector<std::array<float, 3>>& vertex;
  const std::vector<std::vector<float>>& texel;
  const Tracer& tracer;

  void add(const Vec3d& o, const Vec3d& d, double acc[3]) const {
    static const float background[3] = {0.02f, 0.02f, 0.025f};
    const Tracer::Hit h = tracer.intersect(rayFrom(o.x, o.y, o.z, d.x, d.y, d.z));
    size_t k = 0;
    double t = 0;
    if (spheres && nearestSphere(*spheres, o, d, h.instance < 0 ? std::numeric_limits<double>::infinity() : double(h.t), &k, &t)) {
      const Vec3d p = o + t * d;
      const Vec3d n = glm::normalize(p - spheres->centres[k]);
      const std::array<double, 3> e = probeIrradiance(spheres->grid, volume, spheres->lit, p, n);
      const double albedo = s.albedo >= 0 ? s.albedo : spheres->albedo;
      for (int c = 0; c < 3; ++c) acc[c] += albedo / kPi * e[size_t(c)];
      return;
    }
    if (h.instance < 0) {
      for (int c = 0; c < 3; ++c) acc[c] += background[c];
      return;
    }
    const Instance& inst = scene.instances[size_t(h.instance)];
    const Primitive& prim = scene.primitives[inst.primitive];
    const size_t first = bake.result.instances[size_t(h.instance)].firstVertex;
    const uint32_t* tri = &prim.triangles[3 * size_t(h.triangle)];
    const double w[3] = {1.0 - h.u - h.v, h.u, h.v};
    double albedo[3] = {1, 1, 1};
    if (s.show == RenderShow::Shaded) {
      float base[4] = {prim.baseColor[0], prim.baseColor[1], prim.baseColor[2], 1.0f};
      // The base colour at the hit (texture and COLOR_0 when the scene was loaded with them, albedo.h).
      if (s.albedo < 0 && (prim.material >= 0 || !prim.colors.empty()))
        baseColorAt(scene, prim, surfacePoint(prim, h.triangle, h.u, h.v), base);
      for (int c = 0; c < 3; ++c) albedo[c] = s.albedo >= 0 ? s.albedo : base[c];
    }
    const int set = texel.empty() ? 0 : bake.result.lightmaps[size_t(h.instance)].uvSet;
    if (!texel.empty() && prim.texcoords[set].size() == prim.positions.size()) {
      const Lightmap& map = bake.result.lightmaps[size_t(h.instance)];
      const auto uv = uvAt(prim, set, h.triangle, {w[0], w[1], w[2]});
      const BilinearStencil st = bilinearStencil(uv[0], uv[1], map.width, map.height);
      for (int k4 = 0; k4 < 4; ++k4)
        for (int c = 0; c < 3; ++c) acc[c] += st.weight[k4] * albedo[c] * texel[size_t(h.instance)][3 * size_t(st.texel[k4]) + size_t(c)];
    } else {
      for (int v = 0; v < 3; ++v)
        for (int c = 0; c < 3; ++c) acc[c] += w[v] * albedo[c] * vertex[first + tri[v]][c];
    }
  }
};

}  // namespace

bool render(const Scene& scene, const StoredBake& bake, const ShLight* light, const RenderSettings& s,
            const std::vector<float>* vertexValues, Image* linear, std::string* error, const ProbeSpheres* spheres) {
  std::string bad = renderSettingsProblem(s);
  if (bad.empty()) bad = bakeSceneProblem(bake, scene);
  if (bad.empty() && s.show == RenderShow::Shaded && !light) bad = "shaded rendering needs a light";
  if (bad.empty() && s.show == RenderShow::Error && (!vertexValues || vertexValues->size() != bake.result.vertices))
    bad = "the error view needs one value per vertex";
  if (bad.empty() && spheres && s.show != RenderShow::Shaded) bad = "probe-lit spheres are drawn in shaded renders only";
  if (bad.empty() && spheres &&
      (spheres->lit.probes != size_t(spheres->grid.n[0]) * size_t(spheres->grid.n[1]) * size_t(spheres->grid.n[2]) ||
       !(spheres->radius > 0)))
    bad = "probe-lit spheres need a lit probe for every point of the grid and a radius > 0";
  if (!bad.empty()) {
    *error = bad;
    return false;
  }
  const std::vector<std::array<float, 3>> vertex = vertexColours(scene, bake, light, s, vertexValues);
  // Through the lightmaps (render.h) when the bake has them.
  std::vector<std::vector<float>> texel;
  if (!s.vertexValues && s.show != RenderShow::Error)
    for (const Lightmap& map : bake.result.lightmaps) texel.push_back(lightmapRadiance(scene, bake, map, light, s));
  std::unique_ptr<Tracer> tracer = Tracer::build(scene, 0, error);
  if (!tracer) return false;

  Camera cam;
  if (!makeCamera(scene, s, &cam, error)) return false;

  const PixelShader shader{scene, bake, s, spheres, spheres ? probeVolume(spheres->grid) : ProbeVolume{}, vertex, texel, *tracer};
  *linear = Image(s.width, s.height, 3);
  const int ss = s.supersampling;
  tbb::parallel_for(tbb::blocked_range<int>(0, s.height), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y != rows.end(); ++y)
      for (int x = 0; x < s.width; ++x) {
        double acc[3] = {0, 0, 0};
        for (int sy = 0; sy < ss; ++sy)
          for (int sx = 0; sx < ss; ++sx) {
            const double px = (2.0 * (x + (sx + 0.5) / ss) / s.width - 1.0) * cam.tw;
            const double py = (1.0 - 2.0 * (y + (sy + 0.5) / ss) / s.height) * cam.th;
            Vec3d d = cam.fwd + px * cam.right + py * cam.up;
            normalizeInPlace(d);
            shader.add(Vec3d{cam.eye[0], cam.eye[1], cam.eye[2]}, d, acc);
          }
        float* p = linear->at(x, y);
        for (int c = 0; c < 3; ++c) p[c] = float(acc[c] / (ss * ss));
      }
  });
  return true;
}

Image displayImage(const Image& linear, RenderShow show, double exposure) {
  Image out(linear.width, linear.height, 3);
  if (show != RenderShow::Shaded) {
    for (size_t i = 0; i < out.pixels.size(); ++i) out.pixels[i] = std::min(std::max(linear.pixels[i], 0.0f), 1.0f);
    return out;
  }
  // Automatic exposure: the 95th percentile of the lit pixels' luminance maps to 0.6 before the curve.
  std::vector<float> lum;
  lum.reserve(size_t(linear.width) * linear.height);
  for (size_t i = 0; i + 2 < linear.pixels.size(); i += 3) {
    const float l = 0.2126f * linear.pixels[i] + 0.7152f * linear.pixels[i + 1] + 0.0722f * linear.pixels[i + 2];
    if (l > 0.03f) lum.push_back(l);  // not the background
  }
  double scale = 1.0;
  if (!lum.empty()) {
    const size_t k = std::min(lum.size() - 1, size_t(0.95 * double(lum.size())));
    std::nth_element(lum.begin(), lum.begin() + long(k), lum.end());
    if (lum[k] > 0) scale = 0.6 / lum[k];
  }
  scale *= std::pow(2.0, exposure);
  for (size_t i = 0; i < out.pixels.size(); ++i) out.pixels[i] = float(srgbEncode(aces(linear.pixels[i] * scale)));
  return out;
}

}  // namespace prt

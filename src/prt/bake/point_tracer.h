// point_tracer.h - the transfer at arbitrary points of the surface (not only at vertices), traced as the
// vertex bake traces its own: for the least-squares vertex fit (vertex_fit.h) and the lightmaps (lightmap.h).
//
// A point is given by an instance's triangle and barycentrics. Its normal is the interpolated vertex normal;
// its tangent frame is built as the bake builds one (bake.h: in the instance's rotation frame, turned about
// the normal by an angle hashed from (seed, instance, point id)), its origin is off the surface along the
// normal by the bake's offset, and its rays are the bake's directions, traced as closest hits. The result is
// the standard projection b in the bake's frame.
//
// Normal maps (normalMaps, the lightmaps' texels; normal_map.h): at a normal-mapped point the frame, the rays and the
// projection are about the mapped normal instead, and the origin stays off the surface along the interpolated
// normal. The point's own surface does not occlude it: a ray below its tangent plane (where the mapped normal leans
// past it) starts as far off on the other side, so an open surface is lit through from behind there, and a closed
// one's inside is dark (those rays meet its back faces and are not counted in the test below). So an unoccluded
// normal-mapped plane has exactly the clamped-cosine lobe about the mapped normal, as an engine shades a normal map.
//
// A point is buried (inside or under other geometry, e.g. a
// floor point under a box resting on it) when more than a quarter of its rays meet back faces, or when it is
// in contact (bake.h, Contacts); buried points have no transfer of their own and callers leave them out.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "prt/bake/bake.h"
#include "prt/bake/trace.h"

namespace prt {

// Interreflection at surface points (bounce.h): with the vertex bake's passes 0..N-1 summed,
// T(q) = t^0(q) + ... + t^(N-1)(q) at every vertex of the scene (world frame, standard), the N bounces at a point
// p are one final gather over its rays, sum_k t^k(p) = (1/n) sum_(rays hitting a front face at q) rho(q) T(q),
// since each pass k gathers t^(k-1) over the same rays. Hits mix the hit triangle's three vertex values with the
// hit's barycentrics; rho is the albedo at the hit (albedo.h).
struct BounceSource {
  const std::vector<float>* sum = nullptr;  // T, [vertex][channel][coefficient], the scene's vertices in instance order
  int channels = 1;                         // of T (and of the result)
  std::vector<size_t> firstVertex;          // per instance, its first vertex in sum
};

struct PointTracer {
  const Scene& scene;
  const BakeSettings& s;
  const Tracer& tracer;
  const HemisphereSamples& hs;  // the standard table: (pi / N) Y_i(d_k)
  size_t instance;
  FrameTransforms ft;
  std::vector<Vec3d> pw, nw;           // world positions and (unnormalised) normals of the instance's vertices
  const std::vector<uint8_t>& mirror;  // per instance of the scene: its node mirrors (the hit's Ng faces the back)
  double diag = 0.0;
  const BounceSource* bounce = nullptr;  // set: trace adds the bounces (out gets bounce->channels x bands^2 values)
  bool normalMaps = false;               // set (lightmap texels): normal-mapped primitives trace about the mapped normal

  PointTracer(const Scene& sc, const BakeSettings& settings, const Tracer& t, const HemisphereSamples& samples, size_t i,
              const std::vector<uint8_t>& mirrored);
  // Point `id` at barycentrics w of triangle tri: false if buried or without a usable normal, else out[0..bands^2)
  // = b in the bake's frame (with `bounce`: per channel, b plus the bounces), and normal (if not null) = the unit
  // normal in the bake's frame.
  bool trace(uint32_t tri, const std::array<double, 3>& w, uint64_t id, float* out, double* normal = nullptr) const;
  // Whether point `id` is buried, by a cheaper test than trace's: in contact, or more than a quarter of the first
  // kProbeRays of its rays on back faces (for finding where a buried region ends, buried.h). False without a
  // usable normal.
  static constexpr size_t kProbeRays = 64;
  bool buried(uint32_t tri, const std::array<double, 3>& w, uint64_t id) const;

 private:
  // A point's frame and origin (as described at the top), and whether it is in contact.
  struct PointSetup {
    double nrm[3], nr[3];       // unit normal (the mapped one where normal-mapped): world, mesh-rotation frame
    double surface[3];          // the interpolated vertex normal, world (the origin's offset, the contact test)
    double g[3][3], fw[3][3];   // tangent frame: mesh-rotation frame, world (columns t, b, n)
    float org[3], orgBelow[3];  // the origin off the surface along `surface`, and as far on its other side
    bool contact = false;
    bool mapped = false;  // nrm is a normal map's
  };
  bool setup(uint32_t tri, const std::array<double, 3>& w, uint64_t id, PointSetup* ps) const;
  Ray ray(const PointSetup& ps, size_t k) const;                    // ray k: sample k's direction, from the origin
  static bool below(const PointSetup& ps, const float* direction);  // under the surface's tangent plane
  // More than a quarter of the rays on back faces, among those above the surface's tangent plane.
  bool mostlyBackFaces(const PointSetup& ps, const std::vector<Ray>& rays, const std::vector<Tracer::Hit>& hits) const;
  // The final gather of `bounce` over the traced rays and hits, in world coordinates: acc[channel][coefficient].
  void gather(const std::vector<Ray>& rays, const std::vector<Tracer::Hit>& hits, double* acc) const;
};

// Per instance, whether its node mirrors (FrameTransforms::mirrored): PointTracer's `mirrored`.
std::vector<uint8_t> mirroredInstances(const Scene& scene);

}  // namespace prt

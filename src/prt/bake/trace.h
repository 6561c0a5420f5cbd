// trace.h - occlusion queries against a Scene, with Embree 3 (the only file that includes Embree is
// trace.cpp).
//
// All instances are flattened to world space into one Embree scene (one triangle geometry per instance)
// built at RTC_BUILD_QUALITY_HIGH. Backface culling is off in Embree's default build, so every triangle
// occludes whichever side is hit. Geometry with an alphaMode MASK material gets a filter function that
// lets rays through where the surface is cut out (albedo.h, cutOut), for occlusion and closest hits alike;
// the Scene must outlive the Tracer. Rays are traced as streams (rtcOccluded1M) with the incoherent flag,
// the fastest plain strategy measured for hemisphere rays (see the README, Performance).
#pragma once

#include <atomic>
#include <cmath>
#include <cstddef>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "prt/scene/scene.h"

namespace prt {

// Binary-compatible with Embree 3's RTCRay (checked by static_asserts in trace.cpp), so a stream of Rays
// is handed to Embree without copying. After Tracer::occluded, tfar is -infinity for an occluded ray.
struct Ray {
  float orgX, orgY, orgZ, tnear;
  float dirX, dirY, dirZ, time;
  float tfar;
  unsigned mask, id, flags;
};

// A ray from org in direction dir over [0, tfar] (infinite by default), with id: the fields Embree leaves alone
// at their defaults.
inline Ray rayFrom(double ox, double oy, double oz, double dx, double dy, double dz, float tfar = std::numeric_limits<float>::infinity(),
                   unsigned id = 0) {
  return Ray{float(ox), float(oy), float(oz), 0.0f, float(dx), float(dy), float(dz), 0.0f, tfar, 0xffffffffu, id, 0};
}

// The largest world coordinate traced: Embree handles coordinates up to FLT_LARGE (1.8e18) only, and
// beyond, its rays silently miss or (a ray origin) trip its assertions. Scene vertices and ray origins
// (the preview's camera) must stay within +-kMaxTraceCoordinate.
constexpr double kMaxTraceCoordinate = 1e18;

// Which side of a hit triangle a ray in world direction d meets (bounce.h, Which side). The front is the side of
// the counter-clockwise normal in mesh coordinates; in world space that is sign(det W) times the cross product of
// the world-space edges, Embree's Ng (mirrored: the node's det W < 0). A grazing hit (Ng . d = 0) is neither.
inline bool frontFace(const float ng[3], const float d[3], bool mirrored) {
  const double dot = double(ng[0]) * d[0] + double(ng[1]) * d[1] + double(ng[2]) * d[2];
  return mirrored ? dot > 0.0 : dot < 0.0;
}
inline bool backFace(const float ng[3], const float d[3], bool mirrored) {
  const double dot = double(ng[0]) * d[0] + double(ng[1]) * d[1] + double(ng[2]) * d[2];
  return mirrored ? dot < 0.0 : dot > 0.0;
}

class Tracer {
 public:
  // Builds the acceleration structure. threads: 0 = all cores. On failure returns null and sets *error
  // (among others: a world-space vertex coordinate beyond +-1e18, which Embree cannot trace). only (may be null:
  // all): per instance, whether its geometry is in the structure (the others are not there).
  static std::unique_ptr<Tracer> build(const Scene& scene, int threads, std::string* error, const std::vector<uint8_t>* only = nullptr);

  // A witness, for the incremental cache's ray test (app/bake_cache.h): a tracer over `changed` (the geometry an
  // edit moved, added or removed, before and after) that watches the queries a bake makes of it. A query's ray
  // (or behindSurface's segment) *meets the change* when it hits `changed` at some t and `unchanged` (a tracer of
  // the geometry that is in the scene before and after the edit) has no surface on [tnear, t) to stop it first;
  // the first such query sets *met, and later ones are not traced. The witness answers every query as `answers`
  // does (null: as if nothing were there). So a bake's queries that never meet the change are answered the same
  // before and after the edit, whatever it was. `changed` is taken as solid (cut-outs ignored: it can only meet
  // more); `unchanged` and `answers` must outlive the witness, and so must `changed`.
  static std::unique_ptr<Tracer> witness(const Scene& changed, const Tracer& unchanged, const Tracer* answers, std::atomic<bool>* met,
                                         int threads, std::string* error);
  // A witness's test of rays[0 .. count) alone: whether one of them meets the change (as above; *met untouched).
  // Thread-safe.
  bool meetsChange(const Ray* rays, size_t count) const;
  // Whether this is a witness whose query has met the change: the bake watched can stop (what it computes from here on
  // is not used). False for any other tracer.
  bool settled() const { return met_ && met_->load(std::memory_order_relaxed); }
  // Whether a ray from org into the open half-space in front of the unit normal n may meet the change: false when a
  // witness's bounds lie in a cone behind the plane (1e-5 past it, for the rays' rounding); true for any other tracer.
  bool mayMeet(const float org[3], const float n[3]) const;
  ~Tracer();
  Tracer(const Tracer&) = delete;
  Tracer& operator=(const Tracer&) = delete;

  // Tests rays[0 .. count) for occlusion in [tnear, tfar]; thread-safe. coherent: the stream holds
  // bundles of similar rays (Embree's RTC_INTERSECT_CONTEXT_FLAG_COHERENT), else incoherent rays.
  void occluded(Ray* rays, size_t count, bool coherent = false) const;
  // Embree sets tfar to -inf on occlusion and leaves it alone otherwise; a ray's tfar is >= tnear >= 0.
  static bool isOccluded(const Ray& r) { return r.tfar < 0.0f; }

  // Closest hit of one ray in [tnear, tfar] (primary rays of the preview renderer); thread-safe.
  // instance: index into Scene::instances, -1 on a miss; triangle: index into that primitive's triangles
  // (3 indices each); (u, v): barycentrics, the hit point is (1 - u - v) p0 + u p1 + v p2; t: ray distance.
  // ng: the unnormalised geometric normal in world space, (p1 - p0) x (p2 - p0) of the world-space
  // positions (Embree's Ng; filled by the stream version of intersect).
  struct Hit {
    int instance = -1;
    unsigned triangle = 0;
    float u = 0.0f, v = 0.0f, t = 0.0f;
    float ng[3] = {0, 0, 0};
  };
  Hit intersect(const Ray& ray) const;
  // Closest hits of a stream of rays (the interreflection passes, bounce.h): hits[i] for rays[i]; thread-safe.
  void intersect(const Ray* rays, size_t count, Hit* hits) const;

  // Whether the segment [tnear, tfar] of `ray` meets the back of a surface: the contact test of a ray origin
  // offset off the surface (bake.h, Contacts). Not counted: `instance`'s own triangles through any of the
  // mesh vertices own[0..3) (the surface the origin was offset from), and front faces, so that a coincident
  // surface facing the same way (a decal) is no contact; the back of a triangle is the side its front normal
  // points away from (Ng along the ray; a mirroring node turns it, bounce.h). Cut-out texels are no surface.
  // Thread-safe.
  bool behindSurface(const Ray& ray, int instance, const uint32_t own[3]) const;

  size_t triangleCount() const { return triangles_; }
  // Bytes of Embree geometry buffers and BVH, as reported by the memory monitor during the build.
  size_t memoryBytes() const;

  struct Impl;  // Embree state, defined in trace.cpp

 private:
  Tracer() = default;
  // A witness's watch (witness above): sets *met if one of the rays meets the change.
  void watch(const Ray* rays, size_t count) const;
  std::unique_ptr<Impl> impl_;
  size_t triangles_ = 0;
  const Tracer* unchanged_ = nullptr;  // a witness's (met_ set): the geometry before and after
  const Tracer* answers_ = nullptr;
  std::atomic<bool>* met_ = nullptr;
};

}  // namespace prt

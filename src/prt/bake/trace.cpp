// trace.cpp - see trace.h. The only translation unit that includes Embree.
#include "prt/bake/trace.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <deque>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <vector>

#include "prt/bake/albedo.h"
#include "prt/scene/paths.h"

namespace prt {

static_assert(sizeof(Ray) == sizeof(RTCRay), "prt::Ray must match RTCRay");
static_assert(offsetof(Ray, orgX) == offsetof(RTCRay, org_x) && offsetof(Ray, tnear) == offsetof(RTCRay, tnear) &&
                  offsetof(Ray, dirX) == offsetof(RTCRay, dir_x) && offsetof(Ray, time) == offsetof(RTCRay, time) &&
                  offsetof(Ray, tfar) == offsetof(RTCRay, tfar) && offsetof(Ray, mask) == offsetof(RTCRay, mask) &&
                  offsetof(Ray, id) == offsetof(RTCRay, id) && offsetof(Ray, flags) == offsetof(RTCRay, flags),
              "prt::Ray layout must match RTCRay");
static_assert(alignof(RTCRay) <= 16, "RTCRay alignment");

struct Tracer::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::string error;
  std::atomic<long long> memory{0};
  std::atomic<long long> peakMemory{0};
  std::vector<int> geometryInstance;                // Embree geometry id -> instance index (for intersect)
  std::vector<uint8_t> geometryMirrored;            // Embree geometry id -> its node mirrors
  std::vector<const Primitive*> geometryPrimitive;  // Embree geometry id -> its primitive
  std::vector<unsigned> instanceGeometry;           // instance index -> Embree geometry id (invalid: none)
  struct Cutout {
    const Scene* scene;
    const Primitive* prim;
  };
  std::deque<Cutout> cutouts;                  // the filter functions' user data (stable addresses)
  float lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};  // a witness's: the changed geometry's bounds, grown a little
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

namespace {
void deviceError(void* user, RTCError code, const char* message) {
  auto* impl = static_cast<Tracer::Impl*>(user);
  if (impl->error.empty()) impl->error = std::string("Embree error ") + std::to_string(int(code)) + ": " + (message ? message : "");
}
bool memoryMonitor(void* user, ssize_t bytes, bool /*post*/) {
  auto* impl = static_cast<Tracer::Impl*>(user);
  const long long now = impl->memory.fetch_add(bytes) + bytes;
  long long peak = impl->peakMemory.load();
  while (now > peak && !impl->peakMemory.compare_exchange_weak(peak, now)) {
  }
  return true;
}
// The filter of MASK geometry (albedo.h, cutOut): a hit where the surface is cut out is no hit, for
// occlusion and closest-hit queries alike. Embree calls it for each candidate hit along the ray.
void cutoutFilter(const RTCFilterFunctionNArguments* args) {
  const auto* c = static_cast<const Tracer::Impl::Cutout*>(args->geometryUserPtr);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    const unsigned prim = RTCHitN_primID(args->hit, args->N, i);
    if (cutOut(*c->scene, *c->prim, prim, RTCHitN_u(args->hit, args->N, i), RTCHitN_v(args->hit, args->N, i))) args->valid[i] = 0;
  }
}

// behindSurface's query: the intersection context Embree hands to the context filter (its first member, so
// the filter casts it back), with what the filter rejects.
struct ContactContext {
  RTCIntersectContext ctx;
  const Tracer::Impl* impl;
  unsigned ownGeometry;
  uint32_t own[3];
};

// The context filter of behindSurface: a hit counts only on the back of a triangle that is not one of the
// own triangles through the given vertices. Called after the cut-out filter, for hits that one lets through.
void contactFilter(const RTCFilterFunctionNArguments* args) {
  const auto* c = reinterpret_cast<const ContactContext*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    const unsigned geom = RTCHitN_geomID(args->hit, args->N, i), prim = RTCHitN_primID(args->hit, args->N, i);
    if (geom >= c->impl->geometryInstance.size()) continue;
    const float ng[3] = {RTCHitN_Ng_x(args->hit, args->N, i), RTCHitN_Ng_y(args->hit, args->N, i), RTCHitN_Ng_z(args->hit, args->N, i)};
    const float d[3] = {RTCRayN_dir_x(args->ray, args->N, i), RTCRayN_dir_y(args->ray, args->N, i), RTCRayN_dir_z(args->ray, args->N, i)};
    const bool back = backFace(ng, d, c->impl->geometryMirrored[geom] != 0);
    bool own = false;
    if (geom == c->ownGeometry) {
      const uint32_t* t = &c->impl->geometryPrimitive[geom]->triangles[3 * size_t(prim)];
      for (int a = 0; a < 3; ++a) own = own || t[a] == c->own[0] || t[a] == c->own[1] || t[a] == c->own[2];
    }
    if (!back || own) args->valid[i] = 0;
  }
}

// Whether ray r can meet the box [lo, hi] on [tnear, tfar] (the slab test; a ray parallel to a slab must start in it).
bool meetsBox(const Ray& r, const float lo[3], const float hi[3]) {
  const float o[3] = {r.orgX, r.orgY, r.orgZ}, d[3] = {r.dirX, r.dirY, r.dirZ};
  double t0 = r.tnear, t1 = r.tfar;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0f) {
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    double ta = (double(lo[a]) - o[a]) / d[a], tb = (double(hi[a]) - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

// Embree's closest hits of a stream of rays in impl's scene (Tracer::intersect without a witness's watch).
void intersectIn(const Tracer::Impl& impl, const Ray* rays, size_t count, Tracer::Hit* hits) {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
  constexpr size_t kChunk = 256;
  alignas(16) RTCRayHit rh[kChunk];
  for (size_t start = 0; start < count; start += kChunk) {
    const size_t m = std::min(kChunk, count - start);
    for (size_t j = 0; j < m; ++j) {
      std::memcpy(&rh[j].ray, &rays[start + j], sizeof(RTCRay));
      rh[j].hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rh[j].hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect1M(impl.scene, &ctx, rh, static_cast<unsigned>(m), sizeof(RTCRayHit));
    for (size_t j = 0; j < m; ++j) {
      Tracer::Hit& h = hits[start + j];
      h = Tracer::Hit();
      if (rh[j].hit.geomID == RTC_INVALID_GEOMETRY_ID || rh[j].hit.geomID >= impl.geometryInstance.size()) continue;
      h.instance = impl.geometryInstance[rh[j].hit.geomID];
      h.triangle = rh[j].hit.primID;
      h.u = rh[j].hit.u;
      h.v = rh[j].hit.v;
      h.t = rh[j].ray.tfar;
      h.ng[0] = rh[j].hit.Ng_x;
      h.ng[1] = rh[j].hit.Ng_y;
      h.ng[2] = rh[j].hit.Ng_z;
    }
  }
}
}  // namespace

std::unique_ptr<Tracer> Tracer::build(const Scene& scene, int threads, std::string* error, const std::vector<uint8_t>* only) {
  std::unique_ptr<Tracer> t(new Tracer());
  t->impl_ = std::make_unique<Impl>();
  Impl& impl = *t->impl_;
  const std::string config = "threads=" + std::to_string(threads > 0 ? threads : 0) + ",verbose=0";
  impl.device = rtcNewDevice(config.c_str());
  if (!impl.device) {
    *error = "cannot create the Embree device (error " + std::to_string(int(rtcGetDeviceError(nullptr))) + ")";
    return nullptr;
  }
  rtcSetDeviceErrorFunction(impl.device, deviceError, &impl);
  rtcSetDeviceMemoryMonitorFunction(impl.device, memoryMonitor, &impl);
  impl.scene = rtcNewScene(impl.device);
  rtcSetSceneBuildQuality(impl.scene, RTC_BUILD_QUALITY_HIGH);
  // The context filter serves behindSurface only; the other queries pass none (a null check in Embree).
  rtcSetSceneFlags(impl.scene, RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
  impl.instanceGeometry.assign(scene.instances.size(), RTC_INVALID_GEOMETRY_ID);

  for (const Instance& inst : scene.instances) {
    const Primitive& prim = scene.primitives[inst.primitive];
    const size_t nt = prim.triangles.size() / 3;
    if (nt == 0 || (only && !(*only)[size_t(&inst - scene.instances.data())])) continue;
    RTCGeometry geom = rtcNewGeometry(impl.device, RTC_GEOMETRY_TYPE_TRIANGLE);
    // Embree pads buffers it allocates itself, as its SSE vertex loads need.
    auto* v = static_cast<float*>(
        rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), prim.positions.size()));
    auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), nt));
    if (!v || !idx) {
      rtcReleaseGeometry(geom);
      *error = impl.error.empty() ? "Embree could not allocate geometry buffers" : impl.error;
      return nullptr;
    }
    for (size_t i = 0; i < prim.positions.size(); ++i) {
      const Vec3f& p = prim.positions[i];
      const Vec3d w = inst.world.transformPoint({p[0], p[1], p[2]});
      // Embree traces coordinates up to FLT_LARGE (1.8e18) only: beyond, and for an overflowing transform
      // (inf), its rays would silently miss.
      if (!(std::abs(w[0]) <= kMaxTraceCoordinate && std::abs(w[1]) <= kMaxTraceCoordinate && std::abs(w[2]) <= kMaxTraceCoordinate)) {
        rtcReleaseGeometry(geom);
        *error = "node " + std::to_string(inst.node) + ": vertex " + std::to_string(i) + " of its mesh is at " +
                 formatted("(%.6g, %.6g, %.6g)", w[0], w[1], w[2]) + " in world space, beyond the +-1e18 that can be traced";
        return nullptr;
      }
      v[3 * i] = float(w[0]);
      v[3 * i + 1] = float(w[1]);
      v[3 * i + 2] = float(w[2]);
    }
    std::memcpy(idx, prim.triangles.data(), nt * 3 * sizeof(unsigned));
    if (isMasked(scene, prim)) {
      impl.cutouts.push_back({&scene, &prim});
      rtcSetGeometryUserData(geom, &impl.cutouts.back());
      rtcSetGeometryIntersectFilterFunction(geom, cutoutFilter);
      rtcSetGeometryOccludedFilterFunction(geom, cutoutFilter);
    }
    rtcCommitGeometry(geom);
    impl.geometryInstance.push_back(int(&inst - scene.instances.data()));  // ids are assigned in order
    impl.instanceGeometry[size_t(&inst - scene.instances.data())] = unsigned(impl.geometryInstance.size() - 1);
    impl.geometryMirrored.push_back(frameTransforms(inst.world).mirrored ? 1 : 0);
    impl.geometryPrimitive.push_back(&prim);
    rtcAttachGeometry(impl.scene, geom);
    rtcReleaseGeometry(geom);
    t->triangles_ += nt;
  }
  rtcCommitScene(impl.scene);
  if (!impl.error.empty()) {
    *error = impl.error;
    return nullptr;
  }
  return t;
}

std::unique_ptr<Tracer> Tracer::witness(const Scene& changed, const Tracer& unchanged, const Tracer* answers, std::atomic<bool>* met,
                                        int threads, std::string* error) {
  std::unique_ptr<Tracer> t = build(changed, threads, error);
  if (!t) return nullptr;
  t->unchanged_ = &unchanged;
  t->answers_ = answers;
  t->met_ = met;
  Bounds b = worldBounds(changed);
  if (b.empty()) b.lo = b.hi = {0.0, 0.0, 0.0};  // (nothing there: no ray hits it)
  // Grown by a margin past the float rounding of the box and of the slab test.
  const double margin =
      1e-4 * b.diagonal() +
      1e-6 * std::max({std::abs(b.lo[0]), std::abs(b.lo[1]), std::abs(b.lo[2]), std::abs(b.hi[0]), std::abs(b.hi[1]), std::abs(b.hi[2])}) +
      1e-30;
  for (int a = 0; a < 3; ++a) {
    t->impl_->lo[a] = float(b.lo[a] - margin);
    t->impl_->hi[a] = float(b.hi[a] + margin);
  }
  return t;
}

Tracer::~Tracer() = default;

bool Tracer::mayMeet(const float org[3], const float n[3]) const {
  if (!met_) return true;
  for (int c = 0; c < 8; ++c) {  // the cone behind the plane is convex: the box is inside when its corners are
    const double d[3] = {double((c & 1) ? impl_->hi[0] : impl_->lo[0]) - org[0], double((c & 2) ? impl_->hi[1] : impl_->lo[1]) - org[1],
                         double((c & 4) ? impl_->hi[2] : impl_->lo[2]) - org[2]};
    const double along = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
    if (along >= -1e-5 * std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])) return true;
  }
  return false;
}

// The test of `witness` (trace.h): the rays that can reach the change's bounds, their closest hits on it, and
// whether `unchanged` has a surface strictly before each.
void Tracer::watch(const Ray* rays, size_t count) const {
  if (!met_->load(std::memory_order_relaxed) && meetsChange(rays, count)) met_->store(true);
}

bool Tracer::meetsChange(const Ray* rays, size_t count) const {
  thread_local std::vector<Ray> near;
  thread_local std::vector<Hit> hits;
  near.clear();
  for (size_t i = 0; i < count; ++i)
    if (meetsBox(rays[i], impl_->lo, impl_->hi)) near.push_back(rays[i]);
  if (near.empty()) return false;
  hits.resize(near.size());
  intersectIn(*impl_, near.data(), near.size(), hits.data());
  size_t stops = 0;
  for (size_t j = 0; j < near.size(); ++j) {
    if (hits[j].instance < 0) continue;
    Ray r = near[j];
    r.tfar = std::nextafter(hits[j].t, -1.0f);  // [tnear, t): a surface at t itself may not come first
    if (!(r.tfar >= r.tnear)) return true;
    near[stops++] = r;
  }
  unchanged_->occluded(near.data(), stops);
  for (size_t j = 0; j < stops; ++j)
    if (!isOccluded(near[j])) return true;
  return false;
}

void Tracer::occluded(Ray* rays, size_t count, bool coherent) const {
  if (met_) {
    watch(rays, count);
    if (answers_) answers_->occluded(rays, count, coherent);
    return;
  }
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = coherent ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
  rtcOccluded1M(impl_->scene, &ctx, reinterpret_cast<RTCRay*>(rays), static_cast<unsigned>(count), sizeof(Ray));
}

Tracer::Hit Tracer::intersect(const Ray& ray) const {
  if (met_) {
    watch(&ray, 1);
    return answers_ ? answers_->intersect(ray) : Hit();
  }
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  std::memcpy(&rh.ray, &ray, sizeof(RTCRay));
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx, &rh);
  Hit h;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID || rh.hit.geomID >= impl_->geometryInstance.size()) return h;
  h.instance = impl_->geometryInstance[rh.hit.geomID];
  h.triangle = rh.hit.primID;
  h.u = rh.hit.u;
  h.v = rh.hit.v;
  h.t = rh.ray.tfar;
  return h;
}

void Tracer::intersect(const Ray* rays, size_t count, Hit* hits) const {
  if (met_) {
    watch(rays, count);
    if (answers_)
      answers_->intersect(rays, count, hits);
    else
      std::fill(hits, hits + count, Hit());
    return;
  }
  intersectIn(*impl_, rays, count, hits);
}

bool Tracer::behindSurface(const Ray& ray, int instance, const uint32_t own[3]) const {
  if (met_) {  // a segment of a few offsets: any surface of the change on it is a meeting
    if (!met_->load(std::memory_order_relaxed) && meetsBox(ray, impl_->lo, impl_->hi)) {
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      RTCRay r;
      std::memcpy(&r, &ray, sizeof(RTCRay));
      rtcOccluded1(impl_->scene, &ctx, &r);
      if (r.tfar < 0.0f) met_->store(true);
    }
    return answers_ ? answers_->behindSurface(ray, instance, own) : false;
  }
  ContactContext c;
  rtcInitIntersectContext(&c.ctx);
  c.ctx.filter = contactFilter;
  c.impl = impl_.get();
  c.ownGeometry = instance >= 0 && size_t(instance) < impl_->instanceGeometry.size() ? impl_->instanceGeometry[size_t(instance)]
                                                                                     : RTC_INVALID_GEOMETRY_ID;
  std::copy(own, own + 3, c.own);
  RTCRay r;
  std::memcpy(&r, &ray, sizeof(RTCRay));
  rtcOccluded1(impl_->scene, &c.ctx, &r);
  return r.tfar < 0.0f;
}

size_t Tracer::memoryBytes() const { return static_cast<size_t>(std::max(0LL, impl_->peakMemory.load())); }

}  // namespace prt

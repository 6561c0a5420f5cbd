// baker_state.h - what a Baker holds once created, and the two things the interreflection passes (bounce.h)
// take from the direct pass (bake.cpp): each vertex's ray setup and the direct pass itself. Internal to
// src/prt/bake: only bake.cpp and bounce.cpp include it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <vector>

#include "prt/bake/bake.h"
#include "prt/bake/trace.h"
#include "prt/math/sum_tree.h"
#include "prt/math/vec.h"
#include "prt/scene/scene.h"

namespace prt {
namespace bakestate {

// One trace order: for each ray of a vertex in the order they are traced, the slot its visibility is stored
// in (its sample's position in samples->traceOrder, the order of the projection's sum tree) and its
// direction (so that generating a ray reads the direction set contiguously). Views of State's storage.
struct TraceOrder {
  const uint32_t* slot = nullptr;
  const float* directions = nullptr;  // 3 per entry
};

// A coherent group: vertices of one instance traced together (BakeSettings::coherent).
struct Group {
  uint32_t instance;
  uint32_t first, count;  // range in State::order
  uint32_t local;         // index of the group within its instance
};

// The per-vertex ray setup: origin and the frame taking local sample directions to world space. Ray k of
// the vertex (in a TraceOrder) leaves org in direction f d_k.
struct VertexSetup {
  bool inRange = false;     // in the range being baked (the shard's vertices, unless a bounce pass needs others)
  bool valid = false;       // in range and bakeable (on a triangle, with a usable normal) and not in contact
  bool contact = false;     // its origin lies behind a surface it touches (bake.h, Contacts): zero transfer
  bool onTriangle = false;  // in range and a vertex of one of its primitive's triangles
  float org[3];
  float f[3][3];    // world frame Q G (float, for ray directions)
  double g[3][3];   // tangent frame in mesh-rotation coordinates (columns t', b', n)
  double fw[3][3];  // world frame Q G
};

}  // namespace bakestate

struct Baker::State {
  const Scene* scene = nullptr;
  BakeSettings settings;
  const Tracer* tracer = nullptr;  // ownTracer, or BakeTracing's
  std::unique_ptr<Tracer> ownTracer;
  const Tracer* probes = nullptr;                // the filled fit's edge probes (BakeTracing; tracer by default)
  const std::vector<uint8_t>* burial = nullptr;  // BakeTracing's: the filled fit's burial, per vertex of the scene
  std::unique_ptr<HemisphereSamples> samples;
  std::vector<uint32_t> identity;       // 0 .. N-1
  std::vector<uint32_t> positions;      // positions[k]: where sample k is in samples->traceOrder
  std::vector<float> sortedDirections;  // samples->directions in samples->traceOrder
  bakestate::TraceOrder plainOrder;     // sample index order: positions, samples->directions
  bakestate::TraceOrder traceOrder;     // samples->traceOrder: identity, sortedDirections
                                        // (plainOrder when sortRays is off)
  // The projection's rows in samples->traceOrder, [position][coefficient]: the table's (pi / N) Y_i(d_k) for
  // the standard projection, A_z^-1 times them for the optimal one (so c_local = A_z^-1 b_local is a sum of
  // rows, with no solve per vertex), with the partial sums of aligned blocks (sum_tree.h).
  SumTree sums;
  double gramCondition = 0.0;
  std::vector<FrameTransforms> frames;           // per instance
  std::vector<double> diagonals;                 // per instance
  std::vector<std::vector<Vec3f>> inward;        // per primitive
  std::vector<std::vector<uint8_t>> onTriangle;  // per primitive: 1 for a vertex of one of its triangles
  std::vector<size_t> firstVertex;               // per instance, in the output
  // Bounces only: per primitive, its albedo when constant over it (no texture, no COLOR_0), else albedoVaries.
  std::vector<std::array<float, 3>> albedo;
  std::vector<uint8_t> albedoVaries;
  // Coherent bakes only: vertex indices within their instance, group by group, and the groups with a vertex
  // in the shard. Otherwise every vertex of the shard is a group of its own, found from its index alone.
  std::vector<uint32_t> order;
  std::vector<bakestate::Group> groups;
  size_t groupCount = 0;  // groups.size(), or range.count
  size_t vertices = 0;
  VertexRange range;          // the shard's vertices (shardRange)
  std::vector<uint8_t> only;  // per instance, whether it is baked (bake()'s `instances`); empty: all
  bool bakes(size_t instance) const { return only.empty() || only[instance]; }
  bool keepGatherSource = false;  // Baker::keepGatherSource
};

namespace bakestate {

// Ray k of a vertex (its local direction d): from the direct pass's origin, in world direction f d.
inline Ray vertexRay(const VertexSetup& vs, const float* d, size_t k, float tfar) {
  return rayFrom(vs.org[0], vs.org[1], vs.org[2], vs.f[0][0] * d[0] + vs.f[0][1] * d[1] + vs.f[0][2] * d[2],
                 vs.f[1][0] * d[0] + vs.f[1][1] * d[1] + vs.f[1][2] * d[2], vs.f[2][0] * d[0] + vs.f[2][1] * d[1] + vs.f[2][2] * d[2], tfar,
                 unsigned(k));
}

// Calls fn(v, setup) for every vertex v (its index in the scene's vertices) of `range`, in parallel with the
// settings' thread count, each vertex once, from any thread; setup.inRange is true, setup.valid says
// whether the vertex can be baked. The setups are those of the direct pass (same origins, frames and
// angles). In coherent bakes (whose groups cover the shard only) range must be the shard's.
void forEachVertex(const Baker::State& st, const VertexRange& range, const std::function<void(size_t v, const VertexSetup& setup)>& fn);

// The direct (shadowed) pass over `range`: each vertex's coefficients, in the world frame or the bake's,
// into out[(v - range.first) * nc ...]. Returns the number of unbakeable vertices of the shard, per instance; the observer
// sees the shard's vertices. occludedBits, when given (zeroed, (samples + 63) / 64 words a vertex of the
// range): bit slot of vertex v's words set where its ray in that slot of traceOrder is occluded. flags, when given
// (a vertex of the shard each): kVertexUnbakeable set for the unbakeable vertices counted.
std::vector<size_t> directPass(const Baker::State& st, const VertexRange& range, bool world, float* out, BakeProgress* progress,
                               const VisibilityObserver* observer, std::vector<uint64_t>* occludedBits = nullptr, uint8_t* flags = nullptr);

}  // namespace bakestate
}  // namespace prt

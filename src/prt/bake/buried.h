// buried.h - vertices under or inside other geometry, and the filled fit (BakeSettings::fit = Fit::Filled, the
// default) that keeps their zero out of the visible surface around them. Internal to src/prt/bake (bake.cpp,
// bounce.cpp).
//
// Which vertices are buried. A vertex in contact (bake.h, Contacts), or one that sees no sky at all whose
// rays meet back faces more than a quarter of the time (PointTracer::kProbeRays of them, spread evenly: inside another
// object, or under a floor), holds no transfer of its own: its traced value is zero. A renderer interpolates
// vertex values across triangles, so a floor vertex under a box standing on it darkens the visible floor
// between the box's foot and the next vertex: the "teeth" along the foot of every object on a coarse floor.
// Only vertices without sky are probed (a vertex inside or under geometry sees none), which keeps the probe to
// the few that can be buried.
//
// The filled fit. Each buried vertex v takes, instead of its zero, the mean over its mesh edges (v, u) whose
// other end u is not buried of the transfer traced where the edge comes out into the open: the first point
// of the edge that is not buried, found by bisection (kFillSteps halvings: within 1/32 of the edge's length;
// each step a probe of PointTracer::kProbeRays closest hits; an edge buried up to its last 1/32 shows
// nothing of v and is left out), then traced with the bake's own rays and
// projection (point_tracer.h; with bounces, plus the final gather of the vertex passes, as lightmap texels
// do). The visible part of each triangle next to v then interpolates from the value at the contact line to
// the unburied vertices' own: no teeth, and the darkening at the foot of the object stays. Every other
// vertex keeps its point value bit for bit, so on meshes with no buried vertex the filled fit is point
// sampling. A buried vertex with no such edge (all its neighbours buried too: under the middle of a box) is
// seen nowhere and keeps its zero. The fill depends only on the vertex, its edges and the settings, never on
// the shard: a sharded bake merges to the single-machine one byte for byte. Its rays (a few per buried
// vertex) are not counted in BakeResult::rays, which is the vertices' own estimates (raysPerVertex).
#pragma once

#include <cstdint>
#include <vector>

#include "prt/bake/baker_state.h"
#include "prt/bake/point_tracer.h"

namespace prt {
namespace bakestate {

constexpr int kFillSteps = 5;  // bisection steps along an edge

enum Burial : uint8_t { kOpen = 0, kBuried = 1, kUnbakeable = 2 };  // kUnbakeable: on a triangle, without a usable normal

// The burial of each vertex of `range`, [v - range.first]: direct holds the direct pass's values of the range
// (stride floats a vertex, any frame; a vertex sees no sky exactly when all of them are zero).
std::vector<uint8_t> buriedVertices(const Baker::State& st, const VertexRange& range, const float* direct, size_t stride);

// The filled fit: replaces the values of range's kBuried vertices (burial as above, [v - range.first]) as
// described at the top. values: the range's stored values, channels x bands^2 a vertex, in the bake's frame
// (an optimal bake's c); bounce: the vertex passes' sum to gather with bounces, else null. Returns the number of
// vertices filled, per instance.
// flags (may be null; a vertex of range each): kVertexFilled set for the vertices filled.
std::vector<size_t> fillBuried(const Baker::State& st, const VertexRange& range, const std::vector<uint8_t>& burial,
                               const BounceSource* bounce, int channels, float* values, uint8_t* flags = nullptr);

}  // namespace bakestate
}  // namespace prt

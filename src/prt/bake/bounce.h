// bounce.h - interreflected transfer: the passes after the direct one of a bake with bounces > 0 (Sloan,
// Kautz and Snyder 2002, section 5, the "interreflected" transfer; D3DX's ComputeBounce).
//
// The stored transfer is t = t^0 + t^1 + ... + t^N: t^0 the shadowed transfer of the direct pass (bake.h),
// and pass k >= 1 the light that reaches the vertex after exactly k diffuse reflections,
//     t^k_i(p) = integral_H (1 - V(w)) (rho(q) / pi) t^(k-1)_i(q) max(0, n . w) dw,
// q the first surface hit in direction w, rho(q) its diffuse albedo (albedo.h, at the hit point), t^(k-1)(q)
// the previous pass's coefficients at q: the hit triangle's three vertex values mixed with the hit's
// barycentrics, across instances. Index i stays the distant light's basis function; there is no Y_i(w) at p.
// With the first B = bounceSamples of the direct pass's cosine-weighted directions (BakeSettings; 256 by
// default, a prefix of the scrambled Sobol set, itself well spread), the estimate is
//     t^k(p) = (1 / B) sum_{k < B: ray k hits q} rho(q) t^(k-1)(q)
// (the density cos / pi cancels the cosine and the pi of the integral; the 1/pi of rho / pi stays). Pass k
// reads pass k - 1 and writes pass k (Jacobi), each vertex's sum in the order of its rays, so the result is
// the same for any thread count. The receiver's own albedo is not in t (exit radiance = albedo/pi l . t, as
// for the direct part), so one bake serves any receiver colour; the hit surfaces' albedo is.
//  * Which side: a hit counts only on the front of the hit triangle (glTF: counter-clockwise in the mesh's
//    own coordinates, which stays the front under a mirroring node), since a vertex's transfer describes
//    the side its normal faces. A ray that meets a back face is occluded and brings no light, for single-
//    and double-sided materials alike (a double-sided sheet has one transfer per vertex, for its front).
//  * Frames: the passes run in world coordinates on the standard coefficients (the hemisphere's optimal fit
//    does not describe the indirect part, a function over the whole sphere: light from below the horizon
//    reaches p through q), so a bake with bounces uses the standard projection; the sum is rotated into
//    the mesh frame at the end when frame = mesh.
//  * Channels: a grey albedo everywhere (albedoIsGrey) gives one channel, any colour three (RGB), stored
//    [vertex][channel][coefficient]; t^0 is the same in each.
//  * Buried vertices (buried.h: under or inside other geometry) hold no transfer of their own, but a hit next
//    to one (the floor beside a box standing on it) mixes its value in. So what the gathers read at a buried
//    vertex is filled from its mesh neighbours (the mean of the unburied ones, then layer by layer inwards), in
//    every pass; its stored value is the filled fit's (buried.h) or, with --fit point, as traced.
//  * Rays: each pass traces again those of the direct pass's first B rays (same origins and directions) that
//    it found occluded, as closest-hit queries (the others escape and bring no light). The light a bounce
//    brings is smoother than the visibility of the direct pass, and a closest hit costs about 2.3 occlusion
//    rays: B = 256 of 1024 makes a pass about 0.6 x the direct one (tools/bench.md); nothing else is cached
//    between passes, so memory is that of the direct pass plus its occlusion bits (one a ray) and two passes'
//    coefficients. A sharded bake computes every pass but the last for the whole scene (the hit points can
//    be any vertex): sharding divides only the last pass.
#pragma once

#include "prt/bake/bake.h"

namespace prt {

// The whole bake with bounces, run by Baker::run when settings.bounces > 0: the direct pass and passes
// 1..bounces over every vertex of the scene (the last over the shard's only), summed and rotated into the
// settings' frame.
// Preconditions: st is a Baker's state (Baker::create, so settingsProblem accepted the settings: bounces in
// 1..kMaxBounces, the standard projection, not coherent; with the least-squares fit these are the passes it
// gathers from, vertex_fit.h); *result holds what Baker::run fills in
// before any pass (bands, instances, shard, rays).
// Sets result->coefficients (the shard's vertices, [vertex][channel][coefficient], the settings' frame),
// result->channels (1 or 3, as above), result->unbakeableVertices (the shard's; zero in every pass) and, with
// lightmaps (settings.lightmap.width > 0), the least-squares fit or st.keepGatherSource, result->gatherSource: t^0 + ... + t^(N-1) of every vertex of the
// scene in the world frame, [vertex][channel][coefficient] (point_tracer.h, BounceSource). progress (may be
// null) counts every pass's rays (raysTotal: all vertices' for passes 0..N-1, the shard's for pass N) and
// names the running pass; observer (may be null) sees the direct pass's visibility of the shard's vertices
// (bake.h, VisibilityObserver). Bit-identical for any thread count and shard split.
void runWithBounces(const Baker::State& st, BakeResult* result, BakeProgress* progress, const VisibilityObserver* observer);

}  // namespace prt

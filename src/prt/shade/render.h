// render.h - preview renders of a bake: the baked scene seen through its transfer under SH lighting.
//
// Per pixel, a primary ray (Embree, trace.h) finds the triangle; the per-vertex value is interpolated with
// the hit's barycentrics. For `shaded`, the value is the exit radiance
//     L_out = albedo / pi * sum_i l_i b_i
// with l the lighting (light.h) in the bake's frame and b the standard (full-sphere) transfer coefficients
// (an RGB bake, with bounces (bake.h): channel c of b with channel c of l; one channel serves all three):
//  * frame `world`: l = l_world; frame `mesh`: l = M(Q^T) l_world per instance, Q the rotation part of the
//    node's world matrix (bake.h), so world lighting reaches each instance in its own mesh frame;
//  * a standard bake stores b; an optimal bake stores c, whose reconstruction lives on the hemisphere H
//    around the vertex normal n, so the lighting integral is l^T A_n c = l . (A_n c), with
//    A_n = M(R) A_z M(R)^T (hemisphere.h; R any rotation taking +z to n, n in the bake's frame as the bake
//    computed it). renderer uses b = A_n c per vertex. For an unregularised optimal bake and lighting of
//    the bake's bands A_n c equals the standard b of the same samples, so both bakes render the same image.
//    Lighting of more bands: an optimal bake is shaded with all of them, l . (A_n^(L x B) c) (full-band
//    shading, engine_transfer.h), a standard one with its own (the rest of b is unknown). With `naiveDot`
//    the stored coefficients are dotted with l directly (what a renderer that ignores the projection shows).
// Since the shading is linear in the coefficients, the vertex radiance is computed once per vertex and
// interpolated, which equals interpolating the coefficients.
// Lightmaps (lightmap.h): a bake with lightmaps is shown through them (unless vertexValues): each texel is
// shaded as a vertex is (its stored coefficients, its normal for an optimal bake's A_n), and the image looks
// the texels' radiance up bilinearly at the hit's lightmap UV, as a GPU filters the lightmap (bilinear
// filtering commutes with the linear shading).
// `ao`: b_0 / (sqrt(pi)/2), the cosine-weighted visible fraction (with bounces plus the light they bring,
// per channel), clamped to [0, 1]. Rays pass through cut-out (MASK) surfaces as the bake's do (trace.h).
// `error`: a per-vertex value given by the caller (e.g. the relative hemisphere error, projection_error.h),
// in false colour from 0 (dark blue) to errorScale (yellow).
//
// Camera: by default it frames the world bounds of the scene from the (+x, +y, +z) octant (glTF +Y up);
// lookAt gives eye and target. Images: linear values (radiance, ao or error) and a display image (tone
// mapping with automatic exposure on the hit pixels, 2^exposure on top, ACES filmic curve, sRGB).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "prt/bake/bake.h"
#include "prt/scene/image.h"
#include "prt/shade/light.h"
#include "prt/shade/probe_light.h"
#include "prt/files/output.h"
#include "prt/scene/scene.h"

namespace prt {

enum class RenderShow { Shaded, Ao, Error };

struct RenderSettings {
  int width = 640, height = 480;
  int supersampling = 2;  // n x n rays per pixel
  RenderShow show = RenderShow::Shaded;
  bool naiveDot = false;  // dot the stored coefficients with the lighting, whatever the projection
  double albedo = -1.0;   // < 0: the materials' base colour (factor x texture x COLOR_0, albedo.h); else a flat grey
  bool lookAt = false;    // use eye and target instead of the automatic camera
  Vec3d eye{0, 0, 0}, target{0, 0, 0};
  double fovDeg = 40.0;       // vertical field of view
  double exposure = 0.0;      // stops on top of the automatic exposure
  double errorScale = 0.0;    // `error`: the value shown as the top of the colour ramp; 0: the maximum
  bool vertexValues = false;  // a bake with lightmaps: show its vertex values instead
};
std::string renderSettingsProblem(const RenderSettings& s);  // empty if valid, else naming the render option

// Checks that the bake was made from this scene (same instances: node, mesh, primitive, vertex count) and
// holds every vertex (not one shard of several).
std::string bakeSceneProblem(const StoredBake& bake, const Scene& scene);

// Per global vertex and channel, the standard coefficients of `bands` bands (0: the bake's) the renderer
// uses (b = A_n^(bands x bake) c for an optimal bake unless naiveDot, engine_transfer.h; the stored
// coefficients, truncated or padded with zeros, otherwise), [vertex][channel][coefficient], in the bake's frame.
std::vector<double> renderTransfer(const Scene& scene, const StoredBake& bake, bool naiveDot, int bands = 0);

// Per global vertex, the irradiance E = integral L(w) T(w) dw = sum_i l_i b_i (RGB; no albedo, no 1/pi) of the
// bake under the light, as a shaded render computes it: full band for an optimal bake (shadingBands), the
// light turned into each instance's frame for a mesh-frame bake, RGB transfer channel by channel.
std::vector<std::array<double, 3>> vertexIrradiance(const Scene& scene, const StoredBake& bake, const ShLight& light,
                                                    bool naiveDot = false);

// The bands a render shades with: for a shaded render of an optimal bake (not naiveDot) every band of the
// light (full-band shading, engine_transfer.h), else those both the bake and the light have.
int shadingBands(const StoredBake& bake, const ShLight* light, RenderShow show, bool naiveDot);

// Per texel of map (a lightmap of bake), the RGB value a render with s shows there ([texel][rgb]): for Shaded
// the exit radiance without the albedo (E / pi) under light, for Ao the clamped t_0 / (sqrt(pi)/2).
std::vector<float> lightmapRadiance(const Scene& scene, const StoredBake& bake, const Lightmap& map, const ShLight* light,
                                    const RenderSettings& s);

// Probe-lit spheres (`render --probes`): test objects where something that moves through the scene would be,
// each point shaded from a lit probe grid by probe_light.h's rule (exit radiance albedo/pi * E(n), n the exact
// normal of the sphere). They hide what is behind them and cast nothing on the scene, whose transfer was baked
// without them: what an engine shows of a dynamic object lit by probes.
struct ProbeSpheres {
  ProbeGrid grid;
  LitProbes lit;  // every probe of the grid
  std::vector<Vec3d> centres;
  double radius = 0.0;
  double albedo = 0.8;  // grey; RenderSettings::albedo instead when it is given (>= 0)
};

// Renders into *linear (3 channels). light may be null unless show == Shaded; vertexValues (one per
// global vertex) is needed for show == Error; spheres (shaded renders only) may be null. Returns false with
// *error on bad input.
bool render(const Scene& scene, const StoredBake& bake, const ShLight* light, const RenderSettings& s,
            const std::vector<float>* vertexValues, Image* linear, std::string* error, const ProbeSpheres* spheres = nullptr);

// The display image of a linear render: for Shaded, auto exposure + ACES + sRGB; else values as they are.
Image displayImage(const Image& linear, RenderShow show, double exposure);

}  // namespace prt

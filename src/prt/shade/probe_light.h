// probe_light.h - a probe bake (probes.h) lit by a distant light, and a surface shaded from the lit grid as
// engines shade what moves through a level (three.js's LightProbeGrid, the viewer's client; `render --probes`).
//
// Lighting: each probe's incident radiance L_in_i = sum_j T_ij l_j per RGB channel (a one-channel T serves each of
// the light's channels; the light's bands beyond the probes' lightBands are dropped, missing ones are zero), in
// the world frame and the project's SH basis (sh.h).
//
// Shading from a grid, the rule of three.js's LightProbeGrid (r187, lightprobes_pars_fragment):
//  * the grid's volume is a box of one cell per probe with the probes at the cells' centres: per axis of n > 1
//    probes spanning [lo, hi] the cell is s = (hi - lo) / (n - 1) and the box [lo - s/2, hi + s/2]; an axis of
//    one probe has the box [lo, hi] (s = hi - lo), or when lo = hi a cell as wide as the widest other axis's
//    (1 when every axis is a point);
//  * at a surface point p with unit normal n the grid is sampled at q = p + (s * n) / 2 (half a cell along the
//    normal, componentwise, against light leaking through walls thinner than a cell);
//  * q outside the box grown by 1% of a cell gets nothing from the grid (E = 0);
//  * L_in(q) by trilinear interpolation of the probes (q clamped to the outermost probes, probeStencil);
//  * the irradiance E(n) = integral L_in(w) max(0, n.w) dw = sum_l A_l sum_m L_lm Y_lm(n), with
//    A_l = sqrt(4 pi / (2l + 1)) z_l (z_l the clamped cosine's zonal coefficients, sh.h; A_0 = pi, A_1 = 2 pi/3,
//    A_2 = pi/4, A_3 = 0), each RGB channel clamped at 0. A Lambertian surface's exit radiance is albedo/pi * E.
// three.js shades with 3 bands (9 coefficients), in its SphericalHarmonics3 basis: the same functions without
// the Condon-Shortley phase, so the coefficients with odd m are negated on the way in. A lit grid of more bands
// is shaded here with all of them (A_l is 0 for odd l > 1 and small beyond: 1/24 of A_0 at l = 4).
#pragma once

#include <array>
#include <vector>

#include "prt/bake/probes.h"
#include "prt/math/vec.h"
#include "prt/shade/light.h"

namespace prt {

struct LitProbes {
  int bands = 0;
  size_t probes = 0;
  std::vector<float> rgb;  // [probe][coefficient][rgb]
};
// The probes (a whole bake or a shard's) lit by light.
void lightProbes(const ProbeResult& probes, const ShLight& light, LitProbes* out);

// The box a grid lights and its cell (see above).
struct ProbeVolume {
  std::array<double, 3> min{}, max{}, cell{};
};
ProbeVolume probeVolume(const ProbeGrid& grid);

// The RGB irradiance E at surface point p with unit normal n from a lit grid (every probe of it), by the rule
// above. Precondition: lit.probes is the grid's probe count.
std::array<double, 3> probeIrradiance(const ProbeGrid& grid, const ProbeVolume& volume, const LitProbes& lit, const Vec3d& p,
                                      const Vec3d& n);

}  // namespace prt

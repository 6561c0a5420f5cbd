// settings.h - every setting of a bake, declared once.
//
// BakeSettings is a plain struct of enums and numbers whose member initialisers are the defaults.
// forEachSetting() is the one list of them: for each field it gives its name in the manifest, its
// `prtbake bake` option, help text, range, whether it is part of the bake's identity and when it applies.
// Everything that names, checks, records or compares settings is driven from that list:
//   * the CLI's options (src/cli/main.cpp), their ranges and "applies to ... only" usage errors;
//   * settingsProblem()'s range checks (the checks between settings follow them, written out below);
//   * the manifest's fields, written and read (files/settings_json.h), the baked glTF's asset.extras.prtbake
//     and LIT.json's "bake" object (the same writer);
//   * merge's consistency check and compare's layout check (settingsDifference), info's settings line
//     (settingsText).
// Adding a setting is: a field here with its default, a line in forEachSetting, the code that uses it.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "prt/bake/albedo.h"
#include "prt/math/sh.h"

namespace prt {

// Optimal: least squares on the hemisphere (hemisphere.h). Standard: the plain projection. Auto: optimal,
// or standard with bounces (their interreflected part is a function over the whole sphere, which the
// hemisphere's optimal fit does not describe); resolved() turns it into one of the two before a bake, and a
// stored bake always records the one it used.
enum class Projection { Optimal, Standard, Auto };
// Sobol: the scrambled Sobol set of bake.cpp, step 1. Random: independent uniform random points instead
// (hashed from the seed), i.e. plain Monte Carlo cosine sampling, for comparisons of the error per ray.
enum class Sampler { Sobol, Random };
enum class Frame { Mesh, World };
// Point: each vertex's own transfer. LeastSquares: the vertex values whose interpolation fits the transfer
// over the whole surface (vertex_fit.h). Filled: each vertex's own, except buried vertices (under or inside
// other geometry), which take the transfer where their edges come out into the open (buried.h); for
// lightmaps, buried texels filled from their neighbours (lightmap.h), where point leaves them zero.
enum class Fit { Point, LeastSquares, Filled };

// The names of the enums' values (the CLI's and the manifest's); fromString is false for any other name.
const char* toString(Projection p);  // "optimal", "standard", "auto"
const char* toString(Frame f);       // "mesh", "world"
const char* toString(Sampler s);     // "sobol", "random"
const char* toString(Fit f);         // "point", "least-squares", "filled"
constexpr int valueCount(Projection) { return 3; }
constexpr int valueCount(Frame) { return 2; }
constexpr int valueCount(Sampler) { return 2; }
constexpr int valueCount(Fit) { return 3; }
constexpr int valueCount(AlbedoSource) { return 3; }
template <class E>
std::vector<std::string> valueNames() {
  std::vector<std::string> names;
  for (int k = 0; k < valueCount(E()); ++k) names.push_back(toString(E(k)));
  return names;
}
template <class E>
bool fromString(const std::string& name, E* out) {
  for (int k = 0; k < valueCount(E()); ++k)
    if (name == toString(E(k))) {
      *out = E(k);
      return true;
    }
  return false;
}

// Per-texel transfer in a lightmap UV set (lightmap.h); off while width is 0.
struct LightmapSettings {
  int width = 0, height = 0;      // texels, 1..kMaxLightmapSize each
  int uvSet = 1;                  // TEXCOORD_n, 0 or 1 (glTF's convention for lightmaps: 1)
  Fit fit = Fit::Filled;          // filled, point: one bake point per texel; least squares: the bilinear fit (lightmap.h)
  int padding = 2;                // gutter texels filled around every chart, 0..kMaxLightmapPadding
  bool ignoreNormalMaps = false;  // bake every texel for the interpolated vertex normal, not its normal map (lightmap.h)
};
constexpr int kMaxLightmapSize = 8192;
constexpr int kMaxLightmapPadding = 64;
constexpr int kMaxBounces = 16;
constexpr int kCoherentGroup = 16;
constexpr int kMaxSamples = 1 << 20;
constexpr int kMaxSurfaceSamples = 64;
// The bounce passes' rays per vertex when BakeSettings::bounceSamples is 0 (at most samples): the light they
// carry is smooth, and a pass of 256 closest hits costs about 0.6 x the direct pass of 1024 occlusion rays
// (tools/bench.md, bounce samples).
constexpr int kDefaultBounceSamples = 256;

// Every setting of a bake, with its default (forEachSetting says what each one is).
struct BakeSettings {
  int bands = 3;
  int samples = 1024;
  Projection projection = Projection::Auto;
  Frame frame = Frame::Mesh;
  uint64_t seed = 0;
  int threads = 0;  // 0: all cores. Never changes the result.
  int scene = -1;   // glTF scene; -1: the file's default scene, else scene 0
  double originOffset = 1e-5;
  bool coherent = false;
  bool sortRays = true;  // trace a vertex's rays in traceOrder (bake.h); never changes the result
  Sampler sampler = Sampler::Sobol;
  double regularization = 0.0;
  int shard = 0, shards = 1;  // bake only shard `shard` of `shards` (bake.h, shardRange); never changes a value
  int bounces = 0;
  int bounceSamples = 0;     // rays per vertex in each bounce pass, the first of its samples; 0: kDefaultBounceSamples
                             // or samples if fewer (resolved)
  double maxDistance = 0.0;  // surfaces farther than this along a ray (world units) are not there; 0: no limit
  AlbedoSettings albedo;     // the hit surfaces' albedo in the bounce passes
  Fit fit = Fit::Filled;
  int surfaceSamples = 4;
  double smoothness = 0.01;
  LightmapSettings lightmap;
};

// The settings with Projection::Auto replaced by the projection it stands for, and with bounces a zero
// bounceSamples by the count it stands for.
BakeSettings resolved(BakeSettings s);

// The rays a bake traces per vertex, as its stats count them (s resolved): samples, plus bounceSamples per
// bounce pass (each re-traces only those of them the direct pass found occluded, but all are counted); for the
// least-squares fit surfaceSamples x samples, plus with bounces those of the vertex passes it gathers from.
uint64_t raysPerVertex(const BakeSettings& s);

// How far a bake's rays reach (world units): maxDistance, or infinity when it is 0. Every ray of the vertex, texel
// and bounce passes and of the buried-point probes ends there (D3DX's maximum intersection distance: transfer
// local to D, what level bakes use); the contact test's short rays are their own.
float rayLength(const BakeSettings& s);

// What the list says of one setting.
enum SettingFlags : unsigned {
  kIdentity = 1,  // part of what the bake is: recorded in the manifest and the baked glTF, read back, and
                  // shards that merge must agree on it (else it is a run-time choice: threads, shards)
  kMeaning = 2,   // defines what the stored numbers mean: compare refuses two bakes that differ in it
  kRequired = 4,  // the manifest must have it where it applies (others, absent: the default; older manifests)
  kOmitZero = 8   // recorded only when it is not zero (an enum: not its first value); absent, it reads as zero
};
constexpr double kUnbounded = std::numeric_limits<double>::infinity();
struct SettingInfo {
  const char* key;     // the manifest's field: "bands", "fit.surfaceSamples" (member of the object "fit")
  const char* option;  // `prtbake bake`'s option; nullptr: set through another one (--lightmap SIZE, --shard I/N)
  const char* help;
  double lo, hi;                         // numbers: the range [lo, hi] (hi kUnbounded: none; doubles are also finite)
  unsigned flags;                        // SettingFlags
  bool (*applies)(const BakeSettings&);  // when the setting means something (nullptr: always); where it does not,
                                         // it is neither recorded nor accepted on the command line
  const char* appliesTo;                 // that condition, for messages ("--bounces > 0")
};

namespace settings_detail {
inline bool withBounces(const BakeSettings& s) { return s.bounces > 0; }
inline bool constantAlbedo(const BakeSettings& s) { return s.bounces > 0 && s.albedo.source == AlbedoSource::Constant; }
inline bool optimal(const BakeSettings& s) { return s.projection != Projection::Standard; }
inline bool withLightmaps(const BakeSettings& s) { return s.lightmap.width > 0; }
inline bool withFit(const BakeSettings& s) {
  return s.fit == Fit::LeastSquares || (s.lightmap.width > 0 && s.lightmap.fit == Fit::LeastSquares);
}
}  // namespace settings_detail

// Calls visit(info, field) for every setting of s, in this order (the CLI's, the manifest's, info's). S is
// BakeSettings or const BakeSettings; field is an int, uint64_t, double, bool or one of the enums above.
template <class S, class Visit>
void forEachSetting(S& s, Visit&& visit) {
  using namespace settings_detail;
  constexpr unsigned kId = kIdentity, kReq = kIdentity | kRequired, kMean = kIdentity | kRequired | kMeaning;
  const double kInt = double(INT32_MAX);
  visit(SettingInfo{"bands", "--bands", "SH bands N (N^2 coefficients)", 1, kMaxBands, kMean, nullptr, nullptr}, s.bands);
  visit(SettingInfo{"samples", "--samples", "rays per vertex (and per texel)", 1, kMaxSamples, kReq, nullptr, nullptr}, s.samples);
  visit(SettingInfo{"projection", "--projection",
                    "optimal (least squares on the hemisphere), standard, or auto: optimal, standard with --bounces", 0, 0, kMean, nullptr,
                    nullptr},
        s.projection);
  visit(SettingInfo{"frame", "--frame", "coefficient frame: mesh (the primitive's own axes) or world", 0, 0, kMean, nullptr, nullptr},
        s.frame);
  visit(SettingInfo{"seed", "--seed", "sampling seed", 0, 0, kReq, nullptr, nullptr}, s.seed);
  visit(SettingInfo{"threads", "--threads", "worker threads (0: all cores); never changes the result", 0, kInt, 0, nullptr, nullptr},
        s.threads);
  visit(SettingInfo{"scene", "--scene", "glTF scene index (-1: the file's default scene, else 0)", -1, kInt, kId, nullptr, nullptr},
        s.scene);
  visit(SettingInfo{"originOffset", "--origin-offset", "ray origin offset, relative to the size of the vertex's instance (bake.h)", 0,
                    kUnbounded, kId, nullptr, nullptr},
        s.originOffset);
  visit(SettingInfo{"sampler", "--sampler", "direction set: sobol (scrambled Sobol) or random (plain Monte Carlo)", 0, 0, kId, nullptr,
                    nullptr},
        s.sampler);
  visit(SettingInfo{"coherent", "--coherent", "trace groups of neighbouring vertices as coherent streams (see README)", 0, 0, kId, nullptr,
                    nullptr},
        s.coherent);
  visit(SettingInfo{"sortRays", nullptr, "trace each vertex's rays in Morton order; never changes the result", 0, 0, 0, nullptr, nullptr},
        s.sortRays);
  visit(SettingInfo{"regularization", "--regularization", "lambda > 0: regularised optimal projection (A + lambda I)^-1 b", 0, kUnbounded,
                    kId | kOmitZero, optimal, "the optimal projection"},
        s.regularization);
  visit(SettingInfo{"shard", nullptr, "bake only shard I of N (--shard I/N)", 0, kInt, 0, nullptr, nullptr}, s.shard);
  visit(SettingInfo{"shards", nullptr, "the number of shards N (--shard I/N)", 1, kInt, 0, nullptr, nullptr}, s.shards);
  visit(SettingInfo{"bounces", "--bounces", "interreflection passes after the direct one (README, Bounces)", 0, kMaxBounces,
                    kId | kOmitZero, nullptr, nullptr},
        s.bounces);
  visit(SettingInfo{"bounceSamples", "--bounce-samples",
                    "rays per vertex in each bounce pass, the first of its --samples (0: 256, or --samples if fewer)", 0, kMaxSamples, kId,
                    withBounces, "--bounces"},
        s.bounceSamples);
  visit(SettingInfo{"maxDistance", "--max-distance", "surfaces farther than this along a ray (world units) do not occlude (0: none)", 0,
                    kUnbounded, kId | kOmitZero, nullptr, nullptr},
        s.maxDistance);
  visit(
      SettingInfo{"albedo.source", "--albedo-source", "the bounces' albedo: material (base colour x (1 - metallic)), base-color, constant",
                  0, 0, kReq, withBounces, "--bounces"},
      s.albedo.source);
  visit(SettingInfo{"albedo.constant", "--albedo-constant", "the grey albedo of --albedo-source constant", 0, 1, kReq, constantAlbedo,
                    "--bounces with --albedo-source constant"},
        s.albedo.constant);
  visit(SettingInfo{"fit.method", "--fit",
                    "vertex values: filled (each vertex's transfer, buried ones filled from where their edges come out into the open), "
                    "point, or least-squares (fitted over the surface)",
                    0, 0, kId | kOmitZero, nullptr, nullptr},
        s.fit);
  visit(SettingInfo{"fit.surfaceSamples", "--surface-samples", "least squares: traced points per vertex (per texel)", 1, kMaxSurfaceSamples,
                    kId, withFit, "--fit least-squares or --lightmap-fit least-squares"},
        s.surfaceSamples);
  visit(SettingInfo{"fit.smoothness", "--smoothness", "least squares: weight of the edge smoothness term", 0, kUnbounded, kId, withFit,
                    "--fit least-squares or --lightmap-fit least-squares"},
        s.smoothness);
  visit(SettingInfo{"lightmaps.width", nullptr, "lightmap texels across (--lightmap WxH)", 0, kMaxLightmapSize, kMean, withLightmaps,
                    "--lightmap"},
        s.lightmap.width);
  visit(SettingInfo{"lightmaps.height", nullptr, "lightmap texels down (--lightmap WxH)", 0, kMaxLightmapSize, kMean, withLightmaps,
                    "--lightmap"},
        s.lightmap.height);
  visit(SettingInfo{"lightmaps.uvSet", "--lightmap-uv", "the lightmap's UV set: 1 (TEXCOORD_1) or 0", 0, 1, kMean, withLightmaps,
                    "--lightmap"},
        s.lightmap.uvSet);
  visit(
      SettingInfo{
          "lightmaps.fit", "--lightmap-fit",
          "texel values: filled (one bake point per texel, buried ones filled from neighbours), point, or least-squares (bilinear fit)", 0,
          0, kReq, withLightmaps, "--lightmap"},
      s.lightmap.fit);
  visit(SettingInfo{"lightmaps.padding", "--lightmap-padding", "gutter texels filled around the charts", 0, kMaxLightmapPadding, kMean,
                    withLightmaps, "--lightmap"},
        s.lightmap.padding);
  visit(SettingInfo{"lightmaps.ignoreNormalMaps", "--ignore-normal-maps",
                    "bake each texel for the interpolated vertex normal, not for its material's normalTexture", 0, 0, kId | kOmitZero,
                    withLightmaps, "--lightmap"},
        s.lightmap.ignoreNormalMaps);
}

// Whether a setting is recorded for settings s: it is part of the identity, applies, and is not an omitted zero.
template <class T>
bool recorded(const SettingInfo& info, const BakeSettings& s, const T& value) {
  if (!(info.flags & kIdentity) || (info.applies && !info.applies(s))) return false;
  return !((info.flags & kOmitZero) && value == T{});
}

// A setting's value as text: numbers as %.17g (integers exactly), enums by name, bools true/false.
std::string settingText(int v);
std::string settingText(uint64_t v);
std::string settingText(double v);
std::string settingText(bool v);
template <class E>
std::string settingText(E v) {
  return toString(v);
}

// An empty string if the settings are valid, else what is wrong with them, naming the setting by its
// `prtbake bake` option: first each one's range (the list), then the rules between them.
std::string settingsProblem(const BakeSettings& s);

// The settings (with all of `flags`) whose values differ between a and b, in the list's order, as text.
struct SettingDifference {
  std::string key, a, b;
};
std::vector<SettingDifference> settingDifferences(const BakeSettings& a, const BakeSettings& b, unsigned flags = kIdentity);
// The first of them as "KEY B differs from A" (merge's message), or "" when none differs.
std::string settingsDifference(const BakeSettings& a, const BakeSettings& b, unsigned flags = kIdentity);

// The recorded settings as "key value, key value, ..." (info).
std::string settingsText(const BakeSettings& s);

// "interreflected-diffuse-transfer" with bounces, else "shadowed-diffuse-transfer": the manifest's quantity.
const char* transferQuantity(const BakeSettings& s);

}  // namespace prt

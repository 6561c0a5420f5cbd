// jobs.h - the subcommands that read a bake and the scene it was made of: `prtbake render` and `prtbake
// error`, each a plain job struct and a function that loads, checks, computes and writes. The CLI parses
// into the structs; tests call the functions too.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "prt/files/output.h"
#include "prt/bake/projection_error.h"
#include "prt/shade/render.h"
#include "prt/gltf/gltf_loader.h"
#include "prt/scene/scene.h"

namespace prt {

// Reads a bake and loads the glTF scene it was made of (the manifest's `scene`), and checks that they
// match (bakeSceneProblem). Returns false with *error naming the file and the problem. document (if not null):
// the scene's file as the loader read it, for a baked glTF written from it (gltf/document.h).
bool loadBakeAndScene(const std::string& bakePath, const std::string& scenePath, const std::string& assetRoot, StoredBake* bake,
                      Scene* scene, std::string* error, Surfaces surfaces = Surfaces::Cutouts,
                      std::shared_ptr<const LoadedDocument>* document = nullptr);

// `prtbake render`: loads everything, renders, writes output (.png/.jpg: display image; .exr/.hdr: linear).
// With probes (`--probes PROBES.json`, a whole grid bake of the same input): probe-lit spheres (render.h) at
// sphereCentres (none given: one at the grid's centre), of sphereRadius (0: 4% of the scene's world diagonal),
// the grid lit by the same light as the scene.
struct RenderJob {
  std::string bake, scene, light, output;
  std::string assetRoot;  // LoadOptions::assetRoot of the scene
  RenderSettings settings;
  std::string probes;
  std::vector<Vec3d> sphereCentres;
  double sphereRadius = 0.0;
};
// Empty, or what is wrong with the job itself, before any file is read: its settings, the output's name and
// format, a shaded render without a light, an output that is one of the files the job names. runRender
// starts with it; the CLI calls it to tell a wrong command line (exit 2) from a failed render.
std::string renderJobProblem(const RenderJob& job);
bool runRender(const RenderJob& job, std::string* error, std::string* summary);

// `prtbake error BAKE.json --scene IN.gltf`: loads both, checks that they match, re-traces with the bake's
// settings, and reports per instance and overall (text in *report). The bake's own coefficients are
// compared with the re-run's: maxDeviation is the largest absolute difference (0 for an unchanged input).
//
// With a light (--light LIGHT.json) the report adds the shading error at equal storage: per instance and
// overall, the relative RMS (over vertices and RGB) of the irradiance E (render.h, vertexIrradiance) of the
// standard bake (its own bands), the optimal and the regularised one (full band) of the bake's settings,
// against a reference: a standard bake of the light's bands with referenceSamples rays (0: 16 x the bake's, at
// most 65,536; another seed), whose l . b is the exact integral of the band-limited light for its rays. Bakes
// with bounces are refused there (the projections differ only in the direct part).
struct ErrorJob {
  std::string bake, scene;
  std::string assetRoot;  // LoadOptions::assetRoot of the scene
  double lambda = -1.0;   // of the regularised column; < 0: the bake's own if it is regularised, else 1e-3
  int threads = 0;        // worker threads (0: all cores)
  std::string light;      // optional: also the shading error under this light
  int referenceSamples = 0;
};
// shading (with job.light): per global vertex, |E - E_ref| / |E_ref| (RGB norms) of the standard, optimal and
// regularised shading, for render's error view (`render --show error --light`).
bool runError(const ErrorJob& job, ProjectionErrorResult* result, double* maxDeviation, std::string* report, std::string* error,
              std::array<std::vector<float>, 3>* shading = nullptr);

}  // namespace prt

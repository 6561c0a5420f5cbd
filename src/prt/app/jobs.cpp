// jobs.cpp - see jobs.h.
#include "prt/app/jobs.h"
#include "prt/scene/paths.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "prt/bake/trace.h"
#include "prt/files/probe_files.h"
#include "prt/gltf/gltf_loader.h"
#include "prt/shade/light.h"

namespace prt {

namespace {

std::string lowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

}  // namespace

std::string renderJobProblem(const RenderJob& job) {
  std::string bad = renderSettingsProblem(job.settings);
  if (!bad.empty()) return bad;
  if (job.output.empty()) return "-o: empty file name";
  std::vector<std::string> inputs{job.bake, bufferPathFor(job.bake), job.scene};
  if (!job.light.empty()) inputs.push_back(job.light);
  if (!job.probes.empty()) inputs.insert(inputs.end(), {job.probes, bufferPathFor(job.probes)});
  bad = outputClobbersInputProblem({job.output}, inputs);
  if (!bad.empty()) return bad;
  const std::string ext = lowerExtension(job.output);
  if (ext != ".png" && ext != ".jpg" && ext != ".jpeg" && ext != ".bmp" && ext != ".tga" && ext != ".exr" && ext != ".hdr")
    return job.output + ": the image must be .png, .jpg, .bmp or .tga (tone-mapped) or .exr or .hdr (linear)";
  if (job.settings.show == RenderShow::Shaded && job.light.empty())
    return "shaded rendering needs --light LIGHT.json (or use --show ao / --show error)";
  if (job.probes.empty() && (!job.sphereCentres.empty() || job.sphereRadius != 0)) return "--sphere-at and --sphere-radius need --probes";
  if (!job.probes.empty() && job.settings.show != RenderShow::Shaded) return "--probes draws probe-lit spheres in shaded renders only";
  if (!(job.sphereRadius >= 0) || !std::isfinite(job.sphereRadius))
    return "--sphere-radius must be finite and >= 0 (0: 4% of the scene's diagonal)";
  for (const Vec3d& c : job.sphereCentres)
    if (!(std::abs(c.x) <= kMaxTraceCoordinate && std::abs(c.y) <= kMaxTraceCoordinate && std::abs(c.z) <= kMaxTraceCoordinate))
      return "--sphere-at: a centre beyond the +-1e18 that can be traced";
  return std::string();
}

namespace {
// The probe-lit spheres of a render job: its probes (a whole grid bake of the bake's input) lit by light.
bool loadProbeSpheres(const RenderJob& job, const StoredBake& bake, const Scene& scene, const ShLight& light, ProbeSpheres* out,
                      std::string* error) {
  StoredProbes probes;
  if (!readProbes(job.probes, &probes, error)) return false;
  std::string bad;
  if (!probes.hasGrid)
    bad = "the probes are a point list: probe-lit spheres need a grid (prtbake probes --grid or --spacing)";
  else if (probes.sharded)
    bad = "a shard holds only part of the grid: merge the shards first (prtbake merge)";
  else if (probes.input != bake.input)
    bad = "the probes were baked from " + probes.input + ", the bake from " + bake.input;
  if (!bad.empty()) {
    *error = job.probes + ": " + bad;
    return false;
  }
  out->grid = probes.grid;
  lightProbes(probes.result, light, &out->lit);
  out->centres = job.sphereCentres;
  if (out->centres.empty())
    out->centres.push_back(0.5 * (Vec3d{probes.grid.lo[0], probes.grid.lo[1], probes.grid.lo[2]} +
                                  Vec3d{probes.grid.hi[0], probes.grid.hi[1], probes.grid.hi[2]}));
  out->radius = job.sphereRadius > 0 ? job.sphereRadius : 0.04 * worldBounds(scene).diagonal();
  return true;
}
}  // namespace

bool loadBakeAndScene(const std::string& bakePath, const std::string& scenePath, const std::string& assetRoot, StoredBake* bake,
                      Scene* scene, std::string* error, Surfaces surfaces, std::shared_ptr<const LoadedDocument>* document) {
  if (!readBake(bakePath, bake, error)) return false;
  LoadOptions lo;
  lo.surfaces = surfaces;
  lo.texcoords = !bake->result.lightmaps.empty();  // the lightmaps' UVs
  lo.scene = bake->settings.scene;                 // the glTF scene the bake was made of
  lo.assetRoot = assetRoot;
  if (!loadGltf(scenePath, lo, scene, error, document)) return false;
  const std::string mismatch = bakeSceneProblem(*bake, *scene);
  if (!mismatch.empty()) {
    *error = bakePath + ": " + mismatch + " (of " + scenePath + ")";
    return false;
  }
  return true;
}

bool runRender(const RenderJob& job, std::string* error, std::string* summary) {
  *error = renderJobProblem(job);
  if (error->empty()) *error = outputsWritableProblem({job.output});
  if (!error->empty()) return false;
  StoredBake bake;
  Scene scene;
  // A shaded render shows the materials' base colour as authored: their textures and COLOR_0 too.
  const Surfaces surfaces = job.settings.show == RenderShow::Shaded && job.settings.albedo < 0 ? Surfaces::All : Surfaces::Cutouts;
  if (!loadBakeAndScene(job.bake, job.scene, job.assetRoot, &bake, &scene, error, surfaces)) return false;
  {
    // The image may not be written over anything this command reads (say, the scene's own texture).
    std::vector<std::string> inputs = scene.files;
    inputs.push_back(job.bake);
    inputs.push_back(bake.bufferPath);
    for (const std::string& uri : bake.lightmapUris) inputs.push_back(folderOf(job.bake) + uri);
    if (!job.light.empty()) inputs.push_back(job.light);
    if (!job.probes.empty()) inputs.insert(inputs.end(), {job.probes, bufferPathFor(job.probes)});
    const std::string clash = outputClobbersInputProblem({job.output}, inputs);
    if (!clash.empty()) {
      *error = clash;
      return false;
    }
  }
  ShLight light;
  if (job.settings.show == RenderShow::Shaded && !readLight(job.light, &light, error)) return false;
  ProbeSpheres spheres;
  if (!job.probes.empty() && !loadProbeSpheres(job, bake, scene, light, &spheres, error)) return false;
  std::vector<float> values;
  char line[256];
  summary->clear();
  if (job.settings.show == RenderShow::Error) {
    ProjectionErrorResult pe;
    double dev = 0.0;
    std::string report;
    ErrorJob ej;
    ej.bake = job.bake;
    ej.scene = job.scene;
    ej.assetRoot = job.assetRoot;
    if (bake.settings.regularization > 0) ej.lambda = bake.settings.regularization;  // the stored projection's own lambda
    // With a light: the shading error of the stored projection (full band for optimal ones) instead.
    ej.light = job.light;
    std::array<std::vector<float>, 3> shading;
    if (!runError(ej, &pe, &dev, &report, error, &shading)) return false;
    const int k = bake.settings.projection == Projection::Standard ? 0 : (bake.settings.regularization > 0 ? 2 : 1);
    values = !job.light.empty() ? shading[size_t(k)] : k == 0 ? pe.standard : (k == 2 ? pe.regularized : pe.optimal);
    float top = 0.0f;
    for (float v : values) top = std::max(top, v);
    std::snprintf(line, sizeof line, "error view: relative %s of the stored %s projection, 0 (dark blue) to %.3g (yellow)\n",
                  job.light.empty() ? "hemisphere L2 error" : "shading error", toString(bake.settings.projection),
                  job.settings.errorScale > 0 ? job.settings.errorScale : double(top));
    *summary += line;
  }
  Image img;
  if (!render(scene, bake, &light, job.settings, &values, &img, error, job.probes.empty() ? nullptr : &spheres)) {
    *error = job.output + ": " + *error;
    return false;
  }
  const std::string ext = lowerExtension(job.output);
  const bool linearOut = ext == ".exr" || ext == ".hdr";
  if (!writeImage(job.output, linearOut ? img : displayImage(img, job.settings.show, job.settings.exposure), error)) return false;
  std::snprintf(line, sizeof line, "%dx%d %s render of %s -> %s\n", img.width, img.height,
                job.settings.show == RenderShow::Shaded ? (job.settings.naiveDot ? "shaded (naive dot)" : "shaded")
                : job.settings.show == RenderShow::Ao   ? "ao"
                                                        : "error",
                job.bake.c_str(), job.output.c_str());
  *summary += line;
  if (!job.probes.empty()) {
    std::snprintf(line, sizeof line, "%zu probe-lit sphere(s) of radius %.4g from %s\n", spheres.centres.size(), spheres.radius,
                  job.probes.c_str());
    *summary += line;
  }
  return true;
}

namespace {

// The shading-error table of runError (jobs.h, ErrorJob): appended to *out.
bool shadingError(const Scene& scene, const StoredBake& files, const ErrorJob& job, double lambda, std::string* out, std::string* error,
                  std::array<std::vector<float>, 3>* perVertex) {
  ShLight light;
  if (!readLight(job.light, &light, error)) return false;
  if (files.settings.bounces > 0) {
    *error = job.bake + ": the shading error compares the projections of shadowed transfer; this bake has " +
             std::to_string(files.settings.bounces) + " bounce(s)";
    return false;
  }
  BakeSettings s = files.settings;
  s.threads = job.threads;
  s.lightmap = LightmapSettings();  // the shading error is measured at the vertices
  BakeSettings rs = s;
  rs.projection = Projection::Standard;
  rs.regularization = 0.0;
  rs.bands = light.bands;
  rs.samples = job.referenceSamples > 0 ? job.referenceSamples : std::min(65536, 16 * s.samples);
  rs.seed = s.seed + 1;
  auto irradiance = [&](const BakeSettings& bs, std::vector<std::array<double, 3>>* e) {
    BakeResult r;
    if (!bake(scene, bs, &r, error)) return false;
    *e = vertexIrradiance(scene, storedBake(bs, std::move(r)), light);
    return true;
  };
  std::vector<std::array<double, 3>> ref, est[3];
  if (!irradiance(rs, &ref)) return false;
  const char* names[3] = {"standard", "optimal", "regularized"};
  for (int k = 0; k < 3; ++k) {
    BakeSettings bs = s;
    bs.projection = k == 0 ? Projection::Standard : Projection::Optimal;
    bs.regularization = k == 2 ? lambda : 0.0;
    if (!irradiance(bs, &est[k])) return false;
  }
  char line[256];
  std::snprintf(line, sizeof line,
                "shading error under %s (%d bands): relative RMS of the irradiance against a %d-ray reference, at %d bands of storage\n",
                job.light.c_str(), light.bands, rs.samples, s.bands);
  *out += line;
  std::snprintf(line, sizeof line, "%-10s %8s %10s %10s %12s   (standard: %d light bands; optimal, regularized: %d)\n", "instance",
                "vertices", names[0], names[1], names[2], std::min(s.bands, light.bands), light.bands);
  *out += line;
  auto row = [&](const std::string& name, size_t first, size_t count) {
    double err[3] = {0, 0, 0}, norm = 0;
    for (size_t v = first; v < first + count; ++v)
      for (int c = 0; c < 3; ++c) {
        norm += ref[v][size_t(c)] * ref[v][size_t(c)];
        for (int k = 0; k < 3; ++k) err[k] += std::pow(est[k][v][size_t(c)] - ref[v][size_t(c)], 2);
      }
    auto rel = [&](double e2) { return norm > 0 ? std::sqrt(e2 / norm) : 0.0; };
    std::snprintf(line, sizeof line, "%-10s %8zu %10.5f %10.5f %12.5f\n", name.c_str(), count, rel(err[0]), rel(err[1]), rel(err[2]));
    *out += line;
  };
  for (size_t i = 0; i < files.result.instances.size(); ++i)
    row("#" + std::to_string(i), files.result.instances[i].firstVertex, files.result.instances[i].vertexCount);
  row("overall", 0, files.result.vertices);
  if (perVertex)
    for (int k = 0; k < 3; ++k) {
      (*perVertex)[size_t(k)].assign(ref.size(), 0.0f);
      for (size_t v = 0; v < ref.size(); ++v) {
        double d = 0, n = 0;
        for (int c = 0; c < 3; ++c) d += std::pow(est[k][v][size_t(c)] - ref[v][size_t(c)], 2), n += std::pow(ref[v][size_t(c)], 2);
        (*perVertex)[size_t(k)][v] = n > 0 ? float(std::sqrt(d / n)) : 0.0f;
      }
    }
  return true;
}

}  // namespace

bool runError(const ErrorJob& job, ProjectionErrorResult* result, double* maxDeviation, std::string* report, std::string* error,
              std::array<std::vector<float>, 3>* shading) {
  StoredBake files;
  Scene scene;
  if (!loadBakeAndScene(job.bake, job.scene, job.assetRoot, &files, &scene, error)) return false;
  BakeSettings s = files.settings;
  s.threads = job.threads;
  s.lightmap = LightmapSettings();  // measured at the vertices; a bake's lightmaps are not re-traced
  // The hemisphere projections approximate the shadowed transfer T; a bake with bounces is measured on its
  // direct part (the re-trace without bounces), and its stored sum is not compared with it.
  const bool bounced = s.bounces > 0;
  s.bounces = 0;
  // A least-squares bake's vertex values are a fit over the surface, not the vertices' own transfer: the
  // projections are measured at the vertices (point sampling) and the stored values are not compared.
  const bool fitted = s.fit == Fit::LeastSquares;
  if (fitted) s.fit = Fit::Point;
  const double lambda = job.lambda >= 0.0 ? job.lambda : files.settings.regularization > 0.0 ? files.settings.regularization : 1e-3;
  if (!computeProjectionError(scene, s, lambda, result, error)) return false;
  double dev = 0.0;
  for (size_t i = 0; !bounced && !fitted && i < files.result.coefficients.size() && i < result->bake.coefficients.size(); ++i)
    dev = std::max(dev, double(std::abs(files.result.coefficients[i] - result->bake.coefficients[i])));
  *maxDeviation = dev;

  char line[512];
  std::string& out = *report;
  out.clear();
  const std::string stored = files.settings.regularization > 0.0
                                 ? "optimal projection regularised with lambda = " + formatted("%g", files.settings.regularization)
                                 : std::string(toString(files.settings.projection)) + " projection";
  std::snprintf(line, sizeof line, "%s: %d bands, %d samples, seed %llu (%s stored)\n", job.bake.c_str(), files.result.bands,
                files.settings.samples, static_cast<unsigned long long>(files.settings.seed), stored.c_str());
  out += line;
  out += "relative hemisphere L2 error |T - c.Y| / |T|, and RMS coefficient norm |c|\n";
  std::snprintf(line, sizeof line, "%-10s %8s %10s %10s %12s %10s %10s %12s\n", "instance", "vertices", "standard", "optimal",
                "regularized", "|c| std", "|c| opt", "|c| reg");
  out += line;
  auto row = [&](const std::string& name, const ErrorSummary& e) {
    std::snprintf(line, sizeof line, "%-10s %8zu %10.5f %10.5f %12.5f %10.4g %10.4g %12.4g\n", name.c_str(), e.vertices, e.standard,
                  e.optimal, e.regularized, e.normStandard, e.normOptimal, e.normRegularized);
    out += line;
  };
  for (size_t i = 0; i < result->instances.size(); ++i) row("#" + std::to_string(i), result->instances[i]);
  row("overall", result->overall);
  if (bounced)
    std::snprintf(line, sizeof line,
                  "regularized: lambda = %g; of the direct part: the stored transfer adds %d bounce(s), which no hemisphere projection "
                  "describes (not compared)\n",
                  lambda, files.settings.bounces);
  else if (fitted)
    std::snprintf(line, sizeof line,
                  "regularized: lambda = %g; at the vertices: the stored values are a least-squares fit (not compared)\n", lambda);
  else
    std::snprintf(line, sizeof line, "regularized: lambda = %g; stored coefficients vs re-trace: max |difference| = %.3g\n", lambda, dev);
  out += line;
  if (!job.light.empty() && !shadingError(scene, files, job, lambda, &out, error, shading)) return false;
  return true;
}

}  // namespace prt

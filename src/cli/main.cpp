// prtbake command line: a thin layer over prt::runBakePipeline (pipeline.h). CLI11 is used only here.
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <vector>
#include <thread>

#include "prt/shade/light.h"
#include "prt/app/compare.h"
#include "prt/app/jobs.h"
#include "prt/files/output.h"
#include "prt/files/settings_json.h"
#include "prt/app/pipeline.h"
#include "prt/app/probe_pipeline.h"
#include "prt/app/shade_job.h"
#include "prt/math/sh.h"
#include "prt/app/shard.h"

namespace {

// Redraws one status line on stderr while the bake runs (only when stderr is a terminal).
class ProgressDisplay {
 public:
  explicit ProgressDisplay(const prt::BakeProgress& p) : progress_(p), thread_([this] { loop(); }) {}
  ~ProgressDisplay() {
    done_ = true;
    thread_.join();
    std::fprintf(stderr, "\r\033[K");
  }

 private:
  const prt::BakeProgress& progress_;
  std::atomic<bool> done_{false};
  std::thread thread_;
  void loop() {
    const auto start = std::chrono::steady_clock::now();
    while (!done_) {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      const uint64_t total = progress_.raysTotal, done = progress_.raysDone;
      const int pass = progress_.pass, passes = progress_.passes;
      if (total == 0 || done == 0) continue;
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double rate = done / std::max(s, 1e-9);
      const double eta = (total - done) / std::max(rate, 1.0);
      const std::string cache = progress_.cached ? "  cache: " + std::to_string(progress_.cacheReused) + " instance(s) reused, " +
                                                       std::to_string(progress_.cacheTraced) + " traced"
                                                 : "";
      if (passes > 1)
        std::fprintf(stderr, "\r\033[Kbaking %5.1f%%  %s  %.2f Mrays/s  ETA %.0f s%s", 100.0 * done / total,
                     pass == 0 ? "direct pass" : ("bounce " + std::to_string(pass) + "/" + std::to_string(passes - 1)).c_str(), rate * 1e-6,
                     eta, cache.c_str());
      else
        std::fprintf(stderr, "\r\033[Kbaking %5.1f%%  %.2f Mrays/s  ETA %.0f s%s", 100.0 * done / total, rate * 1e-6, eta, cache.c_str());
      std::fflush(stderr);
    }
  }
};

}  // namespace

// Integer options are plain decimal: CLI11 alone reads "010" as octal 8 and wraps "-1" into an unsigned
// option's largest value. Unsigned ones also take no sign and at most 2^64 - 1.
const CLI::Validator kInteger(
    [](std::string& v) -> std::string {
      const std::string d = !v.empty() && v[0] == '-' ? v.substr(1) : v;
      if (d.empty() || d.find_first_not_of("0123456789") != std::string::npos) return "not a decimal integer: " + v;
      if (d.size() > 1 && d[0] == '0') return "a decimal integer has no leading zeros: " + v;
      return std::string();
    },
    "INT");
const CLI::Validator kUnsigned(
    [](std::string& v) -> std::string {
      if (v.empty() || v.find_first_not_of("0123456789") != std::string::npos) return "not a non-negative decimal integer: " + v;
      if (v.size() > 1 && v[0] == '0') return "a decimal integer has no leading zeros: " + v;
      if (v.size() > 20 || (v.size() == 20 && v > "18446744073709551615")) return "over 2^64 - 1: " + v;
      return std::string();
    },
    "UINT");
// A non-negative int in plain decimal (CLI::NonNegativeNumber would print its range as a 300-digit number).
const CLI::Validator kCount(
    [](std::string& v) -> std::string {
      if (v.empty() || v.find_first_not_of("0123456789") != std::string::npos) return "not a non-negative decimal integer: " + v;
      if (v.size() > 1 && v[0] == '0') return "a decimal integer has no leading zeros: " + v;
      if (v.size() > 10 || std::stoll(v) > INT32_MAX) return "over 2^31 - 1: " + v;
      return std::string();
    },
    "INT >= 0");
// Real numbers are finite and in decimal notation: strtod (and CLI11) also read "nan", "inf" and hex.
bool decimalReal(const std::string& v, double* x) {
  if (v.empty() || v.find_first_not_of("0123456789+-.eE") != std::string::npos) return false;
  char* end = nullptr;
  *x = std::strtod(v.c_str(), &end);
  return *end == '\0' && std::isfinite(*x);
}
const CLI::Validator kReal(
    [](std::string& v) -> std::string {
      double x;
      return decimalReal(v, &x) ? std::string() : "not a finite decimal number: " + v;
    },
    "NUMBER");
const CLI::Validator kFiniteNonNegative(
    [](std::string& v) -> std::string {
      double x;
      return decimalReal(v, &x) && x >= 0 ? std::string() : "not a finite decimal number >= 0: " + v;
    },
    "NUMBER >= 0");

// Exit status 2: the command line is wrong (it does not parse, or a value is of the wrong form, out of range
// or in conflict with another), found before anything is read or written.
int usageError(const std::string& message) {
  std::fprintf(stderr, "prtbake: error: %s\n", message.c_str());
  return 2;
}

// Exit status 1: an input that cannot be used or an output that cannot be written (README, "Exit status").
int inputError(const std::string& message) {
  std::fprintf(stderr, "prtbake: error: %s\n", message.c_str());
  return 1;
}

const char* const kAssetRootHelp = "the folder every file the glTF names must lie in (default: the glTF's own folder)";

// One subcommand: its options, registered on construction, and what it does once they are parsed.
// "N" (N x N) or "WxH": positive texel counts (the range is the settings check's).
// A byte count: digits, optionally followed by K, M or G (powers of 1024).
bool parseByteSize(const std::string& text, uint64_t* out) {
  size_t digits = 0;
  while (digits < text.size() && std::isdigit(static_cast<unsigned char>(text[digits]))) ++digits;
  if (digits == 0 || digits > 15) return false;
  const std::string suffix = text.substr(digits);
  uint64_t unit = 1;
  if (suffix == "K")
    unit = uint64_t(1) << 10;
  else if (suffix == "M")
    unit = uint64_t(1) << 20;
  else if (suffix == "G")
    unit = uint64_t(1) << 30;
  else if (!suffix.empty())
    return false;
  *out = std::stoull(text.substr(0, digits)) * unit;
  return true;
}

bool parseLightmapSize(const std::string& text, int* width, int* height) {
  const size_t x = text.find('x');
  const auto number = [](const std::string& t, int* out) {
    if (t.empty() || t.size() > 6 || t.find_first_not_of("0123456789") != std::string::npos) return false;
    *out = std::stoi(t);
    return *out > 0;
  };
  if (x == std::string::npos) return number(text, width) && number(text, height);
  return number(text.substr(0, x), width) && number(text.substr(x + 1), height);
}

struct Job {
  CLI::App* cmd = nullptr;
  virtual ~Job() = default;
  virtual int run() = 0;
};

// The `prtbake bake` option of one setting of the list (bake/settings.h), with its range.
CLI::Option* addSetting(CLI::App* cmd, const prt::SettingInfo& info, int& v) {
  return cmd->add_option(info.option, v, info.help)->check(kInteger)->check(CLI::Range(int(info.lo), int(info.hi)))->capture_default_str();
}
CLI::Option* addSetting(CLI::App* cmd, const prt::SettingInfo& info, uint64_t& v) {
  return cmd->add_option(info.option, v, info.help)->check(kUnsigned)->capture_default_str();
}
CLI::Option* addSetting(CLI::App* cmd, const prt::SettingInfo& info, double& v) {
  CLI::Option* o = cmd->add_option(info.option, v, info.help)->check(kFiniteNonNegative)->capture_default_str();
  return info.hi == prt::kUnbounded ? o : o->check(CLI::Range(info.lo, info.hi));
}
CLI::Option* addSetting(CLI::App* cmd, const prt::SettingInfo& info, bool& v) { return cmd->add_flag(info.option, v, info.help); }
template <class E>
CLI::Option* addSetting(CLI::App* cmd, const prt::SettingInfo& info, E& v) {
  return cmd
      ->add_option_function<std::string>(
          info.option, [&v](const std::string& name) { prt::fromString(name, &v); }, info.help)
      ->check(CLI::IsMember(prt::valueNames<E>()))
      ->default_str(prt::toString(v));
}

struct BakeJob : Job {
  prt::PipelineOptions opt;
  bool quiet = false;
  std::string shard, lightmapSize, cacheMax;

  explicit BakeJob(CLI::App& app) {
    cmd = app.add_subcommand("bake", "bake per-vertex SH transfer of a glTF scene");
    cmd->add_option("input", opt.input, "input .gltf or .glb")->required();
    cmd->add_option("-o,--output", opt.output, "output manifest OUT.json (OUT.bin is written beside it)")->required();
    prt::forEachSetting(opt.settings, [&](const prt::SettingInfo& info, auto& value) {
      if (info.option) addSetting(cmd, info, value);
    });
    cmd->add_option("--lightmap", lightmapSize, "also bake a SIZE or WxH lightmap of transfer per instance (README, Lightmaps)");
    cmd->add_option("--shard", shard, "bake only shard I of N (I/N, 0 <= I < N); assemble with prtbake merge");
    cmd->add_option("--max-vertices", opt.limits.maxSceneVertices, "refuse scenes with more vertices to bake")
        ->check(kUnsigned)
        ->capture_default_str();
    cmd->add_option("--max-accessor-elements", opt.limits.maxElements, "refuse larger accessors")->check(kUnsigned)->capture_default_str();
    cmd->add_flag("-q,--quiet", quiet, "no progress display and no summary");
    cmd->add_option("--asset-root", opt.assetRoot, kAssetRootHelp);
    cmd->add_option("--gltf", opt.gltfOutput, "also write a copy of the input with the transfer as vertex attributes (.glb or .gltf)");
    cmd->add_flag("--gltf-stored", opt.gltfStored, "the baked glTF also carries the stored coefficients (_PRT_SH_STORED*)");
    cmd->add_option("--cache", opt.cacheDir,
                    "re-use the per-instance results an edit cannot change, from and into DIR (README, Pipelines)");
    cmd->add_option("--cache-max-size", cacheMax, "with --cache: least recently used entries go past this size (bytes, or with K, M, G)");
  }

  // A setting given on the command line where it does not apply (bake/settings.h, SettingInfo::applies).
  std::string notApplying() const {
    const prt::BakeSettings s = prt::resolved(opt.settings);
    std::string bad;
    prt::forEachSetting(s, [&](const prt::SettingInfo& info, const auto&) {
      if (bad.empty() && info.option && info.applies && cmd->count(info.option) && !info.applies(s))
        bad = std::string(info.option) + " applies to " + info.appliesTo + " only";
    });
    return bad;
  }

  int run() override {
    prt::BakeSettings& s = opt.settings;
    if (cmd->count("--gltf") && opt.gltfOutput.empty()) return usageError("--gltf: empty file name");
    if (opt.gltfStored && !cmd->count("--gltf")) return usageError("--gltf-stored needs --gltf");
    if (cmd->count("--cache") && opt.cacheDir.empty()) return usageError("--cache: empty folder name");
    if (cmd->count("--cache-max-size")) {
      if (!cmd->count("--cache")) return usageError("--cache-max-size needs --cache");
      if (!parseByteSize(cacheMax, &opt.cacheMaxBytes))
        return usageError("--cache-max-size: a size in bytes, or with K, M or G (got \"" + cacheMax + "\")");
    }
    if (cmd->count("--shard")) {
      std::string error;
      if (!prt::parseShard(shard, &s.shard, &s.shards, &error)) return usageError(error);
      opt.shardManifest = true;  // also for --shard 0/1, which prtbake merge then accepts
    }
    if (cmd->count("--lightmap") && !parseLightmapSize(lightmapSize, &s.lightmap.width, &s.lightmap.height))
      return usageError("--lightmap: SIZE must be a texel count N (N x N) or W x H, e.g. 512 or 1024x512 (got \"" + lightmapSize + "\")");
    const std::string given = notApplying();
    if (!given.empty()) return usageError(given);
    const std::string bad = prt::pipelineOptionsProblem(opt);
    if (!bad.empty()) return usageError(bad);

    prt::BakeProgress progress;
    prt::PipelineResult r;
    {
      std::unique_ptr<ProgressDisplay> display;
      if (!quiet && ::isatty(2)) display = std::make_unique<ProgressDisplay>(progress);
      r = prt::runBakePipeline(opt, &progress);
    }
    for (const std::string& w : r.warnings) std::fprintf(stderr, "prtbake: warning: %s: %s\n", opt.input.c_str(), w.c_str());
    for (const std::string& w : r.notes) std::fprintf(stderr, "prtbake: warning: %s\n", w.c_str());
    if (!r.ok) return inputError(r.error);
    if (!quiet) {
      const prt::BakeResult& b = r.bake;
      const std::string filled = b.filledVertices ? " (" + std::to_string(b.filledVertices) + " buried: filled)" : "";
      std::fprintf(stderr, "prtbake: %zu instances, %zu vertices%s, %llu rays, %.2f s, %.2f Mrays/s -> %s\n", b.instances.size(),
                   b.vertices, filled.c_str(), static_cast<unsigned long long>(b.rays), b.seconds,
                   b.seconds > 0 ? b.rays / b.seconds * 1e-6 : 0.0, opt.output.c_str());
      if (b.cache.used)
        std::fprintf(stderr,
                     "prtbake: cache %s: %zu instance(s) reused (%zu of them checked against the edit), %zu traced; about %.2f s saved\n",
                     opt.cacheDir.c_str(), b.cache.reused, b.cache.checked, b.cache.traced, b.cache.secondsSaved);
    }
    return 0;
  }
};

struct ProbesJob : Job {
  prt::ProbePipelineOptions opt;
  bool quiet = false;
  std::string shard, cacheMax;
  std::vector<double> bounds;
  std::vector<int> grid;

  explicit ProbesJob(CLI::App& app) {
    cmd = app.add_subcommand("probes", "bake transfer matrices at points in space (probe volumes; README, Probes)");
    cmd->add_option("input", opt.input, "input .gltf or .glb")->required();
    cmd->add_option("-o,--output", opt.output, "output manifest PROBES.json (PROBES.bin is written beside it)")->required();
    cmd->add_option("--grid", grid, "a grid of NX NY NZ probes spanning the bounds")->expected(3);
    cmd->add_option("--spacing", opt.spacing, "a grid of probes S apart, centred in the bounds");
    cmd->add_option("--bounds", bounds, "the grid's bounds X0 Y0 Z0 X1 Y1 Z1 (default: the scene's)")->expected(6);
    cmd->add_option("--points", opt.pointsFile, "the probes at the points of a JSON array of [x, y, z] (world)");
    prt::ProbeSettings& s = opt.settings;
    cmd->add_option("--bands", s.bands, "SH bands N of the incident radiance")->capture_default_str();
    cmd->add_option("--light-bands", s.lightBands, "SH bands M of the distant light (0: --bands)")->capture_default_str();
    cmd->add_option("--samples", s.samples, "rays per probe, over the sphere")->capture_default_str();
    cmd->add_option("--bounces", s.bounces, "reflections a probe sees (the vertex passes of a bake with as many bounces)")
        ->capture_default_str();
    cmd->add_option("--vertex-samples", s.vertexSamples, "with --bounces: the vertex passes' rays per vertex")->capture_default_str();
    cmd->add_option("--seed", s.seed, "sampling seed")->capture_default_str();
    cmd->add_option("--threads", s.threads, "worker threads (0: all cores); never changes the result")->capture_default_str();
    cmd->add_option("--shard", shard, "bake only shard I of N of the probes (I/N)");
    cmd->add_option("--scene", opt.scene, "glTF scene index (-1: the file's default scene, else 0)")->capture_default_str();
    cmd->add_option("--asset-root", opt.assetRoot, kAssetRootHelp);
    cmd->add_option("--cache", opt.cacheDir,
                    "re-bake only the probes an edit can change, keeping results in this folder (README, Pipelines)");
    cmd->add_option("--cache-max-size", cacheMax, "with --cache: least recently used entries go past this size (bytes, or with K, M, G)");
    cmd->add_flag("-q,--quiet", quiet, "no summary");
  }

  int run() override {
    if (cmd->count("--cache") && opt.cacheDir.empty()) return usageError("--cache: empty folder name");
    if (cmd->count("--cache-max-size")) {
      if (!cmd->count("--cache")) return usageError("--cache-max-size needs --cache");
      if (!parseByteSize(cacheMax, &opt.cacheMaxBytes))
        return usageError("--cache-max-size: a size in bytes, or with K, M or G (got \"" + cacheMax + "\")");
    }
    if (!grid.empty()) opt.count = {grid[0], grid[1], grid[2]};
    if (!bounds.empty()) {
      opt.boundsGiven = true;
      opt.lo = {bounds[0], bounds[1], bounds[2]};
      opt.hi = {bounds[3], bounds[4], bounds[5]};
    }
    if (cmd->count("--shard")) {
      std::string error;
      if (!prt::parseShard(shard, &opt.settings.shard, &opt.settings.shards, &error)) return usageError(error);
    }
    const std::string bad = prt::probeOptionsProblem(opt);
    if (!bad.empty()) return usageError(bad);
    const prt::ProbePipelineResult r = prt::runProbesPipeline(opt);
    for (const std::string& w : r.warnings) std::fprintf(stderr, "prtbake: warning: %s: %s\n", opt.input.c_str(), w.c_str());
    for (const std::string& w : r.notes) std::fprintf(stderr, "prtbake: warning: %s\n", w.c_str());
    if (!r.ok) return inputError(r.error);
    if (!quiet) {
      const prt::ProbeResult& p = r.probes;
      std::fprintf(stderr, "prtbake: %zu probes (%zu invalid, %zu of them filled), %d x %d bands, %d channel(s), %llu rays, %.2f s -> %s\n",
                   p.probes, p.invalidProbes, p.filledProbes, p.bands, p.lightBands, p.channels, static_cast<unsigned long long>(p.rays),
                   p.seconds, opt.output.c_str());
      if (p.cache.used)
        std::fprintf(stderr,
                     "prtbake: cache %s: %zu probe(s) reused (%zu of them checked against the edit), %zu traced; about %.2f s saved\n",
                     opt.cacheDir.c_str(), p.cache.reused, p.cache.checked, p.cache.traced, p.cache.secondsSaved);
    }
    return 0;
  }
};

struct CompareJob : Job {
  std::string fileA, fileB, format = "text";
  prt::CompareSettings cmp;

  explicit CompareJob(CLI::App& app) {
    cmd = app.add_subcommand("compare", "compare two bakes; exit 0 within tolerance, 1 outside it or on input that cannot be used");
    cmd->add_option("a", fileA, "first manifest")->required();
    cmd->add_option("b", fileB, "second manifest")->required();
    cmd->add_option("--max-abs", cmp.maxAbs, "tolerance on the largest coefficient difference")
        ->check(kFiniteNonNegative)
        ->capture_default_str();
    cmd->add_option("--rms", cmp.rms, "tolerance on the RMS difference")->check(kFiniteNonNegative)->capture_default_str();
    cmd->add_option("--worst", cmp.worstVertices, "how many of the most different vertices to list")
        ->check(kUnsigned)
        ->capture_default_str();
    cmd->add_option("--format", format, "text or json")->check(CLI::IsMember({"text", "json"}))->capture_default_str();
  }

  // Probe bakes: probe-wise, with the same tolerances.
  int runProbes() {
    prt::StoredProbes a, b;
    std::string error;
    if (!prt::readProbes(fileA, &a, &error) || !prt::readProbes(fileB, &b, &error)) return inputError(error);
    const prt::ProbeComparison c = prt::compareProbes(a, b);
    if (!c.mismatch.empty()) return inputError(fileA + " and " + fileB + " are not comparable: " + c.mismatch);
    std::fputs(prt::probeCompareText(c, cmp.maxAbs, cmp.rms, a.result.probes, fileA, fileB, format == "json").c_str(), stdout);
    return c.maxAbs <= cmp.maxAbs && c.rms <= cmp.rms ? 0 : 1;
  }

  int run() override {
    if (prt::manifestFormat(fileA) == "prtbake-probes") return runProbes();
    prt::StoredBake a, b;
    std::string error;
    if (!prt::readBake(fileA, &a, &error) || !prt::readBake(fileB, &b, &error)) return inputError(error);
    const prt::CompareReport rep = prt::compareBakes(a, b, cmp);
    const std::string text = format == "json" ? prt::compareJson(rep, cmp, fileA, fileB) : prt::compareText(rep, cmp, fileA, fileB);
    std::fputs(text.c_str(), stdout);
    if (!rep.mismatch.empty()) return inputError(fileA + " and " + fileB + " are not comparable: " + rep.mismatch);
    return rep.withinTolerance ? 0 : 1;
  }
};

struct InfoJob : Job {
  std::string manifest;

  explicit InfoJob(CLI::App& app) {
    cmd = app.add_subcommand("info", "print a summary of a bake");
    cmd->add_option("manifest", manifest, "manifest OUT.json")->required();
  }

  int run() override {
    std::string error;
    if (prt::manifestFormat(manifest) == "prtbake-probes") {
      prt::StoredProbes p;
      if (!prt::readProbes(manifest, &p, &error)) return inputError(error);
      std::fputs(prt::probeInfo(p, manifest).c_str(), stdout);
      return 0;
    }
    prt::StoredBake b;
    if (!prt::readBake(manifest, &b, &error)) return inputError(error);
    std::fputs(prt::bakeInfo(b, manifest).c_str(), stdout);
    return 0;
  }
};

struct MergeJob : Job {
  prt::MergeOptions merge;

  explicit MergeJob(CLI::App& app) {
    cmd = app.add_subcommand("merge", "assemble the shards of a bake (exit 1 on missing, duplicate or inconsistent shards)");
    cmd->add_option("output", merge.output, "merged manifest OUT.json (OUT.bin is written beside it)")->required();
    cmd->add_option("shards", merge.shards, "every shard's manifest")->required();
    cmd->add_option("--gltf", merge.gltfOutput, "also write the baked glTF (.glb or .gltf); needs --input");
    cmd->add_flag("--gltf-stored", merge.gltfStored, "the baked glTF also carries the stored coefficients (_PRT_SH_STORED*)");
    cmd->add_option("--input", merge.input, "the .gltf/.glb the shards were baked from (for --gltf)");
    cmd->add_option("--asset-root", merge.assetRoot, kAssetRootHelp);
  }

  int run() override {
    if (cmd->count("--gltf") && merge.gltfOutput.empty()) return usageError("--gltf: empty file name");
    if (merge.gltfStored && !cmd->count("--gltf")) return usageError("--gltf-stored needs --gltf");
    if (cmd->count("--input") && merge.gltfOutput.empty())
      return usageError("--input " + merge.input + ": only used with --gltf, which is not given");
    const std::string bad = prt::mergeOptionsProblem(merge);
    if (!bad.empty()) return usageError(bad);
    std::string error;
    if (prt::manifestFormat(merge.shards[0]) == "prtbake-probes") {
      if (!merge.gltfOutput.empty()) return usageError("--gltf applies to vertex bakes, not to probe shards");
      return prt::mergeProbeShards(merge.output, merge.shards, &error) ? 0 : inputError(error);
    }
    return prt::mergeShards(merge, &error) == prt::MergeStatus::Ok ? 0 : inputError(error);
  }
};

struct LightJob : Job {
  std::string envPath, lightOut;
  int bands = 3;

  explicit LightJob(CLI::App& app) {
    cmd = app.add_subcommand("light", "project an equirectangular HDR environment into RGB SH radiance");
    cmd->add_option("environment", envPath, "equirectangular image (.hdr, .exr, anything OpenImageIO reads)")->required();
    cmd->add_option("-o,--output", lightOut, "output LIGHT.json")->required();
    cmd->add_option("--bands", bands, "SH bands N (N^2 coefficients)")
        ->check(kInteger)
        ->check(CLI::Range(1, prt::kMaxBands))
        ->capture_default_str();
  }

  int run() override {
    if (lightOut.empty()) return usageError("-o: empty file name");
    std::string err = prt::outputClobbersInputProblem({lightOut}, {envPath});
    if (!err.empty()) return usageError(err);
    prt::ShLight light;
    err = prt::outputsWritableProblem({lightOut});  // before the environment is read and projected
    if (!err.empty() || !prt::lightFromEnvironment(envPath, bands, &light, &err) || !prt::writeLight(lightOut, light, &err))
      return inputError(err);
    for (const std::string& w : light.warnings) std::fprintf(stderr, "prtbake: warning: %s\n", w.c_str());
    std::fprintf(stderr, "prtbake: %d bands, L00 = (%.4g, %.4g, %.4g) -> %s\n", light.bands, light.rgb[0][0], light.rgb[0][1],
                 light.rgb[0][2], lightOut.c_str());
    return 0;
  }
};

struct SkyJob : Job {
  prt::SkySettings sky;
  std::string output;

  explicit SkyJob(CLI::App& app) {
    cmd = app.add_subcommand("sky", "write a procedural sky (sun + gradient) as an equirectangular image");
    cmd->add_option("-o,--output", output, "output image (.exr or .hdr)")->required();
    cmd->add_option("--width", sky.width, "image width (height: --height)")->check(kInteger)->capture_default_str();
    cmd->add_option("--height", sky.height, "image height")->check(kInteger)->capture_default_str();
    cmd->add_option("--sun-elevation", sky.sunElevationDeg, "sun elevation above the horizon, degrees")
        ->check(kReal)
        ->capture_default_str();
    cmd->add_option("--sun-azimuth", sky.sunAzimuthDeg, "sun azimuth from +X towards +Z, degrees")->check(kReal)->capture_default_str();
    cmd->add_option("--sun-radius", sky.sunRadiusDeg, "sun angular radius, degrees")->check(kReal)->capture_default_str();
    cmd->add_option("--sun-radiance", sky.sunRadiance, "radiance inside the sun disk")->check(kReal)->capture_default_str();
  }

  int run() override {
    std::string err = prt::skyProblem(sky);
    // Radiance needs a float format: an 8-bit one would clip the sky at 1 and the sun far below its value.
    std::string ext = std::filesystem::path(output).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (err.empty() && ext != ".exr" && ext != ".hdr") err = output + ": the sky is linear radiance: write it as .exr or .hdr";
    if (!err.empty()) return usageError(err);
    err = prt::outputsWritableProblem({output});  // before the sky is made
    if (err.empty() && prt::writeImage(output, prt::makeSky(sky), &err)) return 0;
    return inputError(err);
  }
};

struct RenderJobCli : Job {
  prt::RenderJob rj;
  std::string show = "shaded";
  std::vector<double> lookAt, sphereAt;

  explicit RenderJobCli(CLI::App& app) {
    prt::RenderSettings& s = rj.settings;
    cmd = app.add_subcommand("render", "render a preview of a bake under SH lighting");
    cmd->add_option("bake", rj.bake, "bake manifest BAKE.json")->required();
    cmd->add_option("--scene", rj.scene, "the glTF the bake was made from")->required();
    cmd->add_option("--asset-root", rj.assetRoot, kAssetRootHelp);
    cmd->add_option("--light", rj.light, "LIGHT.json from prtbake light (for --show shaded; with --show error: the shading error)");
    cmd->add_option("-o,--output", rj.output, "output image (.png: tone-mapped; .exr: linear)")->required();
    cmd->add_option("--show", show, "shaded, ao (t_0 normalised) or error (per-vertex projection error)")
        ->check(CLI::IsMember({"shaded", "ao", "error"}))
        ->capture_default_str();
    cmd->add_flag("--naive-dot", s.naiveDot, "dot the stored coefficients with the lighting (wrong for optimal bakes)");
    cmd->add_flag("--vertex-values", s.vertexValues, "a bake with lightmaps: show its vertex values instead of the lightmaps");
    cmd->add_option("--albedo", s.albedo, "flat grey albedo, at most 1 (default, or negative: the materials' base colour)")->check(kReal);
    cmd->add_option("--width", s.width, "image width")->check(kInteger)->capture_default_str();
    cmd->add_option("--height", s.height, "image height")->check(kInteger)->capture_default_str();
    cmd->add_option("--supersampling", s.supersampling, "n x n rays per pixel")->check(kInteger)->capture_default_str();
    cmd->add_option("--look-at", lookAt, "camera: eye x y z, target x y z (default: frames the scene)")->expected(6)->check(kReal);
    cmd->add_option("--fov", s.fovDeg, "vertical field of view, degrees")->check(kReal)->capture_default_str();
    cmd->add_option("--exposure", s.exposure, "stops on top of the automatic exposure")->check(kReal)->capture_default_str();
    cmd->add_option("--error-scale", s.errorScale, "--show error: the value at the top of the colour ramp (0: the maximum)")
        ->check(kFiniteNonNegative);
    cmd->add_option("--probes", rj.probes, "PROBES.json (a grid of the same input): draw probe-lit spheres, lit by --light");
    cmd->add_option("--sphere-at", sphereAt, "with --probes: a sphere's centre x y z (repeatable; default: the grid's centre)")
        ->expected(3)
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
        ->check(kReal);
    cmd->add_option("--sphere-radius", rj.sphereRadius, "with --probes: the spheres' radius (default: 4% of the scene's diagonal)")
        ->check(kFiniteNonNegative);
  }

  int run() override {
    rj.settings.show = show == "ao" ? prt::RenderShow::Ao : show == "error" ? prt::RenderShow::Error : prt::RenderShow::Shaded;
    if (lookAt.size() == 6) {
      rj.settings.lookAt = true;
      rj.settings.eye = {lookAt[0], lookAt[1], lookAt[2]};
      rj.settings.target = {lookAt[3], lookAt[4], lookAt[5]};
    }
    if (sphereAt.size() % 3 != 0) return usageError("--sphere-at takes x y z");
    for (size_t k = 0; k + 2 < sphereAt.size(); k += 3) rj.sphereCentres.push_back({sphereAt[k], sphereAt[k + 1], sphereAt[k + 2]});
    const std::string bad = prt::renderJobProblem(rj);
    if (!bad.empty()) return usageError(bad);
    std::string err, summary;
    if (!prt::runRender(rj, &err, &summary)) return inputError(err);
    std::fprintf(stderr, "prtbake: %s", summary.c_str());
    return 0;
  }
};

struct ErrorJobCli : Job {
  prt::ErrorJob ej;

  explicit ErrorJobCli(CLI::App& app) {
    cmd = app.add_subcommand("error", "measure the hemisphere L2 error of standard, optimal and regularised projections");
    cmd->add_option("bake", ej.bake, "bake manifest BAKE.json")->required();
    cmd->add_option("--scene", ej.scene, "the glTF the bake was made from")->required();
    cmd->add_option("--asset-root", ej.assetRoot, kAssetRootHelp);
    cmd->add_option("--lambda", ej.lambda, "lambda of the regularised projection in the report (default: the bake's own, else 0.001)")
        ->check(kFiniteNonNegative);
    cmd->add_option("--threads", ej.threads, "worker threads (0: all cores)")->check(kCount);
    cmd->add_option("--light", ej.light, "also the shading error of the three projections under LIGHT.json (full band)");
    cmd->add_option("--reference-samples", ej.referenceSamples,
                    "rays per vertex of the shading error's reference (default: 16 x the bake's)")
        ->check(kInteger)
        ->check(CLI::Range(1, prt::kMaxSamples));
  }

  int run() override {
    prt::ProjectionErrorResult res;
    double dev = 0.0;
    std::string err, report;
    if (!prt::runError(ej, &res, &dev, &report, &err)) return inputError(err);
    std::fputs(report.c_str(), stdout);
    if (dev > 1e-4) std::fprintf(stderr, "prtbake: warning: the stored coefficients differ from the re-trace by up to %g\n", dev);
    return 0;
  }
};

struct ShadeJobCli : Job {
  prt::ShadeJob sj;
  std::string probes;

  explicit ShadeJobCli(CLI::App& app) {
    cmd = app.add_subcommand(
        "shade", "bake static lighting: each vertex's irradiance under a light (LIT.json and LIT.bin), or a probe grid's radiance");
    cmd->add_option("bake", sj.bake, "bake manifest BAKE.json");
    cmd->add_option("--scene", sj.scene, "the glTF the bake was made from");
    cmd->add_option("--probes", probes, "instead of a bake: PROBES.json from prtbake probes, lit into each probe's RGB radiance SH");
    cmd->add_option("--asset-root", sj.assetRoot, kAssetRootHelp);
    cmd->add_option("--light", sj.light, "LIGHT.json from prtbake light")->required();
    cmd->add_option("-o,--output", sj.output, "output LIT.json (LIT.bin is written beside it)")->required();
    cmd->add_option("--gltf", sj.gltfOutput, "also write the scene with COLOR_0 = albedo/pi * E and an unlit material (.glb or .gltf)");
  }

  int run() override {
    std::string err, summary;
    if (!probes.empty()) {
      if (!sj.bake.empty() || !sj.scene.empty() || !sj.gltfOutput.empty())
        return usageError("--probes shades a probe bake: not with a vertex bake, --scene or --gltf");
      if (!prt::runShadeProbes(probes, sj.light, sj.output, &err, &summary)) return inputError(err);
      std::fputs(("prtbake: " + summary).c_str(), stderr);
      return 0;
    }
    if (sj.bake.empty() || sj.scene.empty()) return usageError("shade needs BAKE.json and --scene (or --probes PROBES.json)");
    const std::string bad = prt::shadeJobProblem(sj);
    if (!bad.empty()) return usageError(bad);
    if (!prt::runShade(sj, &err, &summary)) return inputError(err);
    std::fputs(("prtbake: " + summary).c_str(), stderr);
    return 0;
  }
};

int main(int argc, char** argv) {
  CLI::App app{"prtbake: precomputed radiance transfer baker (glTF in, spherical-harmonic transfer out)"};
  app.set_version_flag("--version", prt::generatorName());
  app.require_subcommand(1);
  // In the order --help lists them.
  std::vector<std::unique_ptr<Job>> jobs;
  jobs.push_back(std::make_unique<BakeJob>(app));
  jobs.push_back(std::make_unique<ProbesJob>(app));
  jobs.push_back(std::make_unique<CompareJob>(app));
  jobs.push_back(std::make_unique<InfoJob>(app));
  jobs.push_back(std::make_unique<MergeJob>(app));
  jobs.push_back(std::make_unique<LightJob>(app));
  jobs.push_back(std::make_unique<SkyJob>(app));
  jobs.push_back(std::make_unique<RenderJobCli>(app));
  jobs.push_back(std::make_unique<ErrorJobCli>(app));
  jobs.push_back(std::make_unique<ShadeJobCli>(app));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; a usage error exits 2, whatever CLI11's own code for it (105, 109, ...).
    if (e.get_exit_code() == 0) return app.exit(e);
    std::fprintf(stderr, "prtbake: error: %s\nRun with --help for more information.\n", e.what());
    return 2;
  }
  for (const auto& job : jobs)
    if (job->cmd->parsed()) return job->run();
  return usageError("no subcommand");  // require_subcommand(1) makes this unreachable
}

// output.cpp - see output.h.
#include "prt/files/output.h"
#include "prt/scene/paths.h"
#include "prt/files/lightmap_files.h"
#include "prt/scene/input_error.h"

#include <nlohmann/json.hpp>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "prt/scene/input_file.h"
#include "prt/files/json_read.h"
#include "prt/files/settings_json.h"
#include "prt/math/sh.h"

namespace prt {

namespace {
using nlohmann::json;

// A file beside the destination (so that the rename stays on one file system), unique per process and per
// file of one write: PATH.TAG-PID, or, where that name would pass the file system's limit on a name
// (NAME_MAX bytes), the destination's name cut short and the file's index added, so that two cut names of
// one write cannot meet (a destination name may be up to NAME_MAX itself).
std::string sidePath(const std::string& path, const char* tag, size_t index, const std::string& pid) {
  std::string suffix = "." + std::string(tag) + "-" + pid;
  const std::string base = fileName(path);
  if (base.size() + suffix.size() <= size_t(NAME_MAX)) return path + suffix;
  suffix += "-" + std::to_string(index);
  return folderOf(path) + base.substr(0, size_t(NAME_MAX) - suffix.size()) + suffix;
}
}  // namespace

bool writeFilesAtomically(const std::vector<FileContent>& files, std::string* error) {
  for (const FileContent& f : files)
    if (f.path.empty() || f.path.back() == '/') {
      *error = "\"" + f.path + "\": not a file name";
      return false;
    }
  // Two outputs with one name (e.g. --gltf OUT.bin): refuse rather than let one silently replace the other.
  {
    std::vector<std::string> paths;
    for (const FileContent& f : files) paths.push_back(f.path);
    *error = doubledOutputProblem(paths);
    if (!error->empty()) return false;
  }
  // A destination that is a directory is refused before anything is written, so that a rename cannot fail
  // on it halfway.
  for (const FileContent& f : files) {
    struct stat st;
    if (::lstat(f.path.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) {
      *error = f.path + ": cannot write the output: it is a directory";
      return false;
    }
  }
  const std::string pid = std::to_string(::getpid());
  std::vector<std::string> temps;
  auto cleanup = [&] {
    for (const std::string& t : temps)
      if (!t.empty()) std::remove(t.c_str());
  };
  for (size_t k = 0; k < files.size(); ++k) {
    const std::string tmp = sidePath(files[k].path, "tmp", k, pid);
    temps.push_back(tmp);
    // Plain POSIX calls: one write of the whole content (looping only on a short write), no stdio buffer.
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    if (fd < 0) {
      *error = files[k].path + ": cannot write (" + std::strerror(errno) + ")";
      temps.pop_back();
      cleanup();
      return false;
    }
    int err = 0;
    for (size_t done = 0; done < files[k].size;) {
      const ssize_t w = ::write(fd, files[k].data + done, files[k].size - done);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) {
        err = w < 0 ? errno : EIO;
        break;
      }
      done += size_t(w);
    }
    if (::close(fd) != 0 && err == 0) err = errno;
    if (err != 0) {
      *error = files[k].path + ": cannot write (" + std::strerror(err) + ")";
      cleanup();
      return false;
    }
  }
  // The previous outputs are kept as hard links until every file is in place, so that a rename failing
  // halfway (a full or read-only directory, a permission) restores them all: the set is replaced whole or
  // not at all. (Where hard links are impossible, that file is replaced without a way back.)
  // Renames are serialised with any other prtbake replacing files in the manifest's folder (an exclusive
  // flock on the folder), so that two processes writing one output at once leave one complete set, the
  // later one's, never one's OUT.bin with the other's OUT.json. Without the lock (a file system that has
  // none), the write goes on unserialised.
  const std::string lockDir = folderOf(files.back().path);
  const int lockFd = ::open(lockDir.empty() ? "." : lockDir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (lockFd >= 0)
    while (::flock(lockFd, LOCK_EX) != 0 && errno == EINTR) {
    }
  struct Unlock {
    int fd;
    ~Unlock() {
      if (fd >= 0) ::close(fd);  // releases the lock
    }
  } unlock{lockFd};
  std::vector<std::string> backups(files.size());
  std::vector<bool> existed(files.size(), false);  // a file was at the destination (a failure keeps it)
  auto dropBackups = [&] {
    for (std::string& b : backups)
      if (!b.empty()) ::unlink(b.c_str());
  };
  for (size_t k = 0; k < files.size(); ++k) {
    // Under the lock, what is there now decides (another writer may have created or replaced it since).
    // The link is tried first (a replaced output: one call), a stale backup of the same name (left by a
    // killed process of this pid) removed when it is in the way, or when there is nothing to back up.
    const std::string b = sidePath(files[k].path, "prev", k, pid);
    int linked = ::link(files[k].path.c_str(), b.c_str());
    if (linked != 0 && errno == EEXIST) {
      ::unlink(b.c_str());
      linked = ::link(files[k].path.c_str(), b.c_str());
    } else if (linked != 0 && errno == ENOENT) {
      ::unlink(b.c_str());
      errno = ENOENT;
    }
    if (linked == 0) {
      backups[k] = b;
      existed[k] = true;
    } else {
      existed[k] = errno != ENOENT;
    }
  }
  for (size_t k = 0; k < files.size(); ++k) {
    if (std::rename(temps[k].c_str(), files[k].path.c_str()) != 0) {
      *error = files[k].path + ": cannot rename the finished file into place (" + std::strerror(errno) + ")";
      std::string kept;
      for (size_t j = 0; j < k; ++j) {
        if (!backups[j].empty()) {
          if (std::rename(backups[j].c_str(), files[j].path.c_str()) == 0) {
            backups[j].clear();
          } else {
            // The previous file could not be put back: its copy stays, named in the message.
            kept += (kept.empty() ? "" : ", ") + backups[j] + " (the previous " + files[j].path + ")";
            backups[j].clear();
          }
        } else if (!existed[j]) {
          ::unlink(files[j].path.c_str());
        }
      }
      if (!kept.empty()) *error += "; the previous files could not all be restored, kept as " + kept;
      cleanup();
      dropBackups();
      return false;
    }
    temps[k].clear();
  }
  dropBackups();
  return true;
}

std::string outputsWritableProblem(const std::vector<std::string>& outputs) {
  for (const std::string& o : outputs) {
    if (o.empty() || o.back() == '/') return "\"" + o + "\": not a file name";
    struct stat st;
    if (::lstat(o.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) return o + ": cannot write the output: it is a directory";
    const std::string dir = folderOf(o).empty() ? std::string(".") : folderOf(o);
    // With the effective ids and capabilities, as the write will have (access(2) uses the real ones). Where
    // that check is unavailable or unsure (kernels before 5.8 check the real ids; a seccomp filter may
    // refuse faccessat2), creating a file decides, as the write will.
    if (::faccessat(AT_FDCWD, dir.c_str(), W_OK | X_OK, AT_EACCESS) != 0) {
      const int e = errno;
      if (e == ENOENT || e == ENOTDIR || e == EROFS || e == ENAMETOOLONG || e == ELOOP)
        return o + ": cannot write into the folder " + dir + " (" + std::strerror(e) + ")";
      const std::string probe = sidePath(o, "probe", 0, std::to_string(::getpid()));
      const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
      if (fd < 0 && errno != EEXIST) return o + ": cannot write into the folder " + dir + " (" + std::strerror(errno) + ")";
      if (fd >= 0) {
        ::close(fd);
        ::unlink(probe.c_str());
      }
    }
  }
  return std::string();
}

std::string doubledOutputProblem(const std::vector<std::string>& outputs) {
  for (size_t a = 0; a < outputs.size(); ++a)
    for (size_t b = a + 1; b < outputs.size(); ++b)
      if (sameFileName(outputs[a], outputs[b])) return outputs[a] + ": two outputs would be written to this one file";
  return std::string();
}

bool sameFileName(const std::string& a, const std::string& b) {
  std::error_code ec;
  return std::filesystem::absolute(a, ec).lexically_normal() == std::filesystem::absolute(b, ec).lexically_normal();
}

std::string outputClobbersInputProblem(const std::vector<std::string>& outputs, const std::vector<std::string>& inputs) {
  for (const std::string& o : outputs)
    for (const std::string& i : inputs) {
      std::error_code ec;
      if (std::filesystem::equivalent(o, i, ec) && !ec)
        return o + ": is one of the files this command reads" + (o == i ? std::string() : " (" + i + ")") + "; refusing to overwrite it";
    }
  return std::string();
}

std::string manifestNameProblem(const std::string& manifestPath) {
  const std::string name = fileName(bufferPathFor(manifestPath));
  try {
    (void)json(name).dump();  // throws on bytes that are not UTF-8
  } catch (const json::exception&) {
    return manifestPath + ": the buffer's name " + name + " is not UTF-8, which the manifest (JSON) cannot record; choose a UTF-8 name";
  }
  return std::string();
}

std::string manifestSiblingPath(const std::string& manifestPath, const std::string& suffix) {
  if (manifestPath.size() > 5 && manifestPath.compare(manifestPath.size() - 5, 5, ".json") == 0)
    return manifestPath.substr(0, manifestPath.size() - 5) + suffix;
  return manifestPath + suffix;
}

std::string bufferPathFor(const std::string& manifestPath) { return manifestSiblingPath(manifestPath, ".bin"); }

bool writeBake(const std::string& manifestPath, const std::string& inputName, const BakeSettings& settings, const BakeResult& result,
               const std::vector<std::string>& warnings, std::string* error) {
  return writeBake(manifestPath, inputName, settings, result, warnings, BakeWriteExtras(), error);
}

bool writeBake(const std::string& manifestPath, const std::string& inputName, const BakeSettings& settings, const BakeResult& result,
               const std::vector<std::string>& warnings, const BakeWriteExtras& extras, std::string* error) {
  static_assert(sizeof(float) == 4, "float32");
  const uint32_t probe = 1;
  unsigned char first;
  std::memcpy(&first, &probe, 1);
  if (first != 1) {
    *error = "big-endian hosts are not supported";
    return false;
  }
  const std::string binPath = bufferPathFor(manifestPath);
  *error = manifestNameProblem(manifestPath);
  if (!error->empty()) return false;
  const size_t bytes = result.coefficients.size() * sizeof(float);

  json j;
  j["format"] = "prtbake-transfer";
  j["version"] = kManifestVersion;
  j["generator"] = generatorName();
  j["input"] = inputName;
  j["basis"] = basisJson();
  writeSettings(settings, &j);
  j["coefficients"] = result.coefficientCount;
  j["channels"] = result.channels;
  j["quantity"] = transferQuantity(settings);
  j["buffer"] = {{"uri", fileName(binPath)},
                 {"byteLength", bytes},
                 {"componentType", "float32"},
                 {"layout", "vertex-major: [vertex][channel][coefficient], little-endian"}};
  j["instances"] = instancesJson(result.instances);
  j["stats"] = {{"vertices", result.vertices},
                {"rays", result.rays},
                {"seconds", result.seconds},
                {"unbakeableVertices", result.unbakeableVertices},
                {"filledVertices", result.filledVertices}};
  if (result.cache.used)
    j["stats"]["cache"] = {{"reused", result.cache.reused}, {"traced", result.cache.traced}, {"secondsSaved", result.cache.secondsSaved}};
  std::vector<std::string> lightmapPaths, lightmapBytes;
  if (settings.lightmap.width > 0) {
    addLightmapFiles(manifestPath, result, &j["lightmaps"]);
    j["stats"]["texelRays"] = result.texelRays;
    if (!encodeLightmaps(manifestPath, result, &lightmapPaths, &lightmapBytes, error)) return false;
  }
  j["warnings"] = warnings;
  if (extras.shard) {
    const ShardInfo& sh = *extras.shard;
    j["shard"] = {{"index", sh.index},
                  {"count", sh.count},
                  {"firstVertex", sh.firstVertex},
                  {"vertexCount", sh.vertexCount},
                  {"sceneVertices", sh.sceneVertices},
                  {"scene", sh.scene},
                  {"sceneDigest", sh.sceneDigest},
                  {"sceneWarnings", sh.sceneWarnings}};
  }
  const std::string text = j.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
  std::vector<FileContent> files{FileContent(binPath, reinterpret_cast<const char*>(result.coefficients.data()), bytes)};
  for (size_t k = 0; k < lightmapPaths.size(); ++k) files.emplace_back(lightmapPaths[k], lightmapBytes[k]);
  files.insert(files.end(), extras.files.begin(), extras.files.end());
  files.emplace_back(manifestPath, text);
  return writeFilesAtomically(files, error);
}

namespace {
// What a manifest's settings and its other fields must agree on.
void checkRecord(const std::string& quantity, const StoredBake& b) {
  const BakeSettings& s = b.settings;
  if (quantity != transferQuantity(s))
    throwInputError("quantity " + quantity + " and bounces " + std::to_string(s.bounces) + " are inconsistent");
  if (b.result.channels == 3 && s.bounces == 0) throwInputError("3 channels without bounces (the shadowed transfer has one)");
  if (s.bounces > 0 && s.projection != Projection::Standard)
    throwInputError("bounces with the " + std::string(toString(s.projection)) + " projection");
  if (s.bounces > 0 && s.bounceSamples > s.samples) throwInputError("bounceSamples is more than samples");
  if (b.result.coefficientCount != s.bands * s.bands) throwInputError("bands and coefficients are inconsistent");
}

// Vertex counts are bounded far above any real bake (2^48) so that sums and byte sizes cannot wrap.
constexpr uint64_t kMaxVertices = uint64_t(1) << 48;
int intField(const json& o, const std::string& where, const char* key, int lo, int hi) {
  return int(jsonread::integer(o, where, key, lo, hi));
}
size_t countField(const json& o, const std::string& where, const char* key) {
  return size_t(jsonread::unsignedInteger(o, where, key, kMaxVertices));
}

// The instances; returns the sum of their vertex counts.
uint64_t readInstances(const json& j, std::vector<InstanceRange>* out) {
  const json& instances = jsonread::field(j, "", "instances");
  if (!instances.is_array()) throwInputError("instances is not an array");
  uint64_t next = 0;
  for (size_t i = 0; i < instances.size(); ++i) {
    const std::string where = "instances[" + std::to_string(i) + "]";
    const json& r = instances[i];
    InstanceRange ir;
    ir.node = intField(r, where, "node", 0, INT32_MAX);
    ir.mesh = intField(r, where, "mesh", 0, INT32_MAX);
    ir.primitive = intField(r, where, "primitive", 0, INT32_MAX);
    ir.firstVertex = countField(r, where, "firstVertex");
    ir.vertexCount = countField(r, where, "vertexCount");
    if (ir.firstVertex != next) throwInputError("instances are not contiguous");
    next += ir.vertexCount;
    if (next > kMaxVertices) throwInputError("the instances' vertex counts add up to more than 2^48");
    out->push_back(ir);
  }
  return next;
}

// raysPerVertex (settings.h) in words, for the message.
std::string raysFormula(const BakeSettings& s) {
  const bool ls = s.fit == Fit::LeastSquares, bounced = s.bounces > 0;
  if (ls && bounced) return "(samples x (surfaceSamples + 1) + bounces x bounceSamples)";
  if (ls) return "samples x surfaceSamples";
  return bounced ? "(samples + bounces x bounceSamples)" : "samples";
}

// "stats", checked against the settings.
void readStats(const json& j, StoredBake* out) {
  using namespace jsonread;
  BakeResult& r = out->result;
  const BakeSettings& s = out->settings;
  const json& stats = field(j, "", "stats");
  r.vertices = countField(stats, "stats", "vertices");
  r.rays = unsignedInteger(stats, "stats", "rays", UINT64_MAX);
  if (stats.contains("texelRays")) r.texelRays = unsignedInteger(stats, "stats", "texelRays", r.rays);
  const uint64_t perVertex = raysPerVertex(s);
  if (r.vertices > UINT64_MAX / perVertex || r.rays - r.texelRays != uint64_t(r.vertices) * perVertex)
    throwInputError("stats.rays " + std::to_string(r.rays) + " is not stats.texelRays + stats.vertices x " + raysFormula(s) + " (" +
                    std::to_string(r.vertices) + " x " + std::to_string(perVertex) + ")");
  r.seconds = nonNegative(stats, "stats", "seconds");
  if (stats.contains("unbakeableVertices")) r.unbakeableVertices = countField(stats, "stats", "unbakeableVertices");
  if (r.unbakeableVertices > r.vertices) throwInputError("stats.unbakeableVertices is more than stats.vertices");
  if (stats.contains("filledVertices")) r.filledVertices = countField(stats, "stats", "filledVertices");
  if (r.filledVertices > r.vertices) throwInputError("stats.filledVertices is more than stats.vertices");
  if (stats.contains("cache")) {
    const json& c = field(stats, "stats", "cache");
    r.cache.used = true;
    r.cache.reused = countField(c, "stats.cache", "reused");
    r.cache.traced = countField(c, "stats.cache", "traced");
    r.cache.secondsSaved = nonNegative(c, "stats.cache", "secondsSaved");
  }
}

// The "shard" object, if any, against the instances (sceneVertices: their sum).
void readShard(const json& j, uint64_t sceneVertices, StoredBake* out) {
  using namespace jsonread;
  if (!j.contains("shard")) {
    if (out->result.vertices != sceneVertices) throwInputError("stats.vertices differs from the sum of the instances");
    out->result.shard = {0, sceneVertices};
    return;
  }
  const json& sh = j.at("shard");
  out->sharded = true;
  ShardInfo& si = out->shard;
  si.index = intField(sh, "shard", "index", 0, INT32_MAX);
  si.count = intField(sh, "shard", "count", 1, INT32_MAX);
  si.firstVertex = countField(sh, "shard", "firstVertex");
  si.vertexCount = countField(sh, "shard", "vertexCount");
  si.sceneVertices = countField(sh, "shard", "sceneVertices");
  si.scene = intField(sh, "shard", "scene", -1, INT32_MAX);
  si.sceneDigest = text(sh, "shard", "sceneDigest");
  si.sceneWarnings = strings(sh, "shard", "sceneWarnings");
  if (si.index >= si.count) throwInputError("shard.index and shard.count are inconsistent");
  if (si.sceneVertices != sceneVertices) throwInputError("shard.sceneVertices differs from the sum of the instances");
  if (si.firstVertex > sceneVertices || si.vertexCount > sceneVertices - si.firstVertex)
    throwInputError("the shard's vertex range is outside the scene");
  if (out->result.vertices != si.vertexCount) throwInputError("stats.vertices differs from shard.vertexCount");
  out->settings.scene = si.scene;
  out->result.shard = {si.firstVertex, si.vertexCount};
}

// Everything of the manifest but its files: every field for its exact JSON type and range (json_read.h).
void readManifest(const json& j, StoredBake* out) {
  using namespace jsonread;
  if (!j.is_object() || !j.contains("format") || !j["format"].is_string() || j["format"] != "prtbake-transfer")
    throwInputError("not a prtbake-transfer manifest");
  out->version = intField(j, "", "version", 0, INT32_MAX);
  if (out->version != kManifestVersion) throwInputError("manifest version " + std::to_string(out->version) + " is not supported");
  out->generator = text(j, "", "generator");
  out->input = text(j, "", "input");
  readSettings(j, &out->settings);
  // Bakes before bounceSamples traced every sample in every bounce pass.
  if (out->settings.bounces > 0 && out->settings.bounceSamples == 0) out->settings.bounceSamples = out->settings.samples;
  BakeResult& r = out->result;
  r.bands = out->settings.bands;
  r.coefficientCount = intField(j, "", "coefficients", 1, kMaxCoefficients);
  r.channels = intField(j, "", "channels", 1, 3);
  if (r.channels == 2) throwInputError("channels must be 1 or 3");
  checkRecord(oneOf(j, "", "quantity", {"shadowed-diffuse-transfer", "interreflected-diffuse-transfer"}), *out);
  const json& basis = field(j, "", "basis");
  const json expected = basisJson();
  for (const auto& member : expected.items()) oneOf(basis, "basis", member.key().c_str(), {member.value().get<std::string>()});
  const uint64_t sceneVertices = readInstances(j, &r.instances);
  if (j.contains("warnings")) out->warnings = strings(j, "", "warnings");
  readStats(j, out);
  readShard(j, sceneVertices, out);
}

// The buffer: its size from the manifest, then its bytes, all finite.
void readBuffer(const json& j, const std::string& manifestPath, StoredBake* out) {
  using namespace jsonread;
  BakeResult& r = out->result;
  const uint64_t expected = uint64_t(r.vertices) * r.channels * r.coefficientCount * 4;
  const std::string binPath = floatBuffer(j, manifestPath, expected, &r.coefficients, &out->bufferUri);
  out->bufferBytes = expected;
  out->bufferPath = binPath;
  // A bake never writes NaN or infinity; one in the buffer is damage, which every reader would carry on.
  for (size_t k = 0; k < r.coefficients.size(); ++k)
    if (!std::isfinite(r.coefficients[k]))
      throwInputError("the buffer " + binPath + " holds a non-finite coefficient (" + std::to_string(r.coefficients[k]) + " at vertex " +
                      std::to_string(k / size_t(r.coefficientCount)) + ", coefficient " + std::to_string(k % size_t(r.coefficientCount)) +
                      ")");
}
}  // namespace

bool readBake(const std::string& manifestPath, StoredBake* out, std::string* error) {
  *out = StoredBake();
  *error = inputFileProblem(manifestPath, "a manifest");
  if (!error->empty()) return false;
  std::ifstream f(manifestPath, std::ios::binary);
  if (!f) {
    *error = manifestPath + ": cannot open the file";
    return false;
  }
  try {
    const json j = json::parse(f);
    readManifest(j, out);
    readBuffer(j, manifestPath, out);
    readLightmaps(j, manifestPath, out);
  } catch (const InputError& e) {
    *error = manifestPath + ": " + e.message;
    return false;
  } catch (const std::exception& e) {  // nlohmann's own (a parse error), bad_alloc
    *error = manifestPath + ": " + e.what();
    return false;
  }
  return true;
}

StoredBake storedBake(const BakeSettings& settings, BakeResult result) {
  StoredBake b;
  b.settings = resolved(settings);
  b.settings.threads = 0;
  b.settings.shard = 0;
  b.settings.shards = 1;
  b.result = std::move(result);
  b.generator = generatorName();
  return b;
}

}  // namespace prt

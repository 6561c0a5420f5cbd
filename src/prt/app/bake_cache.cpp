// bake_cache.cpp - see bake_cache.h.
#include "prt/app/bake_cache.h"

#include <sys/stat.h>
#include <unistd.h>
#include <utime.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "prt/files/settings_json.h"
#include "prt/math/fnv.h"
#include "prt/scene/paths.h"

namespace prt {

namespace {

constexpr char kMagic[] = "PRTBAKE-CACHE\n";  // 14 bytes, then the format version
constexpr uint32_t kFormat = 1;

// Two FNV-1a lanes (fnv.h) over the same bytes from different offset bases: a 128-bit digest (not cryptographic).
struct Digest {
  Fnv1a a, b{0x84222325cbf29ce4ull};
  void bytes(const void* p, size_t n) {
    a.bytes(p, n);
    b.bytes(p, n);
  }
  template <class T>
  void value(const T& v) {
    bytes(&v, sizeof v);
  }
  template <class T>
  void array(const std::vector<T>& v) {
    value(uint64_t(v.size()));
    bytes(v.data(), v.size() * sizeof(T));
  }
  void text(const std::string& s) {
    value(uint64_t(s.size()));
    bytes(s.data(), s.size());
  }
  void digest(const Digest& d) {
    value(d.a.h);
    value(d.b.h);
  }
  std::string hex() const { return formatted("%016llx%016llx", (unsigned long long)a.h, (unsigned long long)b.h); }
};

uint64_t checksum(const char* p, size_t n) {
  Fnv1a f;
  f.bytes(p, n);
  return f.h;
}

// Everything a Primitive holds but its material's copy of a colour, which instanceDigest adds where the bake reads it
// (more than a bake may read can only make entries miss, never match wrongly).
Digest primitiveDigest(const Primitive& p) {
  Digest d;
  d.value(int64_t(p.mesh));
  d.value(int64_t(p.primitive));
  d.array(p.positions);
  d.array(p.normals);
  d.array(p.triangles);
  d.value(uint8_t(p.normalsGenerated));
  d.value(int64_t(p.material));
  d.array(p.texcoords[0]);
  d.array(p.texcoords[1]);
  d.array(p.colors);
  d.array(p.tangents);
  return d;
}

void textureDigest(const Scene& scene, const TextureRef& t, Digest* d) {
  d->value(int64_t(t.image));
  d->value(int64_t(t.texCoord));
  d->value(int32_t(t.wrapS));
  d->value(int32_t(t.wrapT));
  d->bytes(t.transform.data(), sizeof(float) * t.transform.size());
  if (t.image < 0 || size_t(t.image) >= scene.images.size()) return;
  const TextureImage& img = scene.images[size_t(t.image)];
  d->value(int32_t(img.width));
  d->value(int32_t(img.height));
  d->value(uint8_t(img.linear));
  d->array(img.rgba);
}

// A material's factors and decoded textures (as the loader left them: only what the bake asked for).
Digest materialDigest(const Scene& scene, const Material& m) {
  Digest d;
  d.bytes(m.baseColorFactor.data(), sizeof(float) * 4);
  d.value(m.metallicFactor);
  d.value(uint8_t(m.metallicGiven));
  d.value(int32_t(m.alphaMode));
  d.value(m.alphaCutoff);
  d.value(uint8_t(m.doubleSided));
  d.value(m.normalScale);
  textureDigest(scene, m.baseColorTexture, &d);
  textureDigest(scene, m.metallicRoughnessTexture, &d);
  textureDigest(scene, m.normalTexture, &d);
  return d;
}

// Instance j as an occluder (and as a gatherer's source with bounces): its geometry, placement and, where the bake
// reads it (MASK cut-outs, bounces, a lightmap's normal map), its material.
Digest instanceDigest(const Scene& scene, const BakeSettings& s, size_t j, const std::vector<Digest>& prims,
                      const std::vector<Digest>& mats) {
  const Instance& in = scene.instances[j];
  const Primitive& p = scene.primitives[size_t(in.primitive)];
  Digest d;
  d.value(uint64_t(j));
  d.value(int64_t(in.node));
  d.bytes(in.world.m.data(), sizeof(double) * 16);
  d.digest(prims[size_t(in.primitive)]);
  const bool material = p.material >= 0 && size_t(p.material) < scene.materials.size();
  const Material* m = material ? &scene.materials[size_t(p.material)] : nullptr;
  const bool reads = m && (s.bounces > 0 || m->alphaMode == AlphaMode::Mask ||
                           (s.lightmap.width > 0 && !s.lightmap.ignoreNormalMaps && m->normalTexture.used()));
  d.value(uint8_t(reads));
  if (reads) d.digest(mats[size_t(p.material)]);
  if (s.bounces > 0 || (m && m->alphaMode == AlphaMode::Mask)) d.bytes(p.baseColor, sizeof p.baseColor);
  return d;
}

// Whether instance j's bounds come within reach of instance i's rays (bake_cache.h): i's bounds grown by the ray
// length, its origin offset and a rounding margin.
bool withinReach(const Bounds& bi, const Bounds& bj, double reach) {
  if (bi.empty() || bj.empty()) return false;
  for (int a = 0; a < 3; ++a)
    if (bj.lo[a] > bi.hi[a] + reach || bj.hi[a] < bi.lo[a] - reach) return false;
  return true;
}

// Binary little helpers for the entry format.
struct Writer {
  std::string out;
  template <class T>
  void value(const T& v) {
    out.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  template <class T>
  void array(const std::vector<T>& v) {
    value(uint64_t(v.size()));
    out.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
};

struct Reader {
  const char* p;
  size_t left;
  bool ok = true;
  template <class T>
  T value() {
    T v{};
    if (left < sizeof v) {
      ok = false;
      return v;
    }
    std::memcpy(&v, p, sizeof v);
    p += sizeof v;
    left -= sizeof v;
    return v;
  }
  template <class T>
  std::vector<T> array(uint64_t maxCount) {
    const uint64_t n = value<uint64_t>();
    if (!ok || n > maxCount || n > left / sizeof(T)) {
      ok = false;
      return {};
    }
    std::vector<T> v(static_cast<size_t>(n));
    std::memcpy(v.data(), p, size_t(n) * sizeof(T));
    p += n * sizeof(T);
    left -= size_t(n) * sizeof(T);
    return v;
  }
};

std::string entryPath(const std::string& dir, const std::string& key) { return dir + "/" + key + ".prtc"; }

}  // namespace

std::vector<std::string> cacheKeys(const Scene& scene, const BakeSettings& given) {
  const BakeSettings s = resolved(given);
  nlohmann::json settings = nlohmann::json::object();
  writeSettings(s, &settings);
  std::vector<Digest> prims, mats, inst;
  for (const Primitive& p : scene.primitives) prims.push_back(primitiveDigest(p));
  for (const Material& m : scene.materials) mats.push_back(materialDigest(scene, m));
  std::vector<Bounds> bounds;
  for (size_t j = 0; j < scene.instances.size(); ++j) {
    inst.push_back(instanceDigest(scene, s, j, prims, mats));
    bounds.push_back(instanceBounds(scene, scene.instances[j]));
  }
  std::vector<std::string> keys;
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    Digest d;
    d.text(generatorName());
    d.text(settings.dump());
    d.value(uint64_t(scene.instances.size()) * (s.bounces > 0 ? 1 : 0));  // with bounces, the whole scene
    d.digest(inst[i]);
    const Bounds& bi = bounds[i];
    const double size = std::max({bi.diagonal(), std::abs(bi.lo[0]), std::abs(bi.lo[1]), std::abs(bi.lo[2]), std::abs(bi.hi[0]),
                                  std::abs(bi.hi[1]), std::abs(bi.hi[2])});
    const double reach = s.maxDistance + s.originOffset * bi.diagonal() + 1e-4 * size + 1e-6;
    for (size_t j = 0; j < scene.instances.size(); ++j)
      if (j != i && (s.bounces > 0 || s.maxDistance == 0.0 || withinReach(bi, bounds[j], reach))) d.digest(inst[j]);
    keys.push_back(d.hex());
  }
  return keys;
}

std::string encodeCacheEntry(const std::string& key, const CacheEntry& e) {
  Writer w;
  w.value(int32_t(e.channels));
  w.value(int32_t(e.coefficientCount));
  w.array(e.coefficients);
  w.value(uint64_t(e.unbakeable));
  w.value(uint64_t(e.filled));
  w.value(e.seconds);
  w.value(uint8_t(e.hasLightmap));
  if (e.hasLightmap) {
    const Lightmap& l = e.lightmap;
    for (int v : {l.width, l.height, l.channels, l.coefficientCount, l.uvSet}) w.value(int32_t(v));
    w.value(uint64_t(l.coveredTexels));
    w.value(uint64_t(l.buriedTexels));
    w.value(l.rays);
    w.array(l.coefficients);
    w.array(l.normals);
    w.array(l.state);
  }
  std::string out(kMagic);
  Writer h;
  h.value(kFormat);
  out += h.out;
  out += key;
  Writer tail;
  tail.value(uint64_t(w.out.size()));
  tail.value(checksum(w.out.data(), w.out.size()));
  out += tail.out;
  out += w.out;
  return out;
}

bool decodeCacheEntry(const std::string& key, const std::string& bytes, CacheEntry* out, std::string* why) {
  const size_t magic = sizeof kMagic - 1, head = magic + 4 + key.size() + 16;
  if (bytes.size() < head || bytes.compare(0, magic, kMagic) != 0) {
    *why = "not a prtbake cache entry";
    return false;
  }
  Reader r{bytes.data() + magic, bytes.size() - magic};
  if (r.value<uint32_t>() != kFormat) {
    *why = "an entry of another format version";
    return false;
  }
  if (bytes.compare(magic + 4, key.size(), key) != 0) {
    *why = "the entry of another key";
    return false;
  }
  r.p += key.size();
  r.left -= key.size();
  const uint64_t size = r.value<uint64_t>(), sum = r.value<uint64_t>();
  if (size != r.left) {
    *why = "truncated (or with bytes after its end)";
    return false;
  }
  if (checksum(r.p, r.left) != sum) {
    *why = "its checksum does not match its contents";
    return false;
  }
  CacheEntry e;
  const uint64_t cap = uint64_t(1) << 40;
  e.channels = r.value<int32_t>();
  e.coefficientCount = r.value<int32_t>();
  e.coefficients = r.array<float>(cap);
  e.unbakeable = size_t(r.value<uint64_t>());
  e.filled = size_t(r.value<uint64_t>());
  e.seconds = r.value<double>();
  e.hasLightmap = r.value<uint8_t>() != 0;
  if (e.hasLightmap) {
    Lightmap& l = e.lightmap;
    l.width = r.value<int32_t>();
    l.height = r.value<int32_t>();
    l.channels = r.value<int32_t>();
    l.coefficientCount = r.value<int32_t>();
    l.uvSet = r.value<int32_t>();
    l.coveredTexels = size_t(r.value<uint64_t>());
    l.buriedTexels = size_t(r.value<uint64_t>());
    l.rays = r.value<uint64_t>();
    l.coefficients = r.array<float>(cap);
    l.normals = r.array<float>(cap);
    l.state = r.array<uint8_t>(cap);
    const size_t texels = size_t(std::max(l.width, 0)) * size_t(std::max(l.height, 0));
    if (r.ok && (l.state.size() != texels || l.normals.size() != 3 * texels ||
                 l.coefficients.size() != texels * size_t(std::max(l.channels, 0)) * size_t(std::max(l.coefficientCount, 0))))
      r.ok = false;
  }
  if (!r.ok || r.left != 0) {
    *why = "its contents are malformed";
    return false;
  }
  *out = std::move(e);
  return true;
}

BakeCache::BakeCache(std::string dir, uint64_t maxBytes) : dir_(std::move(dir)), maxBytes_(maxBytes) {}

std::string BakeCache::problem() const {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (!std::filesystem::is_directory(dir_, ec)) return dir_ + ": the cache folder does not exist and cannot be created";
  if (access(dir_.c_str(), W_OK | X_OK) != 0) return dir_ + ": the cache folder is not writable";
  return std::string();
}

bool BakeCache::read(const std::string& key, size_t vertices, int channels, int coefficientCount, bool lightmap, CacheEntry* out,
                     std::string* warning) const {
  warning->clear();
  const std::string path = entryPath(dir_, key);
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;  // not cached
  std::ostringstream ss;
  ss << in.rdbuf();
  std::string why;
  CacheEntry e;
  if (!decodeCacheEntry(key, ss.str(), &e, &why)) {
    *warning = path + ": " + why + "; ignored, recomputed and rewritten";
    return false;
  }
  if ((channels > 0 && e.channels != channels) || e.coefficientCount != coefficientCount ||
      e.coefficients.size() != vertices * size_t(e.channels) * size_t(coefficientCount) || e.hasLightmap != lightmap) {
    *warning = path + ": an entry of another shape than its key's bake; ignored, recomputed and rewritten";
    return false;
  }
  ::utime(path.c_str(), nullptr);  // used now (least recently used entries go first)
  *out = std::move(e);
  return true;
}

bool BakeCache::write(const std::string& key, const CacheEntry& entry, std::string* error) const {
  const std::string bytes = encodeCacheEntry(key, entry);
  std::random_device rd;
  const std::string tmp = dir_ + "/." + key + formatted(".%ld.%08x.tmp", long(getpid()), unsigned(rd()));
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size()));
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      *error = tmp + ": cannot write the cache entry";
      return false;
    }
  }
  if (std::rename(tmp.c_str(), entryPath(dir_, key).c_str()) != 0) {
    std::remove(tmp.c_str());
    *error = entryPath(dir_, key) + ": cannot store the cache entry";
    return false;
  }
  return true;
}

size_t BakeCache::evict(const std::vector<std::string>& usedKeys) const {
  if (maxBytes_ == 0) return 0;
  struct File {
    std::string path;
    uint64_t bytes;
    int64_t used;  // modification time, ns; for this bake's keys, after every time
  };
  std::map<std::string, int64_t> order;
  for (size_t k = 0; k < usedKeys.size(); ++k) order[usedKeys[k] + ".prtc"] = int64_t(k);
  std::vector<File> files;
  uint64_t total = 0;
  std::error_code ec;
  for (const auto& f : std::filesystem::directory_iterator(dir_, ec)) {
    const std::string p = f.path().string();
    if (p.size() < 5 || p.compare(p.size() - 5, 5, ".prtc") != 0) continue;
    struct stat st;
    if (::stat(p.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) continue;
    const auto mine = order.find(f.path().filename().string());
    files.push_back({p, uint64_t(st.st_size),
                     mine != order.end() ? INT64_MAX - int64_t(usedKeys.size()) + mine->second
                                         : int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec});
    total += uint64_t(st.st_size);
  }
  std::sort(files.begin(), files.end(), [](const File& x, const File& y) { return x.used != y.used ? x.used < y.used : x.path < y.path; });
  size_t removed = 0;
  for (const File& f : files) {
    if (total <= maxBytes_) break;
    if (std::remove(f.path.c_str()) == 0) ++removed;
    total -= f.bytes;
  }
  return removed;
}

namespace {

// The bake's part of instance i (its vertices' values, counts and lightmap) as an entry; seconds: its share.
CacheEntry entryOf(const BakeSettings& s, const BakeResult& r, size_t i, double seconds) {
  CacheEntry e;
  const InstanceRange& range = r.instances[i];
  const size_t stride = size_t(r.channels) * size_t(r.coefficientCount);
  e.channels = r.channels;
  e.coefficientCount = r.coefficientCount;
  e.coefficients.assign(r.coefficients.begin() + std::ptrdiff_t(range.firstVertex * stride),
                        r.coefficients.begin() + std::ptrdiff_t((range.firstVertex + range.vertexCount) * stride));
  e.unbakeable = i < r.instanceUnbakeable.size() ? r.instanceUnbakeable[i] : 0;
  e.filled = i < r.instanceFilled.size() ? r.instanceFilled[i] : 0;
  e.hasLightmap = s.lightmap.width > 0;
  if (e.hasLightmap) e.lightmap = r.lightmaps[i];
  e.seconds = seconds;
  return e;
}

// Fills the instances not traced (trace[i] == 0) of a bake with their entries, and the totals and counts of the
// whole bake from the parts.
void fillFromEntries(const BakeSettings& s, const std::vector<uint8_t>& trace, const std::vector<CacheEntry>& entries, int channels,
                     BakeResult* result) {
  const size_t n = trace.size(), stride = size_t(channels) * size_t(result->coefficientCount);
  if (result->channels != channels) {  // (nothing traced in a bake with bounces: its frame was baked without)
    result->channels = channels;
    result->coefficients.assign(result->vertices * stride, 0.0f);
  }
  std::vector<size_t> unbakeable(n, 0), filled(n, 0);
  for (size_t i = 0; i < n; ++i) {
    unbakeable[i] = i < result->instanceUnbakeable.size() ? result->instanceUnbakeable[i] : 0;
    filled[i] = i < result->instanceFilled.size() ? result->instanceFilled[i] : 0;
  }
  CacheStats& stats = result->cache;
  stats = CacheStats();
  stats.used = true;
  for (size_t i = 0; i < n; ++i) {
    if (trace[i]) continue;
    const CacheEntry& e = entries[i];
    std::copy(e.coefficients.begin(), e.coefficients.end(),
              result->coefficients.begin() + std::ptrdiff_t(result->instances[i].firstVertex * stride));
    unbakeable[i] = e.unbakeable;
    filled[i] = e.filled;
    if (e.hasLightmap) {
      result->lightmaps[i] = e.lightmap;
      result->lightmaps[i].instance = i;
    }
    ++stats.reused;
    stats.secondsSaved += e.seconds;
  }
  stats.traced = n - stats.reused;
  result->setUnbakeable(unbakeable);
  result->setFilled(filled);
  result->texelRays = 0;
  for (const Lightmap& l : result->lightmaps) result->texelRays += l.rays;
  result->rays = uint64_t(result->vertices) * raysPerVertex(s) + result->texelRays;
}

}  // namespace

bool bakeWithCache(const Scene& scene, const BakeSettings& given, const BakeCache& cache, BakeResult* result, std::string* error,
                   std::vector<std::string>* notes, BakeProgress* progress) {
  const BakeSettings s = resolved(given);
  const size_t n = scene.instances.size();
  const std::vector<std::string> keys = cacheKeys(scene, s);
  std::vector<CacheEntry> entries(n);
  std::vector<uint8_t> trace(n, 1);
  for (size_t i = 0; i < n; ++i) {
    const size_t vertices = scene.primitives[size_t(scene.instances[i].primitive)].positions.size();
    std::string warning;
    // (With bounces the channel count is the albedo's, which the key holds; without, one.)
    if (cache.read(keys[i], vertices, s.bounces > 0 ? 0 : 1, shCount(s.bands), s.lightmap.width > 0, &entries[i], &warning)) trace[i] = 0;
    if (!warning.empty()) notes->push_back(warning);
  }
  size_t missing = size_t(std::count(trace.begin(), trace.end(), 1));
  for (size_t i = 1; i < n && missing == 0; ++i)
    if (entries[i].channels != entries[0].channels) missing = 1;  // (their keys say they cannot differ)
  if (s.bounces > 0 && missing > 0) trace.assign(n, 1);           // the passes gather from every instance
  BakeSettings run = s;
  if (s.bounces > 0 && missing == 0) run.bounces = 0;  // nothing to trace: only the bake's frame (counts, instances)
  if (!bake(scene, run, result, error, progress, nullptr, &trace)) return false;
  fillFromEntries(s, trace, entries, missing == 0 && n > 0 ? entries[0].channels : result->channels, result);
  // Store what was traced, each with its share of the time (by rays).
  const double perRay = result->rays > 0 ? result->seconds / double(result->rays) : 0.0;
  for (size_t i = 0; i < n; ++i) {
    if (!trace[i]) continue;
    const uint64_t rays =
        uint64_t(result->instances[i].vertexCount) * raysPerVertex(s) + (s.lightmap.width > 0 ? result->lightmaps[i].rays : 0);
    std::string err;
    if (!cache.write(keys[i], entryOf(s, *result, i, perRay * double(rays)), &err)) notes->push_back(err);
  }
  std::vector<std::string> used;  // in the order read, then written
  for (size_t i = 0; i < n; ++i)
    if (!trace[i]) used.push_back(keys[i]);
  for (size_t i = 0; i < n; ++i)
    if (trace[i]) used.push_back(keys[i]);
  cache.evict(used);
  return true;
}

}  // namespace prt

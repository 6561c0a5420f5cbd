// bake_cache.cpp - see bake_cache.h.
#include "prt/app/bake_cache.h"

#include <sys/stat.h>
#include <unistd.h>
#include <utime.h>

#include <algorithm>
#include <chrono>
#include <atomic>
#include <cstring>
#include <filesystem>
#include <functional>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "prt/bake/trace.h"
#include "prt/files/settings_json.h"
#include "prt/math/fnv.h"
#include "prt/scene/paths.h"

namespace prt {

namespace {

constexpr char kMagic[] = "PRTBAKE-CACHE\n";  // 14 bytes, then the format version
constexpr uint32_t kFormat = 3;
constexpr char kOtherFormat[] = "an entry of another format version";  // (another program's: a miss, not a warning)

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

// Instance j as geometry a ray can meet (the cache's records of a scene, bake_cache.h): its world-space triangles
// and, where MASK cuts them out, its material; not its index or node, which no other instance's rays see.
Digest occluderDigest(const Scene& scene, size_t j, const std::vector<Digest>& prims, const std::vector<Digest>& mats) {
  const Instance& in = scene.instances[j];
  const Primitive& p = scene.primitives[size_t(in.primitive)];
  Digest d;
  d.bytes(in.world.m.data(), sizeof(double) * 16);
  d.digest(prims[size_t(in.primitive)]);
  if (isMasked(scene, p)) {
    d.digest(mats[size_t(p.material)]);
    d.bytes(p.baseColor, sizeof p.baseColor);
  }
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

// The records' names (bake_cache.h): a scene's list of occluders, an occluder's triangles.
std::string sceneName(const std::string& hex) { return "scene-" + hex; }
std::string geometryName(const std::string& hex) { return "geometry-" + hex; }

// An instance's triangles in world space as the tracer places them (trace.cpp: the world point, rounded to float).
struct WorldGeometry {
  std::vector<float> positions;  // 3 a vertex
  std::vector<uint32_t> triangles;
};
WorldGeometry worldGeometry(const Scene& scene, size_t j) {
  const Instance& in = scene.instances[j];
  const Primitive& p = scene.primitives[size_t(in.primitive)];
  WorldGeometry g;
  g.positions.reserve(3 * p.positions.size());
  for (const Vec3f& v : p.positions) {
    const Vec3d w = in.world.transformPoint({v[0], v[1], v[2]});
    for (int a = 0; a < 3; ++a) g.positions.push_back(float(w[a]));
  }
  g.triangles = p.triangles;
  return g;
}

// Every file of the cache: a magic line, the format version, its key (its name), the payload's size and checksum,
// the payload.
std::string framed(const std::string& key, const std::string& payload) {
  Writer h;
  h.value(kFormat);
  Writer tail;
  tail.value(uint64_t(payload.size()));
  tail.value(checksum(payload.data(), payload.size()));
  return std::string(kMagic) + h.out + key + tail.out + payload;
}

bool unframed(const std::string& key, const std::string& bytes, std::string* payload, std::string* why) {
  const size_t magic = sizeof kMagic - 1, head = magic + 4 + key.size() + 16;
  if (bytes.size() < head || bytes.compare(0, magic, kMagic) != 0) {
    *why = "not a prtbake cache entry";
    return false;
  }
  Reader r{bytes.data() + magic, bytes.size() - magic};
  if (r.value<uint32_t>() != kFormat) {
    *why = kOtherFormat;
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
  payload->assign(r.p, r.left);
  return true;
}

// The keys of a scene's entries, its occluders' digests and the digest of those in order (the scene record's name).
struct Keys {
  std::vector<std::string> entries;
  std::vector<std::string> occluders;
  std::string scene;
};

// The keys' scene part: the occluders' digests and the scene record's name; *prims and *mats, the primitives' and
// materials' digests.
Keys sceneKeys(const Scene& scene, std::vector<Digest>* prims, std::vector<Digest>* mats) {
  for (const Primitive& p : scene.primitives) prims->push_back(primitiveDigest(p));
  for (const Material& m : scene.materials) mats->push_back(materialDigest(scene, m));
  Keys k;
  Digest all;
  all.text(generatorName());
  for (size_t j = 0; j < scene.instances.size(); ++j) {
    const Digest o = occluderDigest(scene, j, *prims, *mats);
    all.digest(o);
    k.occluders.push_back(o.hex());
  }
  k.scene = all.hex();
  return k;
}

Keys keysOf(const Scene& scene, const BakeSettings& s) {
  nlohmann::json settings = nlohmann::json::object();
  writeSettings(s, &settings);
  std::vector<Digest> prims, mats, inst;
  Keys k = sceneKeys(scene, &prims, &mats);
  for (size_t j = 0; j < scene.instances.size(); ++j) inst.push_back(instanceDigest(scene, s, j, prims, mats));
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    Digest d;
    d.text(generatorName());
    d.text(settings.dump());
    d.value(uint64_t(scene.instances.size()) * (s.bounces > 0 ? 1 : 0));
    d.digest(inst[i]);
    if (s.bounces > 0)  // the passes gather from every instance and material
      for (size_t j = 0; j < scene.instances.size(); ++j)
        if (j != i) d.digest(inst[j]);
    k.entries.push_back(d.hex());
  }
  return k;
}

// A probe's key: the probe settings, its index (its rays' rotation is hashed from it) and point, the version; with
// bounces every instance and material (the vertex passes gather from all of them).
Keys probeKeysOf(const Scene& scene, const ProbeSettings& s, const std::vector<std::array<double, 3>>& points) {
  std::vector<Digest> prims, mats;
  Keys k = sceneKeys(scene, &prims, &mats);
  Digest base;
  base.text(generatorName());
  base.text("probes");
  for (int v : {s.bands, s.lightBands, s.samples, s.bounces, s.bounces > 0 ? s.vertexSamples : 0}) base.value(int32_t(v));
  base.value(s.seed);
  if (s.bounces > 0) {
    base.value(int32_t(s.albedo.source));
    base.value(s.albedo.constant);
    BakeSettings b;
    b.bounces = s.bounces;
    for (size_t j = 0; j < scene.instances.size(); ++j) base.digest(instanceDigest(scene, b, j, prims, mats));
  }
  for (size_t g = 0; g < points.size(); ++g) {
    Digest d = base;
    d.value(uint64_t(g));
    d.bytes(points[g].data(), sizeof(double) * 3);
    k.entries.push_back("probe-" + d.hex());
  }
  return k;
}

// A probe's entry: its own matrix (before any fill), validity, share of the time and the scene it holds for.
struct ProbeEntry {
  int channels = 1;
  std::vector<float> matrix;
  uint8_t valid = 0;
  double seconds = 0.0;
  std::string scene;
};

std::string probePayload(const ProbeEntry& e) {
  Writer w;
  w.value(int32_t(e.channels));
  w.array(e.matrix);
  w.value(e.valid);
  w.value(e.seconds);
  w.value(uint64_t(e.scene.size()));
  w.out += e.scene;
  return w.out;
}

bool parseProbeEntry(const std::string& payload, size_t perChannel, ProbeEntry* out) {
  Reader r{payload.data(), payload.size()};
  ProbeEntry e;
  e.channels = r.value<int32_t>();
  e.matrix = r.array<float>(payload.size());
  e.valid = r.value<uint8_t>();
  e.seconds = r.value<double>();
  const std::vector<char> scene = r.array<char>(64);
  e.scene.assign(scene.begin(), scene.end());
  if (!r.ok || r.left != 0 || (e.channels != 1 && e.channels != 3) || e.matrix.size() != size_t(e.channels) * perChannel || e.valid > 1)
    return false;
  *out = std::move(e);
  return true;
}

std::string entryPayload(const CacheEntry& e) {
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
  w.value(uint64_t(e.scene.size()));
  w.out += e.scene;
  w.array(e.burial);
  w.array(e.flags);
  return w.out;
}

}  // namespace

std::vector<std::string> cacheKeys(const Scene& scene, const BakeSettings& given) { return keysOf(scene, resolved(given)).entries; }

std::string encodeCacheEntry(const std::string& key, const CacheEntry& e) { return framed(key, entryPayload(e)); }

bool decodeCacheEntry(const std::string& key, const std::string& bytes, CacheEntry* out, std::string* why) {
  std::string payload;
  if (!unframed(key, bytes, &payload, why)) return false;
  Reader r{payload.data(), payload.size()};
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
  const std::vector<char> scene = r.array<char>(64);
  e.scene.assign(scene.begin(), scene.end());
  e.burial = r.array<uint8_t>(cap);
  e.flags = r.array<uint8_t>(cap);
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

bool BakeCache::load(const std::string& key, std::string* bytes) const {
  const std::string path = entryPath(dir_, key);
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::ostringstream ss;
  ss << in.rdbuf();
  *bytes = ss.str();
  ::utime(path.c_str(), nullptr);  // used now (least recently used entries go first)
  return true;
}

bool BakeCache::has(const std::string& key) const {
  struct stat st;
  return ::stat(entryPath(dir_, key).c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

bool BakeCache::read(const std::string& key, size_t vertices, int channels, int coefficientCount, bool lightmap, CacheEntry* out,
                     std::string* warning) const {
  warning->clear();
  std::string bytes, why;
  if (!load(key, &bytes)) return false;  // not cached
  CacheEntry e;
  if (!decodeCacheEntry(key, bytes, &e, &why)) {
    if (why != kOtherFormat) *warning = entryPath(dir_, key) + ": " + why + "; ignored, recomputed and rewritten";
    return false;
  }
  if ((channels > 0 && e.channels != channels) || e.coefficientCount != coefficientCount ||
      e.coefficients.size() != vertices * size_t(e.channels) * size_t(coefficientCount) || e.hasLightmap != lightmap ||
      (!e.burial.empty() && e.burial.size() != vertices) || (!e.flags.empty() && e.flags.size() != vertices)) {
    *warning = entryPath(dir_, key) + ": an entry of another shape than its key's bake; ignored, recomputed and rewritten";
    return false;
  }
  *out = std::move(e);
  return true;
}

bool BakeCache::readRecord(const std::string& key, std::string* payload, std::string* warning) const {
  warning->clear();
  std::string bytes, why;
  if (!load(key, &bytes)) return false;
  if (!unframed(key, bytes, payload, &why)) {
    if (why != kOtherFormat) *warning = entryPath(dir_, key) + ": " + why + "; ignored and removed";
    std::remove(entryPath(dir_, key).c_str());  // (written again when a bake needs it)
    return false;
  }
  return true;
}

bool BakeCache::write(const std::string& key, const CacheEntry& entry, std::string* error) const {
  return writeFile(key, encodeCacheEntry(key, entry), error);
}

bool BakeCache::writeRecord(const std::string& key, const std::string& payload, std::string* error) const {
  return writeFile(key, framed(key, payload), error);
}

bool BakeCache::writeFile(const std::string& key, const std::string& bytes, std::string* error) const {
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

size_t BakeCache::removeStaleTemporaries() const {
  const auto now = std::chrono::system_clock::now();
  size_t removed = 0;
  std::error_code ec;
  for (const auto& f : std::filesystem::directory_iterator(dir_, ec)) {
    const std::string name = f.path().filename().string();
    struct stat st;
    if (name.size() < 5 || name[0] != '.' || name.compare(name.size() - 4, 4, ".tmp") != 0 || ::stat(f.path().c_str(), &st) != 0 ||
        !S_ISREG(st.st_mode))
      continue;
    const auto written = std::chrono::system_clock::from_time_t(st.st_mtim.tv_sec);
    if (now - written > std::chrono::hours(1) && std::remove(f.path().c_str()) == 0) ++removed;
  }
  return removed;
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

// The bake's part of instance i (its vertices' values, counts, burial and lightmap) as an entry of the scene record
// `scene`; seconds: its share.
CacheEntry entryOf(const BakeSettings& s, const BakeResult& r, size_t i, double seconds, const std::string& scene) {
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
  if (!r.burial.empty())
    e.burial.assign(r.burial.begin() + std::ptrdiff_t(range.firstVertex),
                    r.burial.begin() + std::ptrdiff_t(range.firstVertex + range.vertexCount));
  if (!r.vertexFlags.empty())
    e.flags.assign(r.vertexFlags.begin() + std::ptrdiff_t(range.firstVertex),
                   r.vertexFlags.begin() + std::ptrdiff_t(range.firstVertex + range.vertexCount));
  e.seconds = seconds;
  e.scene = scene;
  return e;
}
// Fills the instances needed and not traced (trace[i] == 0) of a bake with their entries, and the totals and counts
// of the whole bake from the parts.
void fillFromEntries(const BakeSettings& s, const std::vector<uint8_t>& needed, const std::vector<uint8_t>& trace,
                     const std::vector<CacheEntry>& entries, int channels, BakeResult* result) {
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
    if (trace[i] || !needed[i]) continue;
    const CacheEntry& e = entries[i];
    std::copy(e.coefficients.begin(), e.coefficients.end(),
              result->coefficients.begin() + std::ptrdiff_t(result->instances[i].firstVertex * stride));
    if (result->vertexFlags.size() == result->vertices && e.flags.size() == result->instances[i].vertexCount)
      std::copy(e.flags.begin(), e.flags.end(), result->vertexFlags.begin() + std::ptrdiff_t(result->instances[i].firstVertex));
    unbakeable[i] = e.unbakeable;
    filled[i] = e.filled;
    if (e.hasLightmap) {
      result->lightmaps[i] = e.lightmap;
      result->lightmaps[i].instance = i;
    }
    ++stats.reused;
    stats.secondsSaved += e.seconds;
  }
  stats.traced = size_t(std::count(needed.begin(), needed.end(), 1)) - stats.reused;
  result->setUnbakeable(unbakeable);
  result->setFilled(filled);
  result->texelRays = 0;
  for (const Lightmap& l : result->lightmaps) result->texelRays += l.rays;
  result->rays = uint64_t(result->vertices) * raysPerVertex(s) + result->texelRays;
}

// The edit between an earlier scene (its record) and this one: the occluders in one and not in the other, as a
// scene of world-space triangles (changed), and per instance of this scene whether it is in both (kept).
struct Edit {
  Scene changed;
  std::vector<Bounds> bounds;  // per instance of changed
  std::vector<uint8_t> kept;
  std::vector<std::string> records;  // the records it was read from (the earlier scene's, the removed occluders')
};

void addTriangles(Edit* edit, std::vector<float> positions, std::vector<uint32_t> triangles) {
  Scene& scene = edit->changed;
  Primitive p;
  for (size_t v = 0; v + 2 < positions.size(); v += 3) p.positions.push_back({positions[v], positions[v + 1], positions[v + 2]});
  p.triangles = std::move(triangles);
  Instance in;
  in.primitive = int(scene.primitives.size());
  scene.primitives.push_back(std::move(p));
  scene.instances.push_back(in);
  edit->bounds.push_back(instanceBounds(scene, scene.instances.back()));
}

// False if the earlier scene's records are gone or unsound (a warning in notes): its entries are then re-traced.
bool editSince(const BakeCache& cache, const Scene& scene, const Keys& k, const std::string& old, Edit* out,
               std::vector<std::string>* notes) {
  std::string payload, warning;
  const bool read = cache.readRecord(sceneName(old), &payload, &warning);
  if (!warning.empty()) notes->push_back(warning);
  if (!read) return false;
  Reader r{payload.data(), payload.size()};
  const std::vector<char> list = r.array<char>(payload.size());
  if (!r.ok || r.left != 0 || list.size() % 32 != 0) {
    notes->push_back(sceneName(old) + ".prtc: malformed; ignored");
    return false;
  }
  std::map<std::string, size_t> before;  // the earlier scene's occluders, those not matched in this one
  for (size_t x = 0; x < list.size(); x += 32) ++before[std::string(list.data() + x, 32)];
  out->kept.assign(scene.instances.size(), 0);
  for (size_t j = 0; j < scene.instances.size(); ++j) {
    const auto it = before.find(k.occluders[j]);
    if (it == before.end() || it->second == 0) {
      WorldGeometry g = worldGeometry(scene, j);
      addTriangles(out, std::move(g.positions), std::move(g.triangles));
      continue;
    }
    --it->second;
    out->kept[j] = 1;
  }
  out->records.push_back(sceneName(old));
  for (const auto& [hex, left] : before) {
    if (left == 0) continue;
    out->records.push_back(geometryName(hex));
    const bool have = cache.readRecord(geometryName(hex), &payload, &warning);
    if (!warning.empty()) notes->push_back(warning);
    if (!have) return false;
    Reader g{payload.data(), payload.size()};
    std::vector<float> positions = g.array<float>(payload.size());
    std::vector<uint32_t> triangles = g.array<uint32_t>(payload.size());
    bool ok = g.ok && g.left == 0 && positions.size() % 3 == 0 && triangles.size() % 3 == 0;
    for (size_t t = 0; ok && t < triangles.size(); ++t) ok = triangles[t] < positions.size() / 3;
    if (!ok) {
      notes->push_back(geometryName(hex) + ".prtc: malformed; ignored");
      return false;
    }
    addTriangles(out, std::move(positions), std::move(triangles));
  }
  return true;
}

// Whether some instance of the edit comes within reach of instance i's rays (with --max-distance; without, all do).
bool editInReach(const Scene& scene, const BakeSettings& s, size_t i, const Edit& edit) {
  if (s.maxDistance == 0.0) return true;
  const Bounds bi = instanceBounds(scene, scene.instances[i]);
  const double size = std::max({bi.diagonal(), std::abs(bi.lo[0]), std::abs(bi.lo[1]), std::abs(bi.lo[2]), std::abs(bi.hi[0]),
                                std::abs(bi.hi[1]), std::abs(bi.hi[2])});
  const double reach = s.maxDistance + s.originOffset * bi.diagonal() + 1e-4 * size + 1e-6;
  for (const Bounds& b : edit.bounds)
    if (withinReach(bi, b, reach)) return true;
  return false;
}

// The ray test (bake_cache.h) of the candidates (instances with an entry of the earlier scene): per instance, 1 where
// a query of its bake meets the edit (or the test cannot be made), 0 where none does. truth: this scene's tracer.
std::vector<uint8_t> rayTest(const Scene& scene, const BakeSettings& s, const Edit& edit, const std::vector<size_t>& candidates,
                             const std::vector<CacheEntry>& entries, const Tracer& truth) {
  std::vector<uint8_t> meets(scene.instances.size(), 1);
  std::string err;
  const std::unique_ptr<Tracer> unchanged = Tracer::build(scene, s.threads, &err, &edit.kept);
  std::atomic<bool> met{false};
  const std::unique_ptr<Tracer> blind = unchanged ? Tracer::witness(edit.changed, *unchanged, nullptr, &met, s.threads, &err) : nullptr;
  const std::unique_ptr<Tracer> told = unchanged ? Tracer::witness(edit.changed, *unchanged, &truth, &met, s.threads, &err) : nullptr;
  if (!blind || !told) return meets;
  std::vector<uint8_t> burial(scene.vertexCount(), 0), only(scene.instances.size(), 0);
  size_t first = 0;
  std::vector<size_t> firstVertex;
  for (const Instance& in : scene.instances) {
    firstVertex.push_back(first);
    first += scene.primitives[size_t(in.primitive)].positions.size();
  }
  for (size_t i : candidates) {
    const size_t nv = scene.primitives[size_t(scene.instances[i].primitive)].positions.size();
    if (s.fit == Fit::Filled && entries[i].burial.size() != nv) continue;  // (its burial not known: re-traced)
    std::copy(entries[i].burial.begin(), entries[i].burial.end(), burial.begin() + std::ptrdiff_t(firstVertex[i]));
    only[i] = 1;
    met = false;
    const BakeTracing tracing{blind.get(), told.get(), &burial};
    BakeResult scratch;
    const bool baked = bake(scene, s, &scratch, &err, nullptr, nullptr, &only, &tracing);
    meets[i] = !baked || met ? 1 : 0;
    only[i] = 0;
    std::fill(burial.begin() + std::ptrdiff_t(firstVertex[i]), burial.begin() + std::ptrdiff_t(firstVertex[i] + nv), 0);
  }
  return meets;
}

// Which entries read (trace[i] == 0; scenes[i], the scene each names) still hold for this scene: those of this
// scene's record, and those of an earlier scene whose results no edit since can change, as `test` finds (given the
// edit and the candidates, the entries of that scene: per index 1 where the edit can change it). The others get
// trace[i] = 1, the ones kept of an earlier scene refresh[i] = 1; *tested counts those the test kept. The records the
// kept ones were checked with go to *records (an entry not rewritten for this scene needs them next time).
using EditTest = std::function<std::vector<uint8_t>(const Edit& edit, const std::vector<size_t>& candidates)>;
void checkEntries(const Scene& scene, const BakeCache& cache, const Keys& k, const std::vector<std::string>& scenes, const EditTest& test,
                  std::vector<uint8_t>* trace, std::vector<uint8_t>* refresh, size_t* tested, std::vector<std::string>* records,
                  std::vector<std::string>* notes) {
  std::map<std::string, std::vector<size_t>> byScene;  // the entries of earlier scenes, by scene
  for (size_t i = 0; i < trace->size(); ++i)
    if (!(*trace)[i] && scenes[i] != k.scene) byScene[scenes[i]].push_back(i);
  for (const auto& [old, members] : byScene) {
    Edit edit;
    if (!editSince(cache, scene, k, old, &edit, notes)) {
      for (size_t i : members) (*trace)[i] = 1;
      continue;
    }
    for (size_t i : members) (*refresh)[i] = 1;
    if (edit.changed.instances.empty()) continue;  // (the same occluders in another order)
    const std::vector<uint8_t> meets = test(edit, members);
    for (size_t i : members) {
      (*trace)[i] = meets[i];
      (*refresh)[i] = !meets[i];
      *tested += meets[i] ? 0 : 1;
    }
    records->insert(records->end(), edit.records.begin(), edit.records.end());
  }
}

// The vertex bakes' test: instances out of the edit's reach are kept, the others go through the ray test (rayTest);
// *truth: this scene's tracer, built for it.
std::vector<uint8_t> instancesMeeting(const Scene& scene, const BakeSettings& s, const Edit& edit, const std::vector<size_t>& members,
                                      const std::vector<CacheEntry>& entries, std::unique_ptr<Tracer>* truth) {
  std::vector<uint8_t> meets(scene.instances.size(), 0);
  std::vector<size_t> candidates;
  for (size_t i : members)
    if (editInReach(scene, s, i, edit)) candidates.push_back(i);
  if (candidates.empty()) return meets;
  std::string err;
  if (!*truth) *truth = Tracer::build(scene, s.threads, &err);
  if (!*truth) return std::vector<uint8_t>(scene.instances.size(), 1);
  const std::vector<uint8_t> tested = rayTest(scene, s, edit, candidates, entries, **truth);
  for (size_t i : candidates) meets[i] = tested[i];
  return meets;
}

// The records the next bake's ray test reads: this scene's occluders in order, and each one's triangles.
void writeRecords(const Scene& scene, const BakeCache& cache, const Keys& k, std::vector<std::string>* used,
                  std::vector<std::string>* notes) {
  std::string err;
  if (!cache.has(sceneName(k.scene))) {
    Writer w;
    std::string list;
    for (const std::string& o : k.occluders) list += o;
    w.value(uint64_t(list.size()));
    w.out += list;
    if (!cache.writeRecord(sceneName(k.scene), w.out, &err)) notes->push_back(err);
  }
  used->push_back(sceneName(k.scene));
  for (size_t j = 0; j < scene.instances.size(); ++j) {
    if (!cache.has(geometryName(k.occluders[j]))) {
      const WorldGeometry g = worldGeometry(scene, j);
      Writer w;
      w.array(g.positions);
      w.array(g.triangles);
      if (!cache.writeRecord(geometryName(k.occluders[j]), w.out, &err)) notes->push_back(err);
    }
    used->push_back(geometryName(k.occluders[j]));
  }
}

}  // namespace

namespace {

// The instances a bake of settings s needs: all, or a shard's, those with a vertex in its range or (with lightmaps) in
// its instance range (bake.h, shardRange; lightmap.h).
std::vector<uint8_t> neededInstances(const Scene& scene, const BakeSettings& s) {
  const size_t n = scene.instances.size();
  if (s.shards <= 1) return std::vector<uint8_t>(n, 1);
  std::vector<uint8_t> needed(n, 0);
  const VertexRange range = shardRange(scene.vertexCount(), s.shard, s.shards), mine = shardRange(n, s.shard, s.shards);
  for (size_t i = 0, first = 0; i < n; ++i) {
    const size_t count = scene.primitives[size_t(scene.instances[i].primitive)].positions.size();
    const bool vertices = first < range.first + range.count && range.first < first + count;
    const bool lightmap = s.lightmap.width > 0 && i >= mine.first && i < mine.first + mine.count;
    needed[i] = vertices || lightmap ? 1 : 0;
    first += count;
  }
  return needed;
}

// The shard of settings s of a whole bake (with its per-vertex flags): its vertices' values and counts, its instances'
// lightmaps, its rays, as the shard's own bake has them (bake.h: no value depends on the shard).
void sliceShard(const BakeSettings& s, BakeResult* r) {
  const VertexRange range = shardRange(r->vertices, s.shard, s.shards), mine = shardRange(r->instances.size(), s.shard, s.shards);
  const size_t stride = size_t(r->channels) * size_t(r->coefficientCount);
  r->coefficients = std::vector<float>(r->coefficients.begin() + std::ptrdiff_t(range.first * stride),
                                       r->coefficients.begin() + std::ptrdiff_t((range.first + range.count) * stride));
  std::vector<size_t> unbakeable(r->instances.size(), 0), filled(r->instances.size(), 0);
  for (size_t i = 0; i < r->instances.size(); ++i)
    for (size_t v = r->instances[i].firstVertex; v < r->instances[i].firstVertex + r->instances[i].vertexCount; ++v)
      if (v >= range.first && v < range.first + range.count && v < r->vertexFlags.size()) {
        unbakeable[i] += (r->vertexFlags[v] & kVertexUnbakeable) ? 1 : 0;
        filled[i] += (r->vertexFlags[v] & kVertexFilled) ? 1 : 0;
      }
  r->setUnbakeable(unbakeable);
  r->setFilled(filled);
  const auto slice = [&](std::vector<uint8_t>& v) {
    if (!v.empty())
      v = std::vector<uint8_t>(v.begin() + std::ptrdiff_t(range.first), v.begin() + std::ptrdiff_t(range.first + range.count));
  };
  slice(r->vertexFlags);
  slice(r->burial);
  if (s.lightmap.width > 0)
    r->lightmaps = std::vector<Lightmap>(r->lightmaps.begin() + std::ptrdiff_t(mine.first),
                                         r->lightmaps.begin() + std::ptrdiff_t(mine.first + mine.count));
  r->vertices = range.count;
  r->shard = range;
  r->texelRays = 0;
  for (const Lightmap& l : r->lightmaps) r->texelRays += l.rays;
  r->rays = uint64_t(range.count) * raysPerVertex(s) + r->texelRays;
}

}  // namespace

bool bakeWithCache(const Scene& scene, const BakeSettings& given, const BakeCache& cache, BakeResult* result, std::string* error,
                   std::vector<std::string>* notes, BakeProgress* progress) {
  BakeSettings s = resolved(given);  // the whole scene's bake (a shard's is cut from it: sliceShard)
  const BakeSettings shard = s;
  s.shard = 0;
  s.shards = 1;
  if (shard.shards > 1 && (shard.bounces > 0 || shard.fit == Fit::LeastSquares)) {
    *error = "--cache with --shard: not with bounces or --fit least-squares (they bake the whole scene)";
    return false;
  }
  const size_t n = scene.instances.size();
  const Keys k = keysOf(scene, s);
  const std::vector<uint8_t> needed = neededInstances(scene, shard);
  std::vector<CacheEntry> entries(n);
  std::vector<uint8_t> trace(needed), refresh(n, 0);
  for (size_t i = 0; i < n; ++i) {
    if (!needed[i]) continue;
    const size_t vertices = scene.primitives[size_t(scene.instances[i].primitive)].positions.size();
    std::string warning;
    // (With bounces the channel count is the albedo's, which the key holds; without, one.)
    if (cache.read(k.entries[i], vertices, s.bounces > 0 ? 0 : 1, shCount(s.bands), s.lightmap.width > 0, &entries[i], &warning))
      trace[i] = 0;
    if (!warning.empty()) notes->push_back(warning);
  }
  size_t tested = 0;
  std::unique_ptr<Tracer> truth;
  if (s.bounces == 0) {
    std::vector<std::string> scenes;
    for (size_t i = 0; i < n; ++i) scenes.push_back(needed[i] ? entries[i].scene : k.scene);
    const EditTest test = [&](const Edit& edit, const std::vector<size_t>& members) {
      return instancesMeeting(scene, s, edit, members, entries, &truth);
    };
    std::vector<std::string> records;  // (the kept entries are rewritten for this scene)
    checkEntries(scene, cache, k, scenes, test, &trace, &refresh, &tested, &records, notes);
  }
  size_t missing = size_t(std::count(trace.begin(), trace.end(), 1));
  for (size_t i = 1; i < n && missing == 0; ++i)
    if (entries[i].channels != entries[0].channels) missing = 1;  // (their keys say they cannot differ; with bounces all needed)
  if (s.bounces > 0 && missing > 0) trace.assign(n, 1);           // the passes gather from every instance
  BakeSettings run = s;
  if (s.bounces > 0 && missing == 0) run.bounces = 0;  // nothing to trace: only the bake's frame (counts, instances)
  const BakeTracing withTruth{truth.get(), nullptr, nullptr};
  if (progress) {
    progress->cacheTraced = size_t(std::count(trace.begin(), trace.end(), 1));
    progress->cacheReused = size_t(std::count(needed.begin(), needed.end(), 1)) - progress->cacheTraced;
    progress->cached = true;
  }
  if (!bake(scene, run, result, error, progress, nullptr, &trace, truth ? &withTruth : nullptr)) return false;
  fillFromEntries(s, needed, trace, entries, missing == 0 && n > 0 ? entries[0].channels : result->channels, result);
  result->cache.checked = tested;
  // Store what was traced, each with its share of the time (by rays), and the entries kept for this scene.
  const double perRay = result->rays > 0 ? result->seconds / double(result->rays) : 0.0;
  std::vector<std::string> used;  // in the order read, then written
  for (size_t i = 0; i < n; ++i)
    if (needed[i] && !trace[i]) used.push_back(k.entries[i]);
  for (size_t i = 0; i < n; ++i) {
    std::string err;
    if (trace[i]) {
      const uint64_t rays =
          uint64_t(result->instances[i].vertexCount) * raysPerVertex(s) + (s.lightmap.width > 0 ? result->lightmaps[i].rays : 0);
      if (!cache.write(k.entries[i], entryOf(s, *result, i, perRay * double(rays), k.scene), &err)) notes->push_back(err);
      used.push_back(k.entries[i]);
    } else if (refresh[i]) {
      CacheEntry e = entries[i];
      e.scene = k.scene;
      if (!cache.write(k.entries[i], e, &err)) notes->push_back(err);
    }
  }
  if (s.bounces == 0) writeRecords(scene, cache, k, &used, notes);
  cache.removeStaleTemporaries();
  cache.evict(used);
  if (shard.shards > 1) sliceShard(shard, result);
  return true;
}

namespace {

// The probes' entries that are there and sound for these settings (channels: one without bounces, else all alike),
// trace[g] = 0 for them.
void readProbeEntries(const BakeCache& cache, const ProbeSettings& s, const Keys& k, std::vector<ProbeEntry>* entries,
                      std::vector<uint8_t>* trace, std::vector<std::string>* notes) {
  const size_t perChannel = size_t(shCount(s.bands)) * size_t(shCount(s.lightBands));
  for (size_t g = 0; g < k.entries.size(); ++g) {
    std::string payload, warning;
    const bool read = cache.readRecord(k.entries[g], &payload, &warning);
    if (!warning.empty()) notes->push_back(warning);
    if (!read) continue;
    ProbeEntry& e = (*entries)[g];
    if (!parseProbeEntry(payload, perChannel, &e) || (s.bounces == 0 && e.channels != 1)) {
      notes->push_back(k.entries[g] + ".prtc: malformed or of another shape; ignored, recomputed and rewritten");
      continue;
    }
    (*trace)[g] = 0;
  }
  int channels = 0;
  for (size_t g = 0; g < trace->size(); ++g)
    if (!(*trace)[g]) {
      if (channels != 0 && (*entries)[g].channels != channels) std::fill(trace->begin(), trace->end(), 1);
      channels = (*entries)[g].channels;
    }
}

}  // namespace

bool bakeProbesWithCache(const Scene& scene, const ProbeSettings& given, const std::vector<std::array<double, 3>>& points,
                         const ProbeGrid* grid, const BakeCache& cache, ProbeResult* result, std::string* error,
                         std::vector<std::string>* notes) {
  ProbeSettings s = given;
  if (s.lightBands == 0) s.lightBands = s.bands;
  const size_t n = points.size(), perChannel = size_t(shCount(s.bands)) * size_t(shCount(s.lightBands));
  const Keys k = probeKeysOf(scene, s, points);
  std::vector<ProbeEntry> entries(n);
  ProbeReuse reuse;
  reuse.trace.assign(n, 1);
  std::vector<uint8_t> refresh(n, 0);
  readProbeEntries(cache, s, k, &entries, &reuse.trace, notes);
  size_t tested = 0;
  std::vector<std::string> records;  // of the earlier scenes the kept entries name: they are not rewritten
  if (s.bounces > 0 && std::count(reuse.trace.begin(), reuse.trace.end(), 1) > 0) reuse.trace.assign(n, 1);
  if (s.bounces == 0) {
    std::vector<std::string> scenes;
    for (const ProbeEntry& e : entries) scenes.push_back(e.scene);
    const EditTest test = [&](const Edit& edit, const std::vector<size_t>& members) {
      std::string err;
      const std::unique_ptr<Tracer> unchanged = Tracer::build(scene, s.threads, &err, &edit.kept);
      std::atomic<bool> met{false};
      const std::unique_ptr<Tracer> blind = unchanged ? Tracer::witness(edit.changed, *unchanged, nullptr, &met, s.threads, &err) : nullptr;
      return blind ? probesMeeting(s, points, members, *blind) : std::vector<uint8_t>(n, 1);
    };
    checkEntries(scene, cache, k, scenes, test, &reuse.trace, &refresh, &tested, &records, notes);
  }
  for (size_t g = 0; g < n; ++g)
    if (!reuse.trace[g]) reuse.channels = entries[g].channels;
  const size_t stride = size_t(reuse.channels) * perChannel;
  reuse.matrices.assign(n * stride, 0.0f);
  reuse.valid.assign(n, 0);
  double saved = 0.0;
  for (size_t g = 0; g < n; ++g)
    if (!reuse.trace[g]) {
      std::copy(entries[g].matrix.begin(), entries[g].matrix.end(), reuse.matrices.begin() + std::ptrdiff_t(g * stride));
      reuse.valid[g] = entries[g].valid;
      saved += entries[g].seconds;
    }
  if (!bakeProbes(scene, s, points, grid, result, error, &reuse)) return false;
  CacheStats& stats = result->cache;
  stats.used = true;
  stats.traced = size_t(std::count(reuse.trace.begin(), reuse.trace.end(), 1));
  stats.reused = n - stats.traced;
  stats.checked = tested;
  stats.secondsSaved = saved;
  // Store what was traced, each with its share of the time. The entries kept are not rewritten for this scene (many
  // small files: rewriting them cost more than tracing), so they keep naming the scene they were made in, which the
  // next bake's ray test compares with (the records kept for it).
  const size_t own = size_t(result->channels) * perChannel;
  const double perProbe = stats.traced > 0 ? result->seconds / double(stats.traced) : 0.0;
  std::vector<std::string> used;
  for (size_t g = 0; g < n; ++g) {
    ProbeEntry e = entries[g];
    if (reuse.trace[g]) {
      e.channels = result->channels;
      e.matrix.assign(result->ownMatrices.begin() + std::ptrdiff_t(g * own), result->ownMatrices.begin() + std::ptrdiff_t((g + 1) * own));
      e.valid = result->valid[g];
      e.seconds = perProbe;
    }
    e.scene = k.scene;
    std::string err;
    if (reuse.trace[g] && !cache.writeRecord(k.entries[g], probePayload(e), &err)) notes->push_back(err);
    used.push_back(k.entries[g]);
  }
  used.insert(used.end(), records.begin(), records.end());
  result->ownMatrices = std::vector<float>();
  if (s.bounces == 0) writeRecords(scene, cache, k, &used, notes);
  cache.removeStaleTemporaries();
  cache.evict(used);
  return true;
}

}  // namespace prt

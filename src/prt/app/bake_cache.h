// bake_cache.h - incremental re-bakes: per-instance results kept in a folder (`prtbake bake --cache DIR`) and
// reused exactly, so that a bake through the cache is bit for bit the clean bake (its manifest differs only in
// the run's own figures, stats.seconds and stats.cache).
//
// What an instance's result depends on (bake.h, lightmap.h): its primitive (positions, normals, triangles; with
// lightmaps the UV set, and a normal map's tangents, UVs and texture), its node, world matrix and index in the
// scene (its rays' angles are hashed from the index), the bake's identity settings (seed included), the program's
// version, and what its rays can meet: the other instances' geometry, and through MASK cut-outs their materials'
// alpha. Its key is a 128-bit digest of all of that, where "the other instances" are those within its reach:
//   * with --max-distance D, every instance whose world bounds come within D (plus its origin offset and a
//     rounding margin) of its own bounds: a ray of length D from its surface cannot meet any other (the test
//     is conservative: boxes, not rays);
//   * without it, every instance (rays are unbounded);
//   * with bounces, every instance and material whatever D (the passes gather from all of them).
// So an edit re-traces the edited instances and those whose reach meets them before or after the edit; the rest
// keep their entries. Deleting or inserting an instance renumbers those after it, whose entries then miss.
//
// Entries: DIR/<key, 32 hex digits>.prtc, written to a temporary file in DIR and renamed over (atomic on POSIX: a
// concurrent bake sees a whole entry or none; two bakes writing the same key write the same bytes). Each starts
// with a magic line, its format version and its key, and carries a 64-bit FNV-1a checksum of its payload: a
// truncated, corrupt or foreign file (another key's, another program's) is reported, ignored and rewritten, never
// trusted. The digests and the checksum are not cryptographic: the cache trusts who may write to DIR. Reading an
// entry touches its modification time; with a size limit, the least recently used entries are removed after a
// bake until the folder's entries fit.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "prt/bake/bake.h"
#include "prt/scene/scene.h"

namespace prt {

// An instance's part of a bake.
struct CacheEntry {
  std::vector<float> coefficients;  // its vertices' values, [vertex][channel][coefficient]
  int channels = 1, coefficientCount = 0;
  size_t unbakeable = 0, filled = 0;
  bool hasLightmap = false;
  Lightmap lightmap;     // with lightmaps (its `instance` is set on use)
  double seconds = 0.0;  // its share of the bake's time when it was made (rays over all rays)
};

// Per instance of scene, the 32-hex-digit key of its result under settings (resolved), as described above.
std::vector<std::string> cacheKeys(const Scene& scene, const BakeSettings& settings);

class BakeCache {
 public:
  // maxBytes 0: no limit.
  BakeCache(std::string dir, uint64_t maxBytes);
  // Creates the folder if missing; empty, or why it cannot be used (not creatable, not a folder, not writable).
  std::string problem() const;
  // The entry of key, if there is a sound one of that shape (channels x coefficients, vertex count, lightmap or
  // not); a file that is not is reported in *warning and treated as missing.
  bool read(const std::string& key, size_t vertices, int channels, int coefficientCount, bool lightmap, CacheEntry* out,
            std::string* warning) const;
  // Stores entry under key (atomically); false with *error.
  bool write(const std::string& key, const CacheEntry& entry, std::string* error) const;
  // Removes the least recently used entries until those left fit in maxBytes (no-op without a limit); returns how
  // many it removed. Recency is the files' modification times, except that the keys of `used` (this bake's, in the
  // order it read and wrote them) count as the most recent whatever their times (file times are coarser than a bake).
  size_t evict(const std::vector<std::string>& used = {}) const;

 private:
  std::string dir_;
  uint64_t maxBytes_;
};

// An entry's bytes and back (the file format above); decode is false with *why for anything but a sound entry of key.
std::string encodeCacheEntry(const std::string& key, const CacheEntry& entry);
bool decodeCacheEntry(const std::string& key, const std::string& bytes, CacheEntry* out, std::string* why);

// Bakes scene through the cache: reads every instance's entry, bakes the instances without one (all of them with
// bounces, if any is missing), fills in the others and stores what it baked. Notes (unsound entries, entries it
// could not write) go to *notes. Returns false with *error as bake() does.
bool bakeWithCache(const Scene& scene, const BakeSettings& settings, const BakeCache& cache, BakeResult* result, std::string* error,
                   std::vector<std::string>* notes, BakeProgress* progress = nullptr);

}  // namespace prt

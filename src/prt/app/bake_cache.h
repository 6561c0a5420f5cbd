// bake_cache.h - incremental re-bakes: per-instance results kept in a folder (`prtbake bake --cache DIR`; probes and
// shards below) and reused exactly, so that a bake through the cache is bit for bit the clean bake (its manifest
// differs only in the run's own figures, stats.seconds and stats.cache).
//
// What an instance's result depends on (bake.h, lightmap.h): its primitive (positions, normals, triangles; with
// lightmaps the UV set, and a normal map's tangents, UVs and texture), its node, world matrix and index in the
// scene (its rays' angles are hashed from the index), the bake's identity settings (seed included), the program's
// version, and what its queries meet: the other instances' geometry, and through MASK cut-outs their materials'
// alpha. Its entry's key is a 128-bit digest of the first five (with bounces, of every instance and material too:
// the passes gather from all of them, and any edit re-traces all). What its rays meet is checked against the edit:
//   * each bake stores a scene record (the digests of its instances as occluders: world triangles and, for MASK,
//     the material) and a geometry record for each occluder (its world-space triangles), and every entry names the
//     scene record it holds for;
//   * an entry of an earlier scene is compared with this one: the edit is the occluders in one and not the other
//     (before and after). With --max-distance D an entry none of whose bounds come within D (plus its origin offset
//     and a rounding margin) of the edit's is kept as it is;
//   * else the ray test: the instance's bake is run again with a witness for a tracer (trace.h, Tracer::witness,
//     and bake.h, BakeTracing): it answers as if nothing were there, so that it issues every ray the real bake
//     would (and more), and watches whether one *meets the edit*: hits the edit's triangles (old or new) before
//     any surface the edit left in place. The filled fit's probes along the edges of buried vertices depend on
//     their answers: they are answered by the scene's own tracer and watched the same way, and the burial they
//     start from is the entry's own (stored with it). If no query meets the edit, every query of the instance's
//     bake is answered the same before and after it, so the entry is the clean bake's, bit for bit, and it is
//     kept (rewritten for this scene); else the instance is re-traced. (Bit for bit as far as the tracer's answers
//     are a function of the geometry: the clean bake's tracer is another acceleration structure over it.) Two
//     shortcuts that change no decision: a witness's bake stops at the first query that meets the edit, and a
//     vertex whose hemisphere cannot reach the edit's bounds traces no rays in it (Tracer::settled, mayMeet).
// So a move re-traces the moved instance and those whose rays reach it, at its old or new place, past everything
// else: a prop behind a wall or other props is kept. What the test cannot tell: a ray that meets the moved prop at
// both places (occluded before and after) counts as meeting it. Deleting or inserting an instance renumbers those
// after it, whose entries then miss.
//
// Files: DIR/<key>.prtc, entries under 32 hex digits (probes' under probe-<digest>), records under scene-<digest>
// and geometry-<digest> (a record that is not sound is removed, and written again when a bake needs it), written
// to a temporary file in DIR and renamed over (atomic on POSIX: a concurrent bake sees a whole file or none; two
// bakes writing the same key write the same bytes, or entries equally valid for the scenes they name). Each starts
// with a magic line, its format version and its key, and carries a 64-bit FNV-1a checksum of its payload: a
// truncated, corrupt or foreign file (another key's) is reported, ignored and rewritten, never trusted; one of
// another format version is a miss. The digests and the checksum are not cryptographic: the cache trusts who may
// write to DIR. Reading a file touches its modification time; with a size limit, the least recently used files are
// removed after a bake until the folder's files fit.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "prt/bake/bake.h"
#include "prt/bake/probes.h"
#include "prt/scene/scene.h"

namespace prt {

// An instance's part of a bake.
struct CacheEntry {
  std::vector<float> coefficients;  // its vertices' values, [vertex][channel][coefficient]
  int channels = 1, coefficientCount = 0;
  size_t unbakeable = 0, filled = 0;
  bool hasLightmap = false;
  Lightmap lightmap;            // with lightmaps (its `instance` is set on use)
  double seconds = 0.0;         // its share of the bake's time when it was made (rays over all rays)
  std::string scene;            // the scene it holds for (its record's digest, 32 hex digits)
  std::vector<uint8_t> burial;  // the filled fit's burial of its vertices (BakeResult::burial), for the ray test
  std::vector<uint8_t> flags;   // its vertices' BakeResult::vertexFlags (a shard's counts of a split instance)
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
  // A record's payload (the same framing as an entry's), false if missing or unsound (then with *warning, and the
  // file removed, so that a bake needing it writes it again); a record written; whether a file of that key is there.
  bool readRecord(const std::string& key, std::string* payload, std::string* warning) const;
  bool writeRecord(const std::string& key, const std::string& payload, std::string* error) const;
  bool has(const std::string& key) const;
  // Removes the least recently used entries until those left fit in maxBytes (no-op without a limit); returns how
  // many it removed. Recency is the files' modification times, except that the keys of `used` (this bake's, in the
  // order it read and wrote them) count as the most recent whatever their times (file times are coarser than a bake).
  size_t evict(const std::vector<std::string>& used = {}) const;
  // Removes the temporary files of writes older than an hour (left by a bake that was killed while writing; a
  // running bake's are seconds old); returns how many.
  size_t removeStaleTemporaries() const;

 private:
  bool load(const std::string& key, std::string* bytes) const;  // a file's bytes, its time touched
  bool writeFile(const std::string& key, const std::string& bytes, std::string* error) const;
  std::string dir_;
  uint64_t maxBytes_;
};

// An entry's bytes and back (the file format above); decode is false with *why for anything but a sound entry of key.
std::string encodeCacheEntry(const std::string& key, const CacheEntry& entry);
bool decodeCacheEntry(const std::string& key, const std::string& bytes, CacheEntry* out, std::string* why);

// Bakes scene through the cache: reads every instance's entry, keeps those that hold for this scene (the same scene,
// or the reach rule or the ray test above), bakes the others (all of them with bounces, if any is missing), fills
// in the kept ones, stores what it baked, rewrites the kept entries of earlier scenes for this one, and writes the
// scene's records. Notes (unsound files, files it could not write) go to *notes. Returns false with *error as bake()
// does. A shard (settings.shards > 1; not with bounces or the least-squares fit) bakes the instances it needs whole
// (those with a vertex in its range, or its lightmaps') through the cache, as above, and cuts its part: the shard's
// own bake bit for bit (its counts from the entries' per-vertex flags), so shards share entries with each other and
// with whole bakes.
bool bakeWithCache(const Scene& scene, const BakeSettings& settings, const BakeCache& cache, BakeResult* result, std::string* error,
                   std::vector<std::string>* notes, BakeProgress* progress = nullptr);

// Bakes probes through the cache (`prtbake probes --cache DIR`; not sharded): an entry per probe (its own matrix
// before invalid probes are filled, its validity) under a key of the probe settings, the probe's index and point
// and the version (with bounces every instance and material too: any edit re-traces all); an entry of an earlier
// scene is kept when none of the probe's rays meets the edit (the ray test above; a probe's rays do not depend on
// answers, so the witness answers nothing). Invalid probes are filled from all of them, as bakeProbes does. Kept
// entries are not rewritten for this scene (thousands of small files: rewriting cost more than tracing them): they
// keep naming their own scene, which later bakes compare with, its records kept in use. Notes and errors as
// bakeWithCache's.
bool bakeProbesWithCache(const Scene& scene, const ProbeSettings& settings, const std::vector<std::array<double, 3>>& points,
                         const ProbeGrid* grid, const BakeCache& cache, ProbeResult* result, std::string* error,
                         std::vector<std::string>* notes);

}  // namespace prt

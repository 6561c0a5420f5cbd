// compare.h - regression checks between two bakes (`prtbake compare`) and a bake's summary (`prtbake info`).
//
// Two bakes are comparable when they describe the same instances (node, mesh, primitive, vertex ranges) in
// the same conventions (basis, bands, channels, quantity, projection, frame). Settings that only change the
// estimate (samples, seed, originOffset, generator, input name) may differ and are listed as notes. The
// differences are taken per coefficient value: max-abs = max |a - b|, RMS = sqrt(mean (a - b)^2) over all
// values of an instance (or of the whole bake). A comparison passes when the overall max-abs <= maxAbs and
// the overall RMS <= rms.
// Lightmaps (lightmap.h) are compared texel by texel the same way, over the texels that are not empty in
// either bake, against the same tolerances; both bakes must have lightmaps of the same size, UV set and padding
// (or neither). Texels empty in one bake only (a gutter's edge moves with which points were buried) are
// counted and listed, not compared.
#pragma once

#include <string>
#include <vector>

#include "prt/files/output.h"

namespace prt {

struct CompareSettings {
  double maxAbs = 1e-5;   // tolerance on the largest |a - b| of any coefficient (see the README on choosing it)
  double rms = 1e-6;      // tolerance on the RMS difference over all coefficients
  int worstVertices = 5;  // how many of the most different vertices to list
};

struct VertexDifference {
  size_t vertex = 0;       // index in the buffer
  size_t instance = 0;     // index into instances
  size_t localVertex = 0;  // index in its primitive
  int coefficient = 0;     // the coefficient with the largest difference
  double a = 0, b = 0, absDiff = 0;
};

struct InstanceDifference {
  InstanceRange range;
  double maxAbs = 0, rms = 0;
};

struct LightmapDifferenceRow {
  size_t instance = 0;
  size_t texels = 0;           // compared: not empty in either
  size_t stateMismatches = 0;  // empty in one bake only
  double maxAbs = 0, rms = 0;
};

struct CompareReport {
  std::string mismatch;            // non-empty: the bakes are not comparable (and nothing else is set)
  std::vector<std::string> notes;  // settings that differ but do not prevent the comparison
  std::vector<InstanceDifference> instances;
  double maxAbs = 0, rms = 0;
  std::vector<VertexDifference> worst;  // largest first
  std::vector<LightmapDifferenceRow> lightmaps;
  double lightmapMaxAbs = 0, lightmapRms = 0;  // over every lightmap's compared texels
  bool withinTolerance = false;
};

CompareReport compareBakes(const StoredBake& a, const StoredBake& b, const CompareSettings& settings);

// Human-readable and JSON reports (the JSON is documented in the README).
std::string compareText(const CompareReport& r, const CompareSettings& s, const std::string& nameA, const std::string& nameB);
std::string compareJson(const CompareReport& r, const CompareSettings& s, const std::string& nameA, const std::string& nameB);

// A human summary of a bake: conventions, settings, stats, per-instance vertex counts and coefficient ranges.
std::string bakeInfo(const StoredBake& bake, const std::string& manifestPath);

}  // namespace prt

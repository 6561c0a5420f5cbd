// settings_json.h - a bake's settings in prtbake's JSON files, from the one list (bake/settings.h), and the
// other small objects every file shares (the basis, the instances, the generator).
//
// Every recorded setting (settings.h, recorded(): part of the identity, applying, not an omitted zero) is a
// field under its key, "a.b" as member b of the object a: {"bands": 3, "projection": "optimal", "fit":
// {"method": "least-squares", "surfaceSamples": 4, "smoothness": 0.01}, "lightmaps": {"width": 128, ...}}.
// The manifest, the baked glTF's asset.extras.prtbake and LIT.json's "bake" object hold them so.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "prt/bake/bake.h"
#include "prt/bake/settings.h"

namespace prt {

// Adds the recorded settings of s (resolved) to the JSON object *o.
void writeSettings(const BakeSettings& s, nlohmann::json* o);

// Reads the settings recorded in the object o into *s: each field present is read for its exact type and
// the list's range; absent ones keep the defaults, except a kRequired setting that applies, which must be
// there. Throws InputError (json_read.h) naming the field. The result is resolved (no Projection::Auto).
void readSettings(const nlohmann::json& o, BakeSettings* s);

// The SH basis of every prtbake file (math/sh.h): {"type": "real-sh", "phase": "condon-shortley", "index":
// "l*(l+1)+m", "normalization": "orthonormal"}, and as one line of text.
nlohmann::json basisJson();
std::string basisText();

// The manifest's "instances" array (README, manifest): node, mesh, primitive, firstVertex, vertexCount each;
// the transfer manifest and shade's LIT.json write it.
nlohmann::json instancesJson(const std::vector<InstanceRange>& instances);

// "prtbake <version>": the generator every file records.
std::string generatorName();

}  // namespace prt

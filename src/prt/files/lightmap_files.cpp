// lightmap_files.cpp - see lightmap_files.h.
#include "prt/files/lightmap_files.h"
#include "prt/scene/paths.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <map>

#include "prt/bake/engine_transfer.h"
#include "prt/bake/lightmap.h"
#include "prt/math/hemisphere.h"
#include "prt/math/sh.h"
#include "prt/files/json_read.h"
#include "prt/scene/input_error.h"
#include "prt/scene/image.h"

namespace prt {

using json = nlohmann::json;

std::string lightmapPathFor(const std::string& manifestPath, size_t instance) {
  return manifestSiblingPath(manifestPath, ".lightmap" + std::to_string(instance) + ".exr");
}

void addLightmapFiles(const std::string& manifestPath, const BakeResult& result, json* lightmaps) {
  json images = json::array();
  for (const Lightmap& lm : result.lightmaps)
    images.push_back({{"instance", lm.instance},
                      {"uri", fileName(lightmapPathFor(manifestPath, lm.instance))},
                      {"coveredTexels", lm.coveredTexels},
                      {"buriedTexels", lm.buriedTexels}});
  (*lightmaps)["channels"] = lightmapChannelNames(result.coefficientCount, result.channels);
  (*lightmaps)["images"] = images;
}

bool encodeLightmaps(const std::string& manifestPath, const BakeResult& result, std::vector<std::string>* paths,
                     std::vector<std::string>* bytes, std::string* error) {
  paths->clear();
  bytes->clear();
  for (const Lightmap& lm : result.lightmaps) {
    const size_t n = size_t(lm.channels) * size_t(lm.coefficientCount), texels = size_t(lm.width) * size_t(lm.height);
    Image img(lm.width, lm.height, int(n) + 4);
    img.channelNames = lightmapChannelNames(lm.coefficientCount, lm.channels);
    for (size_t t = 0; t < texels; ++t) {
      float* p = &img.pixels[t * size_t(img.channels)];
      for (size_t i = 0; i < n; ++i) p[i] = lm.coefficients[t * n + i];
      for (int k = 0; k < 3; ++k) p[n + size_t(k)] = lm.normals[3 * t + size_t(k)];
      p[n + 3] = float(lm.state[t]);
    }
    paths->push_back(lightmapPathFor(manifestPath, lm.instance));
    bytes->emplace_back();
    if (!encodeExr(paths->back(), img, &bytes->back(), error)) return false;
  }
  return true;
}

int lightmapTextureCount(int coefficients, int channels) { return (coefficients * channels + 3) / 4; }

std::string engineLightmapPathFor(const std::string& gltfPath, size_t instance, int texture) {
  std::filesystem::path p(gltfPath);
  p.replace_extension();
  return p.string() + ".lightmap" + std::to_string(instance) + ".sh" + std::to_string(texture) + ".exr";
}

namespace {
// A lightmap's texels turned into engine coefficients (b = A_n c about each texel's normal).
Lightmap engineLightmap(const Lightmap& lm, int bands) {
  Lightmap e = lm;
  const DenseMatrix gram = hemisphereGram(bands);
  const size_t nc = size_t(lm.coefficientCount), stride = size_t(lm.channels) * nc;
  for (size_t t = 0; t < lm.state.size(); ++t) {
    double n[3] = {lm.normals[3 * t], lm.normals[3 * t + 1], lm.normals[3 * t + 2]};
    if (lm.state[t] == uint8_t(TexelState::Empty) || !normalizeInPlace(n)) continue;
    for (int ch = 0; ch < lm.channels; ++ch) {
      double c[kMaxCoefficients], b[kMaxCoefficients];
      for (size_t i = 0; i < nc; ++i) c[i] = lm.coefficients[t * stride + size_t(ch) * nc + i];
      engineFromStoredAt(gram, bands, bands, n, c, b);
      for (size_t i = 0; i < nc; ++i) e.coefficients[t * stride + size_t(ch) * nc + i] = float(b[i]);
    }
  }
  return e;
}

}  // namespace

std::string relativeTo(const std::string& path, const std::string& besides) {
  const std::filesystem::path from = std::filesystem::absolute(besides).lexically_normal().parent_path();
  return std::filesystem::absolute(path).lexically_normal().lexically_relative(from).generic_string();
}

std::string irradianceLightmapPathFor(const std::string& gltfPath, size_t instance) {
  std::filesystem::path p(gltfPath);
  p.replace_extension();
  return p.string() + ".lightmap" + std::to_string(instance) + ".irradiance.exr";
}

bool gltfLightmaps(const std::string& gltfPath, const BakeSettings& settings, const BakeResult& result, GltfLightmaps* out,
                   std::string* error) {
  *out = GltfLightmaps();
  for (const Lightmap& stored : result.lightmaps) {
    const Lightmap lm = settings.projection == Projection::Optimal ? engineLightmap(stored, result.bands) : stored;
    const size_t nc = size_t(lm.coefficientCount), channels = size_t(lm.channels), texels = size_t(lm.width) * size_t(lm.height);
    const int textures = lightmapTextureCount(lm.coefficientCount, lm.channels);
    out->uris.emplace_back();
    for (int k = 0; k < textures; ++k) {
      Image img(lm.width, lm.height, 4);  // zeros
      for (size_t t = 0; t < texels; ++t)
        for (size_t q = 0; q < 4; ++q) {
          const size_t f = 4 * size_t(k) + q, i = f / channels, c = f % channels;
          if (i < nc) img.pixels[4 * t + q] = lm.coefficients[t * channels * nc + c * nc + i];  // stored [channel][coefficient]
        }
      out->paths.push_back(engineLightmapPathFor(gltfPath, lm.instance, k));
      out->uris.back().push_back(relativeTo(out->paths.back(), gltfPath));
      out->bytes.emplace_back();
      if (!encodeExr(out->paths.back(), img, &out->bytes.back(), error, true)) return false;
    }
  }
  return true;
}

namespace {
// One lightmap file into *lm (its size and channel names as the manifest says); throws InputError.
void readLightmapImage(const std::string& path, const std::vector<std::string>& names, int coefficients, int channels, Lightmap* lm) {
  Image img;
  std::string err;
  if (!readImage(path, &img, &err, int(names.size()), lm->width, lm->height)) throwInputError("lightmap " + err);
  if (img.width != lm->width || img.height != lm->height)
    throwInputError("the lightmap " + path + " is " + std::to_string(img.width) + "x" + std::to_string(img.height) + ", not " +
                    std::to_string(lm->width) + "x" + std::to_string(lm->height));
  std::map<std::string, int> at;
  for (int c = 0; c < img.channels; ++c) at[img.channelNames[size_t(c)]] = c;
  std::vector<int> column;
  for (const std::string& name : names) {
    const auto it = at.find(name);
    if (it == at.end()) throwInputError("the lightmap " + path + " has no channel " + name);
    column.push_back(it->second);
  }
  const size_t n = size_t(channels) * size_t(coefficients), texels = size_t(lm->width) * size_t(lm->height);
  lm->coefficients.resize(texels * n);
  lm->normals.resize(texels * 3);
  lm->state.resize(texels);
  for (size_t t = 0; t < texels; ++t) {
    const float* p = &img.pixels[t * size_t(img.channels)];
    for (size_t i = 0; i < n; ++i) lm->coefficients[t * n + i] = p[column[i]];
    for (int k = 0; k < 3; ++k) lm->normals[3 * t + size_t(k)] = p[column[n + size_t(k)]];
    const float s = p[column[n + 3]];
    const std::string where = " at texel (" + std::to_string(t % size_t(lm->width)) + ", " + std::to_string(t / size_t(lm->width)) + ")";
    if (s != 0.0f && s != 1.0f && s != 2.0f)
      throwInputError("the lightmap " + path + " has a state of " + std::to_string(s) + where + "; states are 0, 1 or 2");
    lm->state[t] = uint8_t(s);
    const float* nm = &lm->normals[3 * t];
    const double len = std::sqrt(double(nm[0]) * nm[0] + double(nm[1]) * nm[1] + double(nm[2]) * nm[2]);
    if (s != 0.0f && std::abs(len - 1.0) > 1e-3) throwInputError("the lightmap " + path + " has a texel without a unit normal" + where);
  }
}
}  // namespace

void readLightmaps(const json& j, const std::string& manifestPath, StoredBake* out) {
  using namespace jsonread;
  if (!j.contains("lightmaps")) return;
  const json& l = field(j, "", "lightmaps");
  const LightmapSettings& s = out->settings.lightmap;  // (read with the settings: settings_json.h)
  BakeResult& r = out->result;
  if (s.width < 1 || s.height < 1) throwInputError("lightmaps.width and lightmaps.height must be at least 1");
  if (uint64_t(s.width) * uint64_t(s.height) * uint64_t(r.coefficientCount * r.channels + 4) > (uint64_t(1) << 31))
    throwInputError("lightmaps of " + std::to_string(s.width) + "x" + std::to_string(s.height) + " exceed 2^31 values each");
  const std::vector<std::string> names = strings(l, "lightmaps", "channels");
  if (names != lightmapChannelNames(r.coefficientCount, r.channels))
    throwInputError("lightmaps.channels are not those of " + std::to_string(r.coefficientCount) + " coefficients x " +
                    std::to_string(r.channels) + " channel(s)");
  const json& images = field(l, "lightmaps", "images");
  if (!images.is_array()) throwInputError("lightmaps.images is not an array");
  // A shard holds the lightmaps of its range of instances (lightmap.h), the whole bake all of them.
  const VertexRange mine =
      out->sharded ? shardRange(r.instances.size(), out->shard.index, out->shard.count) : VertexRange{0, r.instances.size()};
  if (images.size() != mine.count)
    throwInputError("lightmaps.images has " + std::to_string(images.size()) + " entries, not " + std::to_string(mine.count));
  const std::string dir = std::filesystem::path(manifestPath).parent_path().string();
  for (size_t k = 0; k < images.size(); ++k) {
    const std::string where = "lightmaps.images[" + std::to_string(k) + "]";
    Lightmap lm;
    lm.instance = size_t(integer(images[k], where, "instance", 0, int64_t(r.instances.size()) - 1));
    if (lm.instance != mine.first + k) throwInputError(where + ".instance is not " + std::to_string(mine.first + k));
    lm.width = s.width;
    lm.height = s.height;
    lm.uvSet = s.uvSet;
    lm.channels = r.channels;
    lm.coefficientCount = r.coefficientCount;
    lm.coveredTexels = size_t(unsignedInteger(images[k], where, "coveredTexels", uint64_t(s.width) * uint64_t(s.height)));
    lm.buriedTexels = size_t(unsignedInteger(images[k], where, "buriedTexels", lm.coveredTexels));
    const std::string uri = text(images[k], where, "uri");
    if (uri.empty() || uri.find('/') != std::string::npos || uri.find('\0') != std::string::npos)
      throwInputError(where + ".uri must be a file name beside the manifest");
    readLightmapImage((dir.empty() ? std::string() : dir + "/") + uri, names, r.coefficientCount, r.channels, &lm);
    out->lightmapUris.push_back(uri);
    r.lightmaps.push_back(std::move(lm));
  }
}

}  // namespace prt

// albedo.cpp - see albedo.h.
#include "prt/bake/albedo.h"

#include <algorithm>
#include <set>

namespace prt {

const char* toString(AlbedoSource a) {
  switch (a) {
    case AlbedoSource::BaseColor:
      return "base-color";
    case AlbedoSource::Constant:
      return "constant";
    case AlbedoSource::Material:
    default:
      return "material";
  }
}

SurfacePoint surfacePoint(const Primitive& prim, unsigned triangle, float u, float v) {
  SurfacePoint sp;
  const uint32_t* t = &prim.triangles[size_t(triangle) * 3];
  const float w0 = 1.0f - u - v;
  for (int set = 0; set < 2; ++set) {
    const std::vector<Vec2f>& tc = prim.texcoords[set];
    if (tc.empty()) continue;
    sp.uv[set] = w0 * tc[t[0]] + u * tc[t[1]] + v * tc[t[2]];
  }
  if (!prim.colors.empty()) sp.color = w0 * prim.colors[t[0]] + u * prim.colors[t[1]] + v * prim.colors[t[2]];
  return sp;
}

SurfacePoint vertexPoint(const Primitive& prim, uint32_t vertex) {
  SurfacePoint sp;
  for (int set = 0; set < 2; ++set)
    if (vertex < prim.texcoords[set].size()) sp.uv[set] = prim.texcoords[set][vertex];
  if (vertex < prim.colors.size()) sp.color = prim.colors[vertex];
  return sp;
}

namespace {
// A texture's RGBA at a point: out unchanged (its default) when the texture is not used or not decoded.
void lookup(const Scene& scene, const TextureRef& ref, const SurfacePoint& sp, float out[4]) {
  if (!ref.used()) return;
  float u, v;
  ref.apply(sp.uv[ref.texCoord][0], sp.uv[ref.texCoord][1], &u, &v);
  const TextureImage& img = scene.images[size_t(ref.image)];
  sampleTexture(img, ref.wrapS, ref.wrapT, u, v, out);
}
}  // namespace

void baseColorAt(const Scene& scene, const Primitive& prim, const SurfacePoint& sp, float rgba[4]) {
  float tex[4] = {1, 1, 1, 1};
  const Material* m = prim.material >= 0 ? &scene.materials[size_t(prim.material)] : nullptr;
  if (m) lookup(scene, m->baseColorTexture, sp, tex);
  for (int c = 0; c < 4; ++c) rgba[c] = (m ? m->baseColorFactor[size_t(c)] : 1.0f) * tex[c] * sp.color[c];
}

bool isMasked(const Scene& scene, const Primitive& prim) {
  return prim.material >= 0 && scene.materials[size_t(prim.material)].alphaMode == AlphaMode::Mask;
}

bool cutOut(const Scene& scene, const Primitive& prim, unsigned triangle, float u, float v) {
  if (!isMasked(scene, prim)) return false;
  float rgba[4];
  baseColorAt(scene, prim, surfacePoint(prim, triangle, u, v), rgba);
  return rgba[3] < scene.materials[size_t(prim.material)].alphaCutoff;
}

void albedoAt(const Scene& scene, const AlbedoSettings& a, const Primitive& prim, const SurfacePoint& sp, float rgb[3]) {
  if (a.source == AlbedoSource::Constant) {
    rgb[0] = rgb[1] = rgb[2] = float(a.constant);
    return;
  }
  float base[4];
  baseColorAt(scene, prim, sp, base);
  float diffuse = 1.0f;
  if (a.source == AlbedoSource::Material) {
    const Material* m = prim.material >= 0 ? &scene.materials[size_t(prim.material)] : nullptr;
    float mr[4] = {1, 1, 1, 1};
    if (m) lookup(scene, m->metallicRoughnessTexture, sp, mr);
    diffuse = 1.0f - (m ? m->metallicFactor : 1.0f) * mr[2];
  }
  for (int c = 0; c < 3; ++c) rgb[c] = base[c] * diffuse;
}

bool albedoIsGrey(const Scene& scene, const AlbedoSettings& a) {
  if (a.source == AlbedoSource::Constant) return true;
  std::set<int> prims;
  for (const Instance& inst : scene.instances) prims.insert(inst.primitive);
  std::set<int> images;
  for (int pi : prims) {
    const Primitive& prim = scene.primitives[size_t(pi)];
    for (const Vec4f& c : prim.colors)
      if (c[0] != c[1] || c[1] != c[2]) return false;
    if (prim.material < 0) continue;
    const Material& m = scene.materials[size_t(prim.material)];
    if (m.baseColorFactor[0] != m.baseColorFactor[1] || m.baseColorFactor[1] != m.baseColorFactor[2]) return false;
    if (m.baseColorTexture.used()) images.insert(m.baseColorTexture.image);
  }
  for (int i : images) {
    const std::vector<float>& px = scene.images[size_t(i)].rgba;
    for (size_t p = 0; p + 3 < px.size(); p += 4)
      if (px[p] != px[p + 1] || px[p + 1] != px[p + 2]) return false;
  }
  return true;
}

std::vector<std::string> albedoWarnings(const Scene& scene, const AlbedoSettings& a) {
  std::vector<std::string> out;
  if (a.source != AlbedoSource::Material) return out;
  std::set<int> metallic;
  size_t noMaterial = 0;
  std::set<int> prims;
  for (const Instance& inst : scene.instances) prims.insert(inst.primitive);
  for (int pi : prims) {
    const Primitive& prim = scene.primitives[size_t(pi)];
    if (prim.triangles.empty()) continue;
    if (prim.material < 0) {
      ++noMaterial;
      continue;
    }
    const Material& m = scene.materials[size_t(prim.material)];
    if (m.metallicFactor >= 1.0f && m.metallicRoughnessTextureIndex < 0) metallic.insert(prim.material);
  }
  const std::string hint = " (--albedo-source base-color ignores metallic, constant gives a grey)";
  if (!metallic.empty()) {
    std::string names;
    for (int i : metallic) names += (names.empty() ? "" : ", ") + scene.materials[size_t(i)].name;
    out.push_back("material(s) " + names +
                  " reflect no diffuse light in the bounces: metallicFactor 1 (glTF's default when the file does not set it)" + hint);
  }
  if (noMaterial)
    out.push_back(std::to_string(noMaterial) +
                  " primitive(s) without a material reflect no diffuse light in the bounces (glTF's default material is fully metallic)" +
                  hint);
  return out;
}

}  // namespace prt

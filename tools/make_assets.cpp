// prtbake-make-assets: writes the bundled sample scenes into a folder (default: assets/).
//
//   build/prtbake-make-assets [FOLDER]
//   build/prtbake-make-assets --level OUT.glb [--moved]   (the re-bake benchmark's level: procedural.h, benchLevel)
//
// The scenes are generated from procedural.h, so they are the project's own and reproducible; the files
// in assets/ are committed so the demo and the tests need no generation step. Regenerate them after
// changing this tool and commit the result.
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

#include "prt/testing/gltf_writer.h"
#include "prt/testing/procedural.h"

namespace {

using prt::kPi;

std::array<double, 4> quatAxisAngle(double x, double y, double z, double degrees) {
  const double h = degrees * kPi / 360.0, s = std::sin(h);
  return {x * s, y * s, z * s, std::cos(h)};
}

// A unit sphere resting on a ground plane: contact shadow, soft ground occlusion.
prt::GltfDocument sphereOnPlane() {
  prt::GltfDocument d;
  d.meshes.push_back({prt::grid({-4, 0, 4}, {8, 0, 0}, {0, 0, -8}, 40, 40)});
  d.meshes.push_back({prt::uvSphere({0, 1, 0}, 1.0, 32, 64)});
  d.nodes.push_back({"ground", 0, {}, {}, {}, {}, {}});
  d.nodes.push_back({"sphere", 1, {}, {}, {}, {}, {}});
  d.scenes.push_back({0, 1});
  return d;
}

// A room with one open side and a rotated crate inside: strong occlusion gradients in corners.
prt::GltfDocument boxRoom() {
  prt::GltfDocument d;
  d.meshes.push_back({prt::box({-2, 0, -2}, {2, 2.5, 2}, 12, /*inward=*/true, /*openFace=+z*/ 4)});
  d.meshes.push_back({prt::box({-0.5, 0, -0.5}, {0.5, 1, 0.5}, 4, /*inward=*/false)});
  d.nodes.push_back({"room", 0, {}, {}, {}, {}, {}});
  prt::GltfNodeData crate{"crate", 1, {}, {}, std::array<double, 3>{0.4, 0, -0.3}, {}, quatAxisAngle(0, 1, 0, 30)};
  d.nodes.push_back(crate);
  d.scenes.push_back({0, 1});
  return d;
}

// A (2, 3) torus knot: self-occlusion on a curved surface.
prt::GltfDocument torusKnot() {
  prt::GltfDocument d;
  d.meshes.push_back({prt::torusKnot(2, 3, 1.0, 0.45, 0.22, 256, 24)});
  d.nodes.push_back({"knot", 0, {}, {}, {}, {}, {}});
  d.scenes.push_back({0});
  return d;
}

// One mesh under two nodes of a TRS hierarchy on a ground plane, as .gltf with an embedded buffer:
// instancing, node transforms (one with a non-uniform scale) and the JSON container.
prt::GltfDocument instanced() {
  prt::GltfDocument d;
  d.meshes.push_back({prt::grid({-3, 0, 3}, {6, 0, 0}, {0, 0, -6}, 24, 24)});
  prt::GltfPrimitiveData arch = prt::box({-0.9, 0, -0.25}, {-0.6, 1.2, 0.25}, 3, false);
  prt::appendPrimitive(arch, prt::box({0.6, 0, -0.25}, {0.9, 1.2, 0.25}, 3, false));
  prt::appendPrimitive(arch, prt::box({-0.9, 1.2, -0.25}, {0.9, 1.5, 0.25}, 3, false));
  d.meshes.push_back({arch});
  d.nodes.push_back({"ground", 0, {}, {}, {}, {}, {}});
  d.nodes.push_back({"arches", -1, {2, 3}, {}, std::array<double, 3>{0, 0, -0.5}, {}, {}});
  d.nodes.push_back({"arch-a", 1, {}, {}, std::array<double, 3>{-1.2, 0, 0}, {}, {}});
  d.nodes.push_back(
      {"arch-b", 1, {}, {}, std::array<double, 3>{1.3, 0, 0.8}, std::array<double, 3>{1.0, 1.3, 1.0}, quatAxisAngle(0, 1, 0, 90)});
  d.scenes.push_back({0, 1});
  return d;
}

// Adds a diffuse material (metallicFactor 0) of base colour (r, g, b) to d; returns its index.
int addDiffuse(prt::GltfDocument& d, const char* name, double r, double g, double b) {
  prt::GltfMaterialData m;
  m.name = name;
  m.baseColorFactor = {r, g, b, 1.0};
  m.metallicFactor = 0.0;
  d.materials.push_back(m);
  return int(d.materials.size() - 1);
}

// A Cornell-box-like room open at +z: a red wall (-x), a green wall (+x), white floor, ceiling and back wall,
// and two white blocks, all diffuse (metallicFactor 0): colour bleeding with --bounces.
prt::GltfDocument cornellBox() {
  prt::GltfDocument d;
  const int white = addDiffuse(d, "white", 0.73, 0.73, 0.73), red = addDiffuse(d, "red", 0.65, 0.05, 0.05),
            green = addDiffuse(d, "green", 0.12, 0.45, 0.15);
  auto wall = [&](const char* name, prt::GltfPrimitiveData g, int mat) {
    g.material = mat;
    d.meshes.push_back({g});
    d.nodes.push_back({name, int(d.meshes.size() - 1), {}, {}, {}, {}, {}});
  };
  const int n = 24;
  wall("floor", prt::grid({-1, 0, 1}, {2, 0, 0}, {0, 0, -2}, n, n), white);
  wall("ceiling", prt::grid({-1, 2, -1}, {2, 0, 0}, {0, 0, 2}, n, n), white);
  wall("back", prt::grid({-1, 0, -1}, {2, 0, 0}, {0, 2, 0}, n, n), white);
  wall("left", prt::grid({-1, 0, 1}, {0, 0, -2}, {0, 2, 0}, n, n), red);
  wall("right", prt::grid({1, 0, -1}, {0, 0, 2}, {0, 2, 0}, n, n), green);
  prt::GltfPrimitiveData tall = prt::box({-0.3, 0, -0.3}, {0.3, 1.2, 0.3}, 6, false),
                         low = prt::box({-0.3, 0, -0.3}, {0.3, 0.6, 0.3}, 4, false);
  tall.material = low.material = white;
  d.meshes.push_back({tall});
  d.meshes.push_back({low});
  const int m = int(d.meshes.size());
  d.nodes.push_back({"tall block", m - 2, {}, {}, std::array<double, 3>{-0.35, 0, -0.3}, {}, quatAxisAngle(0, 1, 0, 20)});
  d.nodes.push_back({"short block", m - 1, {}, {}, std::array<double, 3>{0.4, 0, 0.3}, {}, quatAxisAngle(0, 1, 0, -18)});
  std::vector<int> roots;
  for (size_t i = 0; i < d.nodes.size(); ++i) roots.push_back(int(i));
  d.scenes.push_back(roots);
  return d;
}

// Low-polygon geometry with lightmap UVs (TEXCOORD_1, one chart per planar face, 2-texel margins at 128 x 128):
// a floor and a back wall of 2 x 2 quads and three blocks of one quad a face. Per-vertex transfer cannot show
// the contact shadows on so few vertices; a lightmap can (README, Lightmaps). Coloured diffuse materials.
prt::GltfDocument lightmapCourtyard() {
  prt::GltfDocument d;
  // Diffuse colours for the bounces (an RGB bake with --bounces): sandstone floor, terracotta wall, white blocks,
  // a blue lintel.
  const int sand = addDiffuse(d, "sandstone", 0.70, 0.62, 0.48), terracotta = addDiffuse(d, "terracotta", 0.72, 0.32, 0.20),
            white = addDiffuse(d, "white", 0.75, 0.75, 0.75), blue = addDiffuse(d, "blue", 0.20, 0.34, 0.70);
  const int materials[] = {sand, terracotta, white, white, blue};
  auto add = [&](const char* name, prt::GltfPrimitiveData g, int charts, int n, std::optional<std::array<double, 3>> at = {},
                 std::optional<std::array<double, 4>> turn = {}) {
    g.material = materials[d.meshes.size()];
    prt::gridChartUvs(g, charts, n, n, 128, 2.0);
    g.texcoords = g.texcoords1;  // glTF wants TEXCOORD_0 where there is a TEXCOORD_1
    d.meshes.push_back({g});
    d.nodes.push_back({name, int(d.meshes.size() - 1), {}, {}, at, {}, turn});
  };
  add("floor", prt::grid({-3, 0, 3}, {6, 0, 0}, {0, 0, -6}, 2, 2), 1, 2);
  add("back wall", prt::grid({-3, 0, -3}, {6, 0, 0}, {0, 2.5, 0}, 2, 2), 1, 2);
  add("tall block", prt::box({-0.4, 0, -0.4}, {0.4, 1.8, 0.4}, 1, false), 6, 1, std::array<double, 3>{-1.2, 0, -1.6},
      quatAxisAngle(0, 1, 0, 25));
  add("low block", prt::box({-0.6, 0, -0.6}, {0.6, 0.7, 0.6}, 1, false), 6, 1, std::array<double, 3>{0.9, 0, 0.2},
      quatAxisAngle(0, 1, 0, -15));
  add("lintel", prt::box({-1.0, 1.1, -0.2}, {1.0, 1.4, 0.2}, 1, false), 6, 1, std::array<double, 3>{0.3, 0, -2.0}, {});
  std::vector<int> roots;
  for (size_t i = 0; i < d.nodes.size(); ++i) roots.push_back(int(i));
  d.scenes.push_back(roots);
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 2 && std::string(argv[1]) == "--level") {
    std::string error;
    if (!prt::writeGltfFile(prt::benchLevel(argc > 3 && std::string(argv[3]) == "--moved"), argv[2], &error)) {
      std::fprintf(stderr, "prtbake-make-assets: %s\n", error.c_str());
      return 1;
    }
    return 0;
  }
  const std::string dir = argc > 1 ? argv[1] : "assets";
  const struct {
    const char* name;
    prt::GltfDocument doc;
  } scenes[] = {{"sphere_on_plane.glb", sphereOnPlane()}, {"box_room.glb", boxRoom()},
                {"torus_knot.glb", torusKnot()},          {"instanced.gltf", instanced()},
                {"cornell_box.glb", cornellBox()},        {"lightmap_courtyard.glb", lightmapCourtyard()}};
  for (const auto& s : scenes) {
    std::string error;
    const std::string path = dir + "/" + s.name;
    if (!prt::writeGltfFile(s.doc, path, &error)) {
      std::fprintf(stderr, "prtbake-make-assets: %s\n", error.c_str());
      return 1;
    }
    std::printf("wrote %s\n", path.c_str());
  }
  return 0;
}

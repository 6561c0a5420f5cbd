// ply_loader.cpp - see ply_loader.h.
#include "prt/ply_loader.h"

#include <cmath>
#include <fstream>
#include <sstream>

namespace prt {

bool loadPly(const std::string& path, Scene* scene, std::string* error) {
  *scene = Scene();
  std::ifstream f(path);
  if (!f) {
    *error = path + ": cannot open the file";
    return false;
  }
  auto fail = [&](const std::string& what) {
    *error = path + ": " + what;
    *scene = Scene();
    return false;
  };
  std::string line;
  if (!std::getline(f, line) || line.rfind("ply", 0) != 0) return fail("not a PLY file");
  size_t vertices = 0, faces = 0;
  int xyz[3] = {-1, -1, -1}, vertexProps = 0;
  std::string element;
  bool ascii = false;
  while (std::getline(f, line)) {
    std::istringstream ss(line);
    std::string word;
    ss >> word;
    if (word == "format") {
      std::string fmt;
      ss >> fmt;
      ascii = fmt == "ascii";
    } else if (word == "element") {
      size_t n = 0;
      ss >> element >> n;
      if (element == "vertex") vertices = n;
      if (element == "face") faces = n;
    } else if (word == "property" && element == "vertex") {
      std::string type, name;
      ss >> type >> name;
      if (name == "x") xyz[0] = vertexProps;
      if (name == "y") xyz[1] = vertexProps;
      if (name == "z") xyz[2] = vertexProps;
      ++vertexProps;
    } else if (word == "end_header") {
      break;
    }
  }
  if (!ascii) return fail("only ASCII PLY is supported");
  if (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0) return fail("vertices have no x, y, z");
  if (vertices == 0 || vertices > (size_t(1) << 28) || faces > (size_t(1) << 28)) return fail("bad element counts");
  Primitive prim;
  prim.mesh = 0;
  prim.primitive = 0;
  prim.positions.resize(vertices);
  std::vector<double> props(vertexProps);
  for (size_t v = 0; v < vertices; ++v) {
    for (int p = 0; p < vertexProps; ++p)
      if (!(f >> props[p])) return fail("vertex " + std::to_string(v) + " is incomplete");
    for (int c = 0; c < 3; ++c) {
      if (!std::isfinite(props[xyz[c]])) return fail("vertex " + std::to_string(v) + " is not finite");
      prim.positions[v][c] = float(props[xyz[c]]);
    }
  }
  for (size_t t = 0; t < faces; ++t) {
    size_t n = 0;
    if (!(f >> n) || n < 3 || n > 64) return fail("face " + std::to_string(t) + " is malformed");
    uint32_t idx[64];
    for (size_t k = 0; k < n; ++k) {
      long long i = -1;
      if (!(f >> i) || i < 0 || size_t(i) >= vertices) return fail("face " + std::to_string(t) + " has a bad vertex index");
      idx[k] = uint32_t(i);
    }
    for (size_t k = 1; k + 1 < n; ++k) prim.triangles.insert(prim.triangles.end(), {idx[0], idx[k], idx[k + 1]});
  }
  computeVertexNormals(prim);
  scene->primitives.push_back(std::move(prim));
  scene->instances.push_back({0, 0, Mat4::identity()});
  return true;
}

}  // namespace prt

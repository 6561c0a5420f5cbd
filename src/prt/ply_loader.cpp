// ply_loader.cpp - see ply_loader.h.
#include "prt/ply_loader.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

namespace prt {

bool loadPly(const std::string& path, Scene* scene, std::string* error) {
  *scene = Scene();
  auto fail = [&](const std::string& what) {
    *error = path + ": " + what;
    *scene = Scene();
    return false;
  };
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return fail("not a regular file");
  const uint64_t fileBytes = std::filesystem::file_size(path, ec);
  std::ifstream f(path);
  if (!f || ec) return fail("cannot open the file");
  std::string line;
  if (!std::getline(f, line) || line.rfind("ply", 0) != 0) return fail("not a PLY file");
  // The header: "element vertex N" with scalar properties, then "element face M" with one list property
  // of vertex indices; nothing else.
  uint64_t vertices = 0, faces = 0;
  int xyz[3] = {-1, -1, -1}, vertexProps = 0, faceLists = 0;
  std::string element;
  bool ascii = false, ended = false, sawVertex = false, sawFace = false;
  while (std::getline(f, line)) {
    std::istringstream ss(line);
    std::string word;
    ss >> word;
    if (word == "format") {
      std::string fmt;
      ss >> fmt;
      ascii = fmt == "ascii";
    } else if (word == "element") {
      long long n = -1;
      ss >> element >> n;
      if (n < 0) return fail("element " + element + " has no count");
      if (element == "vertex" && !sawVertex && !sawFace) {
        vertices = uint64_t(n);
        sawVertex = true;
      } else if (element == "face" && sawVertex && !sawFace) {
        faces = uint64_t(n);
        sawFace = true;
      } else {
        return fail("element " + element + " is not supported here (only vertex, then face)");
      }
    } else if (word == "property") {
      std::string type, name;
      ss >> type;
      if (element == "vertex") {
        if (type == "list") return fail("vertex list properties are not supported");
        ss >> name;
        if (name == "x") xyz[0] = vertexProps;
        if (name == "y") xyz[1] = vertexProps;
        if (name == "z") xyz[2] = vertexProps;
        ++vertexProps;
      } else if (element == "face") {
        std::string countType, indexType;
        ss >> countType >> indexType >> name;
        if (type != "list" || (name != "vertex_indices" && name != "vertex_index") || ++faceLists > 1)
          return fail("face property \"" + line + "\" is not supported (only one list of vertex indices)");
      } else {
        return fail("property outside an element");
      }
    } else if (word == "end_header") {
      ended = true;
      break;
    }
  }
  if (!ended) return fail("the header has no end_header");
  if (!ascii) return fail("only ASCII PLY is supported");
  if (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0) return fail("vertices have no x, y, z");
  if (faces > 0 && faceLists != 1) return fail("faces have no vertex_indices list");
  // Each ASCII vertex takes at least 2 bytes a property ("0 "), each face at least 8 ("3 0 1 2\n"): a header
  // declaring more than the file can hold is refused before anything is allocated.
  const uint64_t least = vertices * uint64_t(vertexProps) * 2 + faces * 8;
  if (vertices == 0 || vertices > (uint64_t(1) << 28) || faces > (uint64_t(1) << 28) || least > fileBytes)
    return fail("the header declares " + std::to_string(vertices) + " vertices and " + std::to_string(faces) + " faces, more than its " +
                std::to_string(fileBytes) + " bytes can hold");
  Primitive prim;
  prim.mesh = 0;
  prim.primitive = 0;
  prim.positions.resize(size_t(vertices));
  std::vector<double> props(static_cast<size_t>(vertexProps), 0.0);
  for (size_t v = 0; v < vertices; ++v) {
    for (int p = 0; p < vertexProps; ++p)
      if (!(f >> props[size_t(p)])) return fail("vertex " + std::to_string(v) + " is incomplete");
    for (int c = 0; c < 3; ++c) {
      if (!std::isfinite(props[size_t(xyz[c])])) return fail("vertex " + std::to_string(v) + " is not finite");
      prim.positions[v][c] = float(props[size_t(xyz[c])]);
    }
  }
  for (size_t t = 0; t < faces; ++t) {
    long long n = 0;
    if (!(f >> n) || n < 3 || n > 64) return fail("face " + std::to_string(t) + " is malformed");
    uint32_t idx[64];
    for (long long k = 0; k < n; ++k) {
      long long i = -1;
      if (!(f >> i) || i < 0 || uint64_t(i) >= vertices) return fail("face " + std::to_string(t) + " has a bad vertex index");
      idx[k] = uint32_t(i);
    }
    for (long long k = 1; k + 1 < n; ++k) prim.triangles.insert(prim.triangles.end(), {idx[0], idx[k], idx[k + 1]});
  }
  computeVertexNormals(prim);
  scene->primitives.push_back(std::move(prim));
  scene->instances.push_back({0, 0, Mat4::identity()});
  return true;
}

}  // namespace prt

// ply_loader.cpp - see ply_loader.h.
#include "prt/testing/ply_loader.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "prt/scene/input_file.h"

namespace prt {

bool loadPly(const std::string& path, Scene* scene, std::string* error) {
  *scene = Scene();
  auto fail = [&](const std::string& what) {
    *error = path + ": " + what;
    *scene = Scene();
    return false;
  };
  const std::string bad = inputFileProblem(path, "a PLY file");
  if (!bad.empty()) {
    *error = bad;
    return false;
  }
  std::error_code ec;
  const uint64_t fileBytes = std::filesystem::file_size(path, ec);
  std::ifstream f(path);
  if (!f || ec) return fail("cannot open the file");
  std::string line;
  if (!std::getline(f, line) || line.rfind("ply", 0) != 0) return fail("not a PLY file");
  // The header: "element vertex N" with scalar properties, then "element face M" with one list property
  // of vertex indices; elements after those are skipped (their data follows the faces').
  uint64_t vertices = 0, faces = 0;
  int xyz[3] = {-1, -1, -1}, vertexProps = 0, faceLists = 0;
  enum { None, Vertex, Face, Skipped } current = None;  // the element whose properties follow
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
      std::string element;
      long long n = -1;
      if (!(ss >> element >> n) || n < 0) return fail("\"" + line + "\": an element needs a name and a count");
      if (sawFace) {
        current = Skipped;
      } else if (element == "vertex" && !sawVertex) {
        vertices = uint64_t(n);
        sawVertex = true;
        current = Vertex;
      } else if (element == "face" && sawVertex) {
        faces = uint64_t(n);
        sawFace = true;
        current = Face;
      } else {
        return fail("element " + element + " is not supported here (only vertex, then face)");
      }
    } else if (word == "property") {
      std::string type, name;
      ss >> type;
      if (current == Vertex) {
        if (type == "list") return fail("vertex list properties are not supported");
        ss >> name;
        if (name == "x") xyz[0] = vertexProps;
        if (name == "y") xyz[1] = vertexProps;
        if (name == "z") xyz[2] = vertexProps;
        ++vertexProps;
      } else if (current == Face) {
        std::string countType, indexType;
        ss >> countType >> indexType >> name;
        if (type != "list" || (name != "vertex_indices" && name != "vertex_index") || ++faceLists > 1)
          return fail("face property \"" + line + "\" is not supported (only one list of vertex indices)");
      } else if (current == None) {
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
  if (vertices == 0) return fail("the mesh has no vertices");
  // Each ASCII vertex takes at least 2 bytes a property ("0 "), each face at least 8 ("3 0 1 2\n"): a header
  // declaring more than the file can hold is refused before anything is allocated.
  const uint64_t least = vertices * uint64_t(vertexProps) * 2 + faces * 8;
  if (vertices > (uint64_t(1) << 28) || faces > (uint64_t(1) << 28) || least > fileBytes)
    return fail("the header declares " + std::to_string(vertices) + " vertices and " + std::to_string(faces) + " faces, more than its " +
                std::to_string(fileBytes) + " bytes can hold");
  // The data: one element a line, exactly its values, numbers in full (no "2.9" read as the index 2).
  auto values = [&](const std::string& text, std::vector<std::string>* out) {
    out->clear();
    std::istringstream ss(text);
    for (std::string w; ss >> w;) out->push_back(w);
  };
  auto number = [](const std::string& w, double* v) {
    char* end = nullptr;
    *v = std::strtod(w.c_str(), &end);
    return end != w.c_str() && *end == '\0';
  };
  auto index = [](const std::string& w, long long* v) {
    char* end = nullptr;
    *v = std::strtoll(w.c_str(), &end, 10);
    return end != w.c_str() && *end == '\0';
  };
  Primitive prim;
  prim.mesh = 0;
  prim.primitive = 0;
  prim.positions.resize(size_t(vertices));
  std::vector<std::string> words;
  for (size_t v = 0; v < vertices; ++v) {
    if (!std::getline(f, line)) return fail("vertex " + std::to_string(v) + " is missing");
    values(line, &words);
    if (words.size() != size_t(vertexProps))
      return fail("vertex " + std::to_string(v) + " has " + std::to_string(words.size()) + " values, not " + std::to_string(vertexProps));
    for (int c = 0; c < 3; ++c) {
      double x = 0.0;
      if (!number(words[size_t(xyz[c])], &x) || !std::isfinite(x)) return fail("vertex " + std::to_string(v) + " is not finite numbers");
      prim.positions[v][c] = float(x);
    }
  }
  for (size_t t = 0; t < faces; ++t) {
    if (!std::getline(f, line)) return fail("face " + std::to_string(t) + " is missing");
    values(line, &words);
    long long n = 0;
    if (words.empty() || !index(words[0], &n) || n < 3 || n > 64 || words.size() != size_t(n) + 1)
      return fail("face " + std::to_string(t) + " is malformed (a count of 3 to 64, then that many indices)");
    uint32_t idx[64];
    for (long long k = 0; k < n; ++k) {
      long long i = -1;
      if (!index(words[size_t(k + 1)], &i) || i < 0 || uint64_t(i) >= vertices)
        return fail("face " + std::to_string(t) + " has a bad vertex index " + words[size_t(k + 1)]);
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

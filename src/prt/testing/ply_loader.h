// ply_loader.h - ASCII PLY triangle meshes (e.g. the Stanford bunny) to prt::Scene, for the benchmark
// and tests. Reads "element vertex" with float x, y, z (other vertex properties skipped) and
// "element face" with one "list uchar int|uint vertex_indices" property (and no other); polygons are
// fanned into triangles. Anything else (binary PLY, other elements or face properties, a header declaring
// more elements than the file can hold, a bad index) is refused with the file named.
// The mesh is one instance with the identity transform and area-weighted vertex normals.
#pragma once

#include <string>

#include "prt/scene/scene.h"

namespace prt {

bool loadPly(const std::string& path, Scene* scene, std::string* error);

}  // namespace prt

// procedural.h - procedural triangle meshes for the bundled sample scenes (tools/make_assets.cpp) and the
// tests. Each returns a primitive with positions, unit normals and TRIANGLES indices, wound
// counter-clockwise seen from the side the normals point to.
#pragma once

#include "prt/testing/gltf_writer.h"

namespace prt {

// A UV sphere: rings >= 2 latitude bands, segments >= 3 longitude steps; each pole has one vertex per
// longitude step (the apex of that step's triangle), so every vertex is on a triangle.
GltfPrimitiveData uvSphere(const Vec3d& center, double radius, int rings, int segments);

// A parallelogram origin + s u + t v, s, t in [0, 1], split in nu x nv quads; normal along u x v.
GltfPrimitiveData grid(const Vec3d& origin, const Vec3d& u, const Vec3d& v, int nu, int nv);

// An axis-aligned box, each face a grid of n x n quads with its own vertices (flat normals). inward: normals
// and winding face the inside (a room); else the outside. openFace in 0..5 (+x, -x, +y, -y, +z, -z) leaves
// that face out; -1 keeps all six.
GltfPrimitiveData box(const Vec3d& lo, const Vec3d& hi, int n, bool inward, int openFace = -1);

// A (p, q) torus knot tube: the centre curve winds p times around the axis of a torus of radii R, r and q
// times through its hole; the tube has the given radius. segments along the curve, sides around the tube.
GltfPrimitiveData torusKnot(int p, int q, double R, double r, double tube, int segments, int sides);

// The inside of a sphere with the cap of angular radius capAngle about +y removed (an opening to the sky):
// normals point to the centre, triangles wound counter-clockwise seen from inside. rings bands of latitude
// from the rim to the bottom pole (one pole vertex per longitude step), segments + 1 vertices per ring (the
// seam doubled), TEXCOORD_0 = (longitude / 2 pi, polar angle / pi). Every point of the wall sees the
// same cosine-weighted fraction of the wall, F = (1 + cos capAngle) / 2 (the sphere's form factor is uniform).
GltfPrimitiveData sphericalCavity(const Vec3d& center, double radius, double capAngle, int rings, int segments);

// Lightmap UVs (TEXCOORD_1) for a primitive made of `charts` planar grids of nu x nv quads, one after the
// other as grid() and box() build them: chart k fills cell k of a square atlas of ceil(sqrt(charts)) cells a
// side, inset by `margin` texels of a size x size lightmap on each side, so charts never share a texel.
void gridChartUvs(GltfPrimitiveData& p, int charts, int nu, int nv, int size, double margin);

// Appends b to a (indices shifted).
void appendPrimitive(GltfPrimitiveData& a, const GltfPrimitiveData& b);

// A level for the incremental re-bake's benchmark (tools/bench.cpp --cache, `prtbake-make-assets --level`): a
// 48 x 40 floor and 12 x 10 props 4 apart (spheres and blocks, one mesh each, shared), 121 instances; `moved`: the
// first prop 0.3 further along x.
GltfDocument benchLevel(bool moved);

}  // namespace prt

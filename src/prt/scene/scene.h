// scene.h - prtbake's own scene description: triangle meshes placed by world transforms.
//
// The glTF loader (gltf_loader.h) produces a Scene; nothing else in prtbake sees tinygltf. Tests build
// Scenes directly. A Scene is a list of triangle primitives (positions, optional normals, triangle indices,
// all in the primitive's own coordinates) and a list of instances, each placing one primitive with a world
// matrix. A glTF mesh used by two nodes gives two instances of the same primitives.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "prt/math/vec.h"
#include "prt/scene/texture.h"

namespace prt {

// A column-major 4x4 affine matrix, as glTF stores it: m[col * 4 + row].
struct Mat4 {
  std::array<double, 16> m{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  static Mat4 identity() { return {}; }
  static Mat4 translation(double x, double y, double z);
  static Mat4 scale(double x, double y, double z);
  // Unit quaternion (x, y, z, w), as glTF's node.rotation.
  static Mat4 rotation(double qx, double qy, double qz, double qw);
  double operator()(int row, int col) const { return m[col * 4 + row]; }
  double& operator()(int row, int col) { return m[col * 4 + row]; }
  Mat4 operator*(const Mat4& b) const;
  Vec3d transformPoint(const Vec3d& p) const;
  Vec3d transformVector(const Vec3d& v) const;
  // The upper-left 3x3 block, row-major.
  void linear(double out[3][3]) const;
};

struct Primitive {
  int mesh = -1;       // glTF mesh index (for the manifest)
  int primitive = -1;  // primitive index within that mesh
  std::vector<Vec3f> positions;
  std::vector<Vec3f> normals;         // empty, or one per position
  std::vector<uint32_t> triangles;    // 3 indices per triangle, each < positions.size()
  bool normalsGenerated = false;      // set by computeVertexNormals
  float baseColor[4] = {1, 1, 1, 1};  // the material's pbrMetallicRoughness.baseColorFactor (linear RGBA)
  int material = -1;                  // index into Scene::materials; -1: none (glTF's default material)
  // Read only when the loader is asked for surfaces (LoadOptions::surfaces); empty, or one per position:
  std::vector<Vec2f> texcoords[2];  // TEXCOORD_0, TEXCOORD_1
  std::vector<Vec4f> colors;        // COLOR_0 as linear RGBA (alpha 1 for a VEC3 attribute)
  // Read only when the loader is asked for normal maps (LoadOptions::normalMaps) and the material has one: empty,
  // or 3 per triangle, the tangent (xyz, w = +-1 the handedness) at each corner (normal_map.h).
  std::vector<Vec4f> tangents;
};

struct Instance {
  int node = -1;       // glTF node index
  int primitive = -1;  // index into Scene::primitives
  Mat4 world;
};

struct Scene {
  std::vector<Primitive> primitives;
  std::vector<Instance> instances;
  std::vector<Material> materials;    // every glTF material, in the file's order
  std::vector<TextureImage> images;   // the decoded textures the materials' TextureRefs name
  std::vector<std::string> warnings;  // non-fatal findings of the loader, for the user
  std::vector<std::string> files;     // the files it was read from: the input, then its external buffers and images

  size_t vertexCount() const;    // sum over instances of their primitive's vertex count
  size_t triangleCount() const;  // sum over instances
};

// Area-weighted vertex normals from the triangles (the cross product of two edges is twice the area times
// the unit normal, so summing raw cross products weights by area). Vertices touched by no triangle, or only
// by degenerate ones, get a zero normal; the bake then treats them as unbakeable (zero transfer).
void computeVertexNormals(Primitive& prim);

// Geometry that bakes without an error but gives wrong transfer, as user-facing warnings naming the mesh,
// the primitive and the count, for a primitive where at least 1% of the triangles are affected (the bake still
// runs):
//  * triangles wound against their vertex normals (the cross product of their edges, counter-clockwise,
//    points away from the sum of their three normals): a bake treats them as back faces, so they reflect
//    no light in the bounce passes and rays through them count as hitting a back face (the origin's
//    contact test, the lightmaps' buried texels). Only for normals the file gives.
//  * coincident duplicate triangles: two triangles of one primitive on the same three positions (either
//    winding), which occlude each other's surface points and double the surface the bounces see.
std::vector<std::string> meshWarnings(const Scene& scene);

// Normal matrix and rotation part of a world matrix.
struct FrameTransforms {
  double normal[3][3];     // inverse transpose of the linear part, for normals (up to scale)
  double rotation[3][3];   // the orthogonal factor Q of the polar decomposition W = Q S (det may be -1)
  bool mirrored = false;   // det W < 0: the node mirrors (its world-space triangles turn the other way)
  bool invertible = true;  // false: a singular linear part (a zero scale); normal and rotation are the identity
                           // and the bake leaves the instance's vertices unbaked (zero transfer)
};
FrameTransforms frameTransforms(const Mat4& world);

// World-space axis-aligned bounds of all instanced geometry.
struct Bounds {
  Vec3d lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  bool empty() const { return lo[0] > hi[0]; }
  double diagonal() const;
};
Bounds worldBounds(const Scene& scene);

// A 64-bit FNV-1a digest (16 hex digits) of everything the bake reads from a scene: every primitive's
// positions, normals and triangles, every instance's node, primitive and world matrix. Shards record it.
std::string sceneDigest(const Scene& scene);
Bounds instanceBounds(const Scene& scene, const Instance& instance);

}  // namespace prt

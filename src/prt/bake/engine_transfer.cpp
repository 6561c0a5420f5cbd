// engine_transfer.cpp - see engine_transfer.h.
#include "prt/bake/engine_transfer.h"

#include "prt/math/hemisphere.h"
#include "prt/math/sampling.h"
#include "prt/math/sh.h"

#include <algorithm>

namespace prt {

namespace {
// R (columns t, b, n: tangentFrame) and R^T for a unit normal n.
void normalFrame(const double n[3], double rot[3][3], double rotT[3][3]) {
  double t[3], b[3];
  tangentFrame(n, t, b);
  for (int k = 0; k < 3; ++k) {
    rot[k][0] = t[k];
    rot[k][1] = b[k];
    rot[k][2] = n[k];
  }
  for (int p = 0; p < 3; ++p)
    for (int q = 0; q < 3; ++q) rotT[p][q] = rot[q][p];
}

// b = M(R) A^(out x bake) M(R)^T c.
void engineAt(const DenseMatrix& a, int bands, int ob, const double rot[3][3], const double rotT[3][3], const double* c, double* out) {
  const int nc = shCount(bands), on = shCount(ob);
  double local[kMaxCoefficients], al[kMaxCoefficients];
  ShRotation(bands, rotT).apply(c, local);
  for (int p = 0; p < on; ++p) {
    double s = 0.0;
    for (int q = 0; q < nc; ++q) s += a(p, q) * local[q];
    al[p] = s;
  }
  ShRotation(ob, rot).apply(al, out);
}

// c = M(R) (A_z + lambda I)^-1 M(R)^T b in place.
void storedAt(const HemisphereProjector& projector, const double rot[3][3], const double rotT[3][3], double* b) {
  double local[kMaxCoefficients], cl[kMaxCoefficients];
  ShRotation(projector.bands, rotT).apply(b, local);
  projector.optimal(local, cl);
  ShRotation(projector.bands, rot).apply(cl, b);
}

// The rotation R taking +z to the vertex normal in the bake's frame, computed as the bake does (bake.cpp), and
// R^T; false for a vertex without a usable normal.
bool vertexFrame(const FrameTransforms& ft, const Vec3f& nm, bool world, double rot[3][3], double rotT[3][3]) {
  double nw[3];
  for (int k = 0; k < 3; ++k) nw[k] = ft.normal[k][0] * nm[0] + ft.normal[k][1] * nm[1] + ft.normal[k][2] * nm[2];
  if (!normalizeInPlace(nw)) return false;
  double n[3] = {nw[0], nw[1], nw[2]};
  if (!world) {
    for (int k = 0; k < 3; ++k) n[k] = ft.rotation[0][k] * nw[0] + ft.rotation[1][k] * nw[1] + ft.rotation[2][k] * nw[2];
    if (!normalizeInPlace(n)) return false;
  }
  normalFrame(n, rot, rotT);
  return true;
}

// fn(row, rot, rotT) for every vertex (and channel) with a usable normal; row indexes [vertex][channel].
template <class Fn>
void forEachVertexFrame(const Scene& scene, const std::vector<InstanceRange>& instances, int channels, Frame frame, Fn fn) {
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& inst = scene.instances[i];
    const Primitive& prim = scene.primitives[inst.primitive];
    const FrameTransforms ft = frameTransforms(inst.world);
    const InstanceRange& r = instances[i];
    for (size_t v = 0; v < r.vertexCount && v < prim.normals.size(); ++v) {
      double rot[3][3], rotT[3][3];
      if (!vertexFrame(ft, prim.normals[v], frame == Frame::World, rot, rotT)) continue;
      for (int ch = 0; ch < channels; ++ch) fn((r.firstVertex + v) * size_t(channels) + size_t(ch), rot, rotT);
    }
  }
}
}  // namespace

std::vector<double> engineCoefficients(const Scene& scene, const std::vector<InstanceRange>& instances, int bands, int channels,
                                       Projection projection, Frame frame, const std::vector<float>& coefficients, int outBands) {
  const int nc = shCount(bands), ob = outBands > 0 ? outBands : bands, on = shCount(ob);
  const size_t rows = coefficients.size() / size_t(nc);  // vertices x channels
  std::vector<double> out(rows * size_t(on), 0.0);
  for (size_t r = 0; r < rows; ++r)
    for (int i = 0; i < std::min(nc, on); ++i) out[r * size_t(on) + size_t(i)] = coefficients[r * size_t(nc) + size_t(i)];
  if (projection != Projection::Optimal) return out;          // b itself: bands beyond the bake's are unknown (0)
  const DenseMatrix a = hemisphereGram(std::max(bands, ob));  // rows < on, columns < nc: A_z^(out x bake)
  forEachVertexFrame(scene, instances, channels, frame, [&](size_t row, const double rot[3][3], const double rotT[3][3]) {
    double c[kMaxCoefficients];
    for (int q = 0; q < nc; ++q) c[q] = coefficients[row * size_t(nc) + size_t(q)];
    engineAt(a, bands, ob, rot, rotT, c, &out[row * size_t(on)]);
  });
  return out;
}

void storedFromEngine(const Scene& scene, const std::vector<InstanceRange>& instances, int bands, int channels, Projection projection,
                      double lambda, Frame frame, std::vector<float>* b) {
  if (projection != Projection::Optimal) return;
  const int nc = shCount(bands);
  const HemisphereProjector projector(bands, lambda);
  forEachVertexFrame(scene, instances, channels, frame, [&](size_t row, const double rot[3][3], const double rotT[3][3]) {
    double c[kMaxCoefficients];
    for (int q = 0; q < nc; ++q) c[q] = (*b)[row * size_t(nc) + size_t(q)];
    storedAt(projector, rot, rotT, c);
    for (int q = 0; q < nc; ++q) (*b)[row * size_t(nc) + size_t(q)] = float(c[q]);
  });
}

void engineFromStoredAt(const DenseMatrix& gram, int bands, int outBands, const double n[3], const double* c, double* out) {
  double rot[3][3], rotT[3][3];
  normalFrame(n, rot, rotT);
  engineAt(gram, bands, outBands, rot, rotT, c, out);
}

void storedFromEngineAt(const HemisphereProjector& projector, const double n[3], double* b) {
  double rot[3][3], rotT[3][3];
  normalFrame(n, rot, rotT);
  storedAt(projector, rot, rotT, b);
}

}  // namespace prt

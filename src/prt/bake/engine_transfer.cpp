// engine_transfer.cpp - see engine_transfer.h.
#include "prt/bake/engine_transfer.h"

#include "prt/math/hemisphere.h"
#include "prt/math/sampling.h"
#include "prt/math/sh.h"

namespace prt {

std::vector<double> engineCoefficients(const Scene& scene, const std::vector<InstanceRange>& instances, int bands, int channels,
                                       Projection projection, Frame frame, const std::vector<float>& coefficients) {
  const int nc = shCount(bands);
  std::vector<double> out(coefficients.begin(), coefficients.end());
  if (projection != Projection::Optimal) return out;
  const DenseMatrix a = hemisphereGram(bands);
  const bool world = frame == Frame::World;
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& inst = scene.instances[i];
    const Primitive& prim = scene.primitives[inst.primitive];
    const FrameTransforms ft = frameTransforms(inst.world);
    const InstanceRange& r = instances[i];
    for (size_t v = 0; v < r.vertexCount && v < prim.normals.size(); ++v) {
      // The vertex normal in the bake's frame, computed as the bake does (bake.cpp).
      const Vec3f& nm = prim.normals[v];
      double nw[3];
      for (int k = 0; k < 3; ++k) nw[k] = ft.normal[k][0] * nm[0] + ft.normal[k][1] * nm[1] + ft.normal[k][2] * nm[2];
      if (!normalizeInPlace(nw)) continue;
      double n[3] = {nw[0], nw[1], nw[2]};
      if (!world) {
        for (int k = 0; k < 3; ++k) n[k] = ft.rotation[0][k] * nw[0] + ft.rotation[1][k] * nw[1] + ft.rotation[2][k] * nw[2];
        if (!normalizeInPlace(n)) continue;
      }
      double t[3], b[3];
      tangentFrame(n, t, b);
      double rot[3][3], rotT[3][3];
      for (int k = 0; k < 3; ++k) {
        rot[k][0] = t[k];
        rot[k][1] = b[k];
        rot[k][2] = n[k];
      }
      for (int p = 0; p < 3; ++p)
        for (int q = 0; q < 3; ++q) rotT[p][q] = rot[q][p];
      // b = M(R) A_z M(R)^T c, for each channel.
      for (int ch = 0; ch < channels; ++ch) {
        double* c = &out[((r.firstVertex + v) * size_t(channels) + size_t(ch)) * nc];
        double local[kMaxCoefficients], al[kMaxCoefficients];
        ShRotation(bands, rotT).apply(c, local);
        for (int p = 0; p < nc; ++p) {
          double s = 0.0;
          for (int q = 0; q < nc; ++q) s += a(p, q) * local[q];
          al[p] = s;
        }
        ShRotation(bands, rot).apply(al, c);
      }
    }
  }
  return out;
}

}  // namespace prt

// sh.js - prtbake's spherical harmonics in JavaScript, for the viewer: the convention of src/prt/math/sh.h
// (real, orthonormal, Condon-Shortley phase, index l(l+1)+m, plain Cartesian coordinates), and the rotation
// of a coefficient vector, which three.js has no helper for.
//
// Rotation. For a rotation R, the rotated function f(R^T w) has coefficients M(R) l with
//     M(R)_ij = integral over the sphere of Y_i(R w) Y_j(w) dw.
// Each Y_i(R w) Y_j(w) is a polynomial of degree <= 2 (bands - 1) on the sphere, so a product quadrature of
// Gauss-Legendre nodes in z (exact for polynomials of degree 2n - 1 in z) and equally spaced angles in phi
// (exact for trigonometric polynomials of degree < the count) integrates it exactly, up to rounding: with n =
// bands nodes and 2 bands angles, M is exact for every band count prtbake bakes (1..8). Built per node, once.

export const kMaxBands = 8;

export function shIndex(l, m) {
  return l * (l + 1) + m;
}

const normalization = (() => {
  const k = [];
  for (let l = 0; l < kMaxBands; ++l) {
    k.push([]);
    for (let m = 0; m <= l; ++m) {
      let ratio = 1; // (l - m)! / (l + m)!
      for (let i = l - m + 1; i <= l + m; ++i) ratio /= i;
      const v = Math.sqrt(((2 * l + 1) / (4 * Math.PI)) * ratio);
      k[l].push(m === 0 ? v : Math.SQRT2 * v);
    }
  }
  return k;
})();

// Y_i(x, y, z), i < bands^2, into out (a Float64Array), for a unit direction; as shEvaluate in sh.cpp.
export function shEvaluate(bands, x, y, z, out) {
  let c = 1, s = 0, qmm = 1;
  for (let m = 0; m < bands; ++m) {
    if (m > 0) {
      const cn = c * x - s * y, sn = c * y + s * x;
      c = cn;
      s = sn;
      qmm *= -(2 * m - 1); // the Condon-Shortley phase (-1)^m
    }
    let q2 = qmm, q1 = (2 * m + 1) * z * qmm;
    for (let l = m; l < bands; ++l) {
      let q;
      if (l === m) q = qmm;
      else if (l === m + 1) q = q1;
      else {
        q = ((2 * l - 1) * z * q1 - (l + m - 1) * q2) / (l - m);
        q2 = q1;
        q1 = q;
      }
      const k = normalization[l][m];
      if (m === 0) out[shIndex(l, 0)] = k * q;
      else {
        out[shIndex(l, m)] = k * q * c;
        out[shIndex(l, -m)] = k * q * s;
      }
    }
  }
  return out;
}

// Gauss-Legendre nodes and weights on [-1, 1] (Newton on the Legendre polynomial).
function gaussLegendre(n) {
  const nodes = [], weights = [];
  for (let i = 0; i < n; ++i) {
    let x = Math.cos((Math.PI * (i + 0.75)) / (n + 0.5));
    let dp = 0;
    for (let it = 0; it < 100; ++it) {
      let p0 = 1, p1 = x;
      for (let k = 2; k <= n; ++k) [p0, p1] = [p1, ((2 * k - 1) * x * p1 - (k - 1) * p0) / k];
      if (n === 1) [p0, p1] = [1, x];
      dp = (n * (x * p1 - p0)) / (x * x - 1);
      const dx = p1 / dp;
      x -= dx;
      if (Math.abs(dx) < 1e-16) break;
    }
    nodes.push(x);
    weights.push(2 / ((1 - x * x) * dp * dp));
  }
  return { nodes, weights };
}

// M(R) for a 3x3 rotation r (row-major array of rows, orthogonal; det -1 allowed: the parity is then in M),
// as a Float64Array of bands^2 x bands^2, row-major: rotated = M l.
export function shRotationMatrix(bands, r) {
  const n = bands * bands;
  const m = new Float64Array(n * n);
  const gl = gaussLegendre(Math.max(1, bands));
  const phis = 2 * bands;
  const yi = new Float64Array(n), yj = new Float64Array(n);
  for (let a = 0; a < gl.nodes.length; ++a) {
    const z = gl.nodes[a], st = Math.sqrt(Math.max(0, 1 - z * z));
    for (let b = 0; b < phis; ++b) {
      const phi = (2 * Math.PI * (b + 0.5)) / phis;
      const w = [st * Math.cos(phi), st * Math.sin(phi), z];
      const rw = [0, 1, 2].map((k) => r[k][0] * w[0] + r[k][1] * w[1] + r[k][2] * w[2]);
      shEvaluate(bands, rw[0], rw[1], rw[2], yi);
      shEvaluate(bands, w[0], w[1], w[2], yj);
      const weight = (gl.weights[a] * 2 * Math.PI) / phis;
      for (let i = 0; i < n; ++i) {
        const s = weight * yi[i];
        for (let j = 0; j < n; ++j) m[i * n + j] += s * yj[j];
      }
    }
  }
  return m;
}

// The coefficients of f(R^T w) from those of f: M(R) l, for each of the three colour channels of l (an array of
// [r, g, b] per coefficient), the first bands^2 only.
export function rotateRgb(bands, r, rgb) {
  const n = bands * bands, m = shRotationMatrix(bands, r);
  const out = [];
  for (let i = 0; i < n; ++i) {
    const v = [0, 0, 0];
    for (let j = 0; j < n; ++j) for (let c = 0; c < 3; ++c) v[c] += m[i * n + j] * (rgb[j] ? rgb[j][c] : 0);
    out.push(v);
  }
  return out;
}

// The rotation factor Q of the polar decomposition W = Q S of a 3x3 matrix (rows), by Newton's iteration
// Q <- (Q + Q^-T) / 2, as prtbake's frameTransforms (scene.cpp): the rotation the bake removes for frame = mesh.
export function polarRotation(a) {
  const det = (m) =>
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  const invT = (m) => {
    const d = det(m);
    const cof = (i, j) => {
      const r = [0, 1, 2].filter((x) => x !== i), c = [0, 1, 2].filter((x) => x !== j);
      return ((i + j) % 2 ? -1 : 1) * (m[r[0]][c[0]] * m[r[1]][c[1]] - m[r[0]][c[1]] * m[r[1]][c[0]]);
    };
    return [0, 1, 2].map((i) => [0, 1, 2].map((j) => cof(i, j) / d));
  };
  const scale = Math.cbrt(Math.abs(det(a))) || 1;
  let q = a.map((row) => row.map((x) => x / scale));
  for (let it = 0; it < 100; ++it) {
    const qit = invT(q);
    let change = 0;
    q = q.map((row, i) =>
      row.map((x, j) => {
        const nq = 0.5 * (x + qit[i][j]);
        change = Math.max(change, Math.abs(nq - x));
        return nq;
      })
    );
    if (change < 1e-15) break;
  }
  return q;
}

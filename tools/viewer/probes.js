// probes.js - prtbake's probe grids in three.js: a probe bake (prtbake probes: PROBES.json, transfer matrices)
// relit here by the page's light, or a lit grid (prtbake shade --probes: LIT.json, radiance), uploaded into
// three.js's own LightProbeGridWebGL and drawn on probe-lit spheres by three.js's shading path, as
// `prtbake render --probes` draws them (src/prt/shade/probe_light.h has the rule both follow).
//
// The grid. prtbake's grid is nx x ny x nz probes spanning [min, max] (x fastest, then y, then z); three.js's
// volume is a box of one cell per probe, probes at the cells' centres: per axis the cell is (max - min) / (n - 1)
// and the box grows by half a cell each side (one probe: the box is [min, max], or when min = max a cell as
// wide as the widest other axis's). Its texture is one RGBA float 3D atlas, nx x ny x 7 (nz + 2): sub-volume t
// (0..6) holds floats 4t..4t+3 of the 27 (c0.rgb, c1.rgb, ..., c8.rgb) at slice t (nz + 2) + 1 + iz, with the
// first and last data slices repeated around it (LightProbeGridWebGL.js, lightprobes_pars_fragment). three.js's
// SphericalHarmonics3 basis has no Condon-Shortley phase: the coefficients with odd m are negated on the way in.
import * as THREE from "three";
import { LightProbeGridWebGL } from "three/addons/lighting/LightProbeGridWebGL.js";
import { rotateRgb } from "./sh.js";

async function fetchOk(url, what) {
  const r = await fetch(url);
  if (!r.ok) throw new Error(`${what}: HTTP ${r.status}`);
  return r;
}

// The manifest at url (PROBES.json or LIT.json) and its float32 buffer (the manifest's buffer.uri, beside it).
export async function loadProbes(url, name) {
  const j = await (await fetchOk(url, name)).json();
  if (j.format !== "prtbake-probes" && j.format !== "prtbake-lit-probes") throw new Error(name + ": not a prtbake probe file");
  if (!j.grid) throw new Error(name + ": the probes are a point list: a probe grid is needed (prtbake probes --grid or --spacing)");
  if (j.shard) throw new Error(name + ": a shard holds only part of the grid: merge the shards first (prtbake merge)");
  const bytes = await (await fetchOk(new URL(j.buffer.uri, new URL(url, location.href)).href, name + ": " + j.buffer.uri)).arrayBuffer();
  if (bytes.byteLength !== j.buffer.byteLength) throw new Error(`${name}: its buffer has ${bytes.byteLength} bytes, not ${j.buffer.byteLength}`);
  return { manifest: j, data: new Float32Array(bytes) };
}

// Per probe, the radiance's first 9 coefficients [probe][coefficient][rgb] in prtbake's basis: a lit grid's as
// they are, a probe bake's L_i = sum_j T_ij l_j per channel (probe_light.h, lightProbes). debug: probe-transpose
// uses T^T (a square T), for the tests' sensitivity checks.
function radiance(probes, light, debug) {
  const j = probes.manifest, d = probes.data, count = j.format === "prtbake-probes" ? j.probes : j.count;
  const out = new Float32Array(count * 27);
  const ni = j.bands * j.bands, used = Math.min(9, ni);
  if (j.format === "prtbake-lit-probes") {
    for (let k = 0; k < count; ++k) for (let i = 0; i < used; ++i) for (let c = 0; c < 3; ++c) out[k * 27 + i * 3 + c] = d[(k * ni + i) * 3 + c];
    return out;
  }
  const nj = j.lightBands * j.lightBands, shared = Math.min(nj, light.rgb.length);
  if (debug === "probe-transpose" && ni !== nj) throw new Error("probe-transpose needs bands = lightBands");
  for (let k = 0; k < count; ++k)
    for (let c = 0; c < 3; ++c) {
      const t = (k * j.channels + (j.channels === 3 ? c : 0)) * ni * nj;
      for (let i = 0; i < used; ++i) {
        let sum = 0;
        for (let jj = 0; jj < shared; ++jj) sum += (debug === "probe-transpose" ? d[t + jj * nj + i] : d[t + i * nj + jj]) * light.rgb[jj][c];
        out[k * 27 + i * 3 + c] = sum;
      }
    }
  return out;
}

// The box three.js's grid lights and its cell, per axis (probe_light.h, probeVolume).
export function probeVolume(grid) {
  const cell = [0, 1, 2].map((a) => (grid.count[a] > 1 ? (grid.max[a] - grid.min[a]) / (grid.count[a] - 1) : grid.max[a] - grid.min[a]));
  const widest = Math.max(...cell);
  const size = [], centre = [];
  for (let a = 0; a < 3; ++a) {
    if (!(cell[a] > 0)) cell[a] = widest > 0 ? widest : 1;
    centre.push(0.5 * (grid.min[a] + grid.max[a]));
    size.push(grid.count[a] > 1 ? grid.max[a] - grid.min[a] + cell[a] : cell[a]);
  }
  return { centre, size, cell };
}

// A LightProbeGridWebGL holding the probes lit by light (debug: probe-transpose, probe-phase keeps prtbake's
// phase, probe-frame turns the radiance as if the grid were +Z up).
export function makeProbeGrid(probes, light, debug) {
  const grid = probes.manifest.grid;
  const [nx, ny, nz] = grid.count;
  const sh = radiance(probes, light, debug);
  const count = nx * ny * nz;
  for (let k = 0; k < count; ++k) {
    let coefficients = [];
    for (let i = 0; i < 9; ++i) coefficients.push([0, 1, 2].map((c) => sh[k * 27 + i * 3 + c]));
    if (debug === "probe-frame") coefficients = rotateRgb(3, [[1, 0, 0], [0, 0, -1], [0, 1, 0]], coefficients);
    for (let i = 0; i < 9; ++i) {
      const sign = debug !== "probe-phase" && (i === 1 || i === 3 || i === 5 || i === 7) ? -1 : 1; // odd m
      for (let c = 0; c < 3; ++c) sh[k * 27 + i * 3 + c] = sign * coefficients[i][c];
    }
  }
  const depth = 7 * (nz + 2);
  const atlas = new Float32Array(nx * ny * depth * 4);
  const put = (slice, x, y, probe, t) => {
    const at = ((slice * ny + y) * nx + x) * 4;
    for (let q = 0; q < 4; ++q) atlas[at + q] = 4 * t + q < 27 ? sh[probe * 27 + 4 * t + q] : 0;
  };
  for (let z = 0; z < nz; ++z)
    for (let y = 0; y < ny; ++y)
      for (let x = 0; x < nx; ++x) {
        const probe = (z * ny + y) * nx + x;
        for (let t = 0; t < 7; ++t) {
          const base = t * (nz + 2);
          put(base + 1 + z, x, y, probe, t);
          if (z === 0) put(base, x, y, probe, t);
          if (z === nz - 1) put(base + nz + 1, x, y, probe, t);
        }
      }
  const texture = new THREE.Data3DTexture(atlas, nx, ny, depth);
  texture.format = THREE.RGBAFormat;
  texture.type = THREE.FloatType;
  texture.minFilter = texture.magFilter = THREE.LinearFilter;
  texture.unpackAlignment = 1;
  texture.needsUpdate = true;
  const v = probeVolume(grid);
  const g = new LightProbeGridWebGL(...v.size, nx, ny, nz);
  g.position.set(...v.centre);
  g.updateBoundingBox();
  g.texture = texture;
  return { grid: g, volume: v };
}

// Grey Lambertian spheres (albedo, linear) lit by nothing but the grid: three.js's MeshLambertMaterial.
export function probeSpheres(centres, radius, albedo) {
  const group = new THREE.Group();
  const material = new THREE.MeshLambertMaterial({ color: new THREE.Color().setRGB(albedo, albedo, albedo, THREE.LinearSRGBColorSpace) });
  const geometry = new THREE.SphereGeometry(radius, 96, 64);
  for (const c of centres) {
    const mesh = new THREE.Mesh(geometry, material);
    mesh.position.set(...c);
    group.add(mesh);
  }
  return group;
}

// viewer.js - draws a baked glTF (prtbake bake --gltf) with its transfer, as `prtbake render` does; also the
// static light of `prtbake shade --gltf` (vertex lighting, or irradiance lightmaps as three.js's lightMap).
//
// Page parameters (index.html?...): model (URL of the .glb/.gltf), light (URL of a prtbake light file), and
// as `prtbake render`: width, height, lookAt=ex,ey,ez,tx,ty,tz, fov (vertical, degrees), show=shaded|ao,
// exposure (stops on top of the automatic exposure), albedo (< 0: the materials' base colour), ss (n x n
// samples per pixel), vertexValues=1 (a lightmap bake's vertex values). interactive=1 adds orbit controls.
// Probe-lit spheres, as `prtbake render --probes`: probes (URL of a probe bake or a lit grid of the same scene),
// spheres=x,y,z;x,y,z (default: the grid's centre), radius (default: 4% of the scene's diagonal); albedo 0.8 grey
// (or albedo=), lit by three.js's LightProbeGridWebGL with prtbake's data uploaded (probes.js).
// For the tests' sensitivity checks only: debug=flip:K (negates lighting coefficient K), debug=no-phase (drops
// the Condon-Shortley phase, as three.js's own SH basis does), debug=world (ignores the bake's frame: world lighting
// on mesh-frame coefficients); with probes probe-transpose, probe-phase, probe-frame (probes.js); with lightmaps
// swap-channels (R and B of their layout), no-flip (irradiance lightmaps looked up at (u, v)).
//
// Lightmaps (PRTBAKE_lightmap, extensions/PRTBAKE_lightmap/README.md): the same shading per fragment from the
// primitive's RGBA half-float textures, loaded from the model's folder (serve.mjs: /model-dir/).
//
// Albedo: --albedo, else the material's base colour factor x its texture x COLOR_0, as prtbake render.
// Shading (README, "Engine notes"): the attributes hold standard coefficients t in the bake's frame
// (asset.extras.prtbake.frame; channels 1 or 3: _PRT_SH<k> or _PRT_SH_R<k>, _G, _B), so per vertex
//     radiance = sum_i l_i t_i / pi       (channel by channel), times the albedo per fragment,
// with l the light's coefficients, for frame = mesh turned into the node's frame: l_mesh = M(Q^T) l_world, Q the
// rotation factor of the node's world matrix W = Q S (sh.js). The radiance is interpolated across triangles
// (as prtbake render interpolates vertex values), the image rendered into a float target at ss x the size,
// box-averaged, then tone-mapped as prtbake's displayImage: the 95th percentile of the luminance of pixels
// brighter than 0.03 maps to 0.6, times 2^exposure, Narkowicz's ACES fit, sRGB; `ao`: the values as they are.
import * as THREE from "three";
import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";
import { EXRLoader } from "three/addons/loaders/EXRLoader.js";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";
import { polarRotation, rotateRgb } from "./sh.js";
import { loadProbes, makeProbeGrid, probeSpheres } from "./probes.js";

const params = new URLSearchParams(location.search);
const num = (k, d) => (params.has(k) ? Number(params.get(k)) : d);
const settings = {
  width: num("width", 640),
  height: num("height", 480),
  fov: num("fov", 40),
  show: params.get("show") || "shaded",
  exposure: num("exposure", 0),
  albedo: num("albedo", -1),
  ss: num("ss", 2),
  lookAt: params.has("lookAt") ? params.get("lookAt").split(",").map(Number) : null,
  debug: params.get("debug") || "",
  interactive: params.get("interactive") === "1",
  probes: params.get("probes"), // URL of PROBES.json or LIT.json: probe-lit spheres
  spheres: params.has("spheres") ? params.get("spheres").split(";").map((c) => c.split(",").map(Number)) : null,
  radius: num("radius", 0),
  vertexValues: params.get("vertexValues") === "1", // a lightmap bake: its vertex values instead
};
const kBackground = [0.02, 0.02, 0.025];

function fail(message) {
  window.__prtbakeError = String(message);
  document.getElementById("status").textContent = "error: " + message;
  throw new Error(message);
}

async function loadLight(url) {
  const r = await fetch(url);
  if (!r.ok) fail(url + ": HTTP " + r.status);
  const j = await r.json();
  if (j.format !== "prtbake-light" || !Array.isArray(j.rgb)) fail(url + ": not a prtbake light file");
  return j;
}

// The lighting coefficients the shader gets for one mesh: the light's first n = bakeBands^2 (missing: 0),
// turned into the node's frame for a mesh-frame bake.
function meshLighting(light, extras, mesh) {
  const bands = Math.min(light.bands, extras.bands);
  let rgb = light.rgb.slice(0, bands * bands).map((v) => v.slice());
  if (settings.debug === "no-phase") {
    // three.js's SphericalHarmonics3 basis: no (-1)^m; the real basis functions with odd m change sign.
    for (let l = 0; l < bands; ++l) for (let m = -l; m <= l; ++m) if (Math.abs(m) % 2 === 1) rgb[l * (l + 1) + m] = rgb[l * (l + 1) + m].map((x) => -x);
  }
  if (settings.debug.startsWith("flip:")) {
    const k = Number(settings.debug.slice(5));
    if (rgb[k]) rgb[k] = rgb[k].map((x) => -x);
  }
  if (extras.frame === "mesh" && settings.debug !== "world") {
    const e = mesh.matrixWorld.elements; // column-major
    const w = [0, 1, 2].map((i) => [0, 1, 2].map((j) => e[j * 4 + i]));
    const q = polarRotation(w);
    const qt = [0, 1, 2].map((i) => [0, 1, 2].map((j) => q[j][i]));
    rgb = rotateRgb(bands, qt, rgb);
  }
  const out = [];
  for (let i = 0; i < extras.coefficients; ++i) out.push(new THREE.Vector3(...(rgb[i] || [0, 0, 0])));
  return out;
}

// The material's albedo (uAlbedo x COLOR_0 x the base colour map) and the ShaderMaterial around a radiance
// computed by `radiance` (GLSL statements setting vec3 r, in the vertex shader for vertex values or the fragment
// shader for lightmaps), as prtbake render shades: albedo * r / pi, or for `ao` r as it is.
function shadedMaterial({ vertexDecl = "", vertexBody = "", fragmentDecl = "", fragmentBody = "", uniforms, baseColor, map, vertexColors }) {
  const ao = settings.show === "ao";
  const finish = ao ? `clamp(r * ${(2 / Math.sqrt(Math.PI)).toFixed(12)}, 0.0, 1.0)` : `r / ${Math.PI.toFixed(12)}`;
  const vertexShader = `
${vertexDecl}
uniform mat3 uMapTransform;
varying vec3 vRadiance;
varying vec2 vMapUv;
varying vec3 vBase;
void main() {
  vec3 r = vec3(0.0);
${vertexBody}
  vBase = vec3(1.0);
#if defined(USE_COLOR) || defined(USE_COLOR_ALPHA)
  vBase = color.rgb;
#endif
  vRadiance = ${vertexBody ? finish : "vec3(0.0)"};
#ifdef USE_PRT_MAP
  vMapUv = (uMapTransform * vec3(uv, 1.0)).xy;
#endif
  gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0);
}`;
  const fragmentShader = `
${fragmentDecl}
uniform vec3 uAlbedo;
varying vec3 vRadiance;
varying vec2 vMapUv;
varying vec3 vBase;
#ifdef USE_PRT_MAP
uniform sampler2D uMap;
#endif
void main() {
  vec3 radiance = vRadiance;
${fragmentBody ? `  vec3 r = vec3(0.0);\n${fragmentBody}\n  radiance = ${finish};` : ""}
  vec3 albedo = uAlbedo * vBase;
#ifdef USE_PRT_MAP
  albedo *= texture2D(uMap, vMapUv).rgb;
#endif
  gl_FragColor = vec4(${ao ? "radiance" : "albedo * radiance"}, 1.0);
}`;
  const useMap = map && !ao;
  if (useMap) map.updateMatrix();
  return new THREE.ShaderMaterial({
    uniforms: {
      ...uniforms,
      uAlbedo: { value: baseColor },
      uMap: { value: useMap ? map : null },
      uMapTransform: { value: useMap ? map.matrix : new THREE.Matrix3() },
    },
    defines: useMap ? { USE_PRT_MAP: "" } : {},
    vertexColors: !!vertexColors && !ao,
    vertexShader,
    fragmentShader,
    side: THREE.DoubleSide,
  });
}

// The radiance statements of nc coefficients x channels values, value(f) the GLSL of value f (layout: f = i for one
// channel, channel by channel for the attributes, [coefficient][channel] for lightmaps; index(i, c) gives f).
function radianceStatements(nc, channels, value, index) {
  const ao = settings.show === "ao";
  let body = "";
  for (let c = 0; c < channels; ++c)
    for (let i = 0; i < (ao ? 1 : nc); ++i) {
      const t = value(index(i, c));
      // One channel of transfer serves the three of the light; three channels are lit channel by channel.
      if (ao) body += channels === 3 ? `  r.${"xyz"[c]} = ${t};\n` : `  r = vec3(${t});\n`;
      else body += channels === 3 ? `  r.${"xyz"[c]} += uL[${i}].${"xyz"[c]} * ${t};\n` : `  r += uL[${i}] * ${t};\n`;
    }
  return body;
}

// A lightmap bake's primitive (PRTBAKE_lightmap, README "Baked glTF"): the transfer from its RGBA half-float
// textures, filtered bilinearly at its texCoord (three.js's EXRLoader stores the image's last row first: looked up
// at (u, 1 - v), glTF's v = 0 being the image's first row), relit per fragment.
function lightmapMaterial(conventions, primitive, textures, lighting, baseColor, map, vertexColors) {
  const nc = conventions.coefficients, channels = conventions.channels;
  const uv = primitive.texCoord === 0 ? "uv" : "uv" + primitive.texCoord;
  const vertexDecl =
    (primitive.texCoord === 0 ? "" : `#ifndef USE_UV${primitive.texCoord}\nattribute vec2 ${uv};\n#endif\n`) + "varying vec2 vLightmapUv;";
  const samplers = textures.map((_, k) => `uniform sampler2D uT${k};`).join("\n");
  const fetch = textures.map((_, k) => `  vec4 s${k} = texture2D(uT${k}, vec2(vLightmapUv.x, 1.0 - vLightmapUv.y));`).join("\n");
  const uniforms = { uL: { value: lighting } };
  textures.forEach((t, k) => (uniforms["uT" + k] = { value: t }));
  const value = (f) => `s${f >> 2}.${"xyzw"[f & 3]}`;
  return shadedMaterial({
    vertexDecl,
    vertexBody: `  vLightmapUv = ${uv};`,
    fragmentDecl: `uniform vec3 uL[${nc}];\n${samplers}\nvarying vec2 vLightmapUv;`,
    // (debug=swap-channels reads the layout's R and B the wrong way round, for the tests' sensitivity checks.)
    fragmentBody: fetch + "\n" + radianceStatements(nc, channels, value, (i, c) => i * channels + (settings.debug === "swap-channels" ? channels - 1 - c : c)),
    uniforms,
    baseColor,
    map,
    vertexColors,
  });
}

// The shader of one mesh: its attributes by name (three.js's GLTFLoader lower-cases unknown semantics:
// _PRT_SH0 arrives as geometry.attributes._prt_sh0).
function transferMaterial(extras, lighting, baseColor, map, vertexColors) {
  const nc = extras.coefficients, groups = Math.ceil(nc / 4), channels = extras.channels;
  const types = ["float", "vec2", "vec3", "vec4"];
  let decl = `uniform vec3 uL[${nc}];\n`;
  for (let c = 0; c < channels; ++c)
    for (let k = 0; k < groups; ++k) {
      const width = Math.min(4, nc - 4 * k);
      decl += `attribute ${types[width - 1]} _prt_sh${channels === 3 ? "_" + "rgb"[c] : ""}${k};\n`;
    }
  // Value f = c * nc + i: coefficient i of channel c, component i % 4 of its channel's attribute i / 4.
  const value = (f) => {
    const c = Math.floor(f / nc), i = f % nc, width = Math.min(4, nc - 4 * Math.floor(i / 4));
    const name = "_prt_sh" + (channels === 3 ? "_" + "rgb"[c] : "") + Math.floor(i / 4);
    return width === 1 ? name : `${name}.${"xyzw"[i % 4]}`;
  };
  return shadedMaterial({
    vertexDecl: decl,
    vertexBody: radianceStatements(nc, channels, value, (i, c) => c * nc + i),
    uniforms: { uL: { value: lighting } },
    baseColor,
    map,
    vertexColors,
  });
}

// The folder of the model's files on the server (serve.mjs: /model-dir/, the baked glTF's folder).
const modelBase = () => new URL("/model-dir/", location.href).href;

// One lightmap texture: half float RGBA as EXRLoader decodes it, filtered bilinearly, no mipmaps, no colour space.
async function loadLightmapTexture(url) {
  const loader = new EXRLoader();
  loader.setDataType(THREE.HalfFloatType);
  const texture = await loader.loadAsync(url).catch((e) => fail(url + ": " + (e && e.message ? e.message : e)));
  texture.minFilter = texture.magFilter = THREE.LinearFilter;
  texture.generateMipmaps = false;
  texture.wrapS = texture.wrapT = THREE.ClampToEdgeWrapping;
  texture.colorSpace = THREE.NoColorSpace;
  texture.needsUpdate = true;
  return texture;
}

// prtbake render's camera: --look-at, else the world bounds framed from the (+x, +y, +z) octant.
function makeCamera(scene) {
  const aspect = settings.width / settings.height;
  const camera = new THREE.PerspectiveCamera(settings.fov, aspect);
  let eye, target;
  const box = new THREE.Box3().setFromObject(scene, true);
  const radius = Math.max(0.5 * box.getSize(new THREE.Vector3()).length(), 1e-6);
  if (settings.lookAt) {
    eye = new THREE.Vector3(...settings.lookAt.slice(0, 3));
    target = new THREE.Vector3(...settings.lookAt.slice(3, 6));
  } else {
    const dir = new THREE.Vector3(0.75, 0.55, 1.0).normalize();
    const half = Math.tan((0.5 * settings.fov * Math.PI) / 180) * Math.min(1, aspect);
    const dist = (radius / Math.sin(Math.atan(half))) * 0.85;
    target = box.getCenter(new THREE.Vector3());
    eye = target.clone().addScaledVector(dir, dist);
  }
  camera.position.copy(eye);
  camera.up.set(0, 1, 0);
  camera.lookAt(target);
  const dist = eye.distanceTo(target);
  camera.near = Math.max(1e-4 * dist, (dist - 2 * radius) * 0.5, 1e-6);
  camera.far = dist + 4 * radius + 1;
  camera.updateProjectionMatrix();
  return { camera, target };
}

const aces = (x) => Math.min(1, (Math.max(x, 0) * (2.51 * Math.max(x, 0) + 0.03)) / (Math.max(x, 0) * (2.43 * Math.max(x, 0) + 0.59) + 0.14));
const srgb = (x) => {
  x = Math.min(Math.max(x, 0), 1);
  return x <= 0.0031308 ? 12.92 * x : 1.055 * Math.pow(x, 1 / 2.4) - 0.055;
};

// The float image (rgba, bottom row first, ss x the size) box-averaged, tone-mapped and drawn into the canvas.
function present(pixels, canvas) {
  const { width: w, height: h, ss } = settings;
  const lin = new Float32Array(w * h * 3);
  for (let y = 0; y < h; ++y)
    for (let x = 0; x < w; ++x)
      for (let sy = 0; sy < ss; ++sy)
        for (let sx = 0; sx < ss; ++sx) {
          const row = (h - 1 - y) * ss + (ss - 1 - sy); // WebGL's rows go up
          const p = (row * w * ss + x * ss + sx) * 4;
          for (let c = 0; c < 3; ++c) lin[(y * w + x) * 3 + c] += pixels[p + c] / (ss * ss);
        }
  let scale = 1;
  if (settings.show === "shaded") {
    const lum = [];
    for (let i = 0; i < lin.length; i += 3) {
      const l = 0.2126 * lin[i] + 0.7152 * lin[i + 1] + 0.0722 * lin[i + 2];
      if (l > 0.03) lum.push(l);
    }
    if (lum.length) {
      lum.sort((a, b) => a - b);
      const k = Math.min(lum.length - 1, Math.floor(0.95 * lum.length));
      if (lum[k] > 0) scale = 0.6 / lum[k];
    }
    scale *= Math.pow(2, settings.exposure);
  }
  const ctx = canvas.getContext("2d");
  const img = ctx.createImageData(w, h);
  for (let i = 0; i < w * h; ++i) {
    for (let c = 0; c < 3; ++c) {
      const v = lin[i * 3 + c];
      const d = settings.show === "shaded" ? srgb(aces(v * scale)) : Math.min(Math.max(v, 0), 1);
      img.data[i * 4 + c] = Math.round(d * 255);
    }
    img.data[i * 4 + 3] = 255;
  }
  ctx.putImageData(img, 0, 0);
}

// The albedo of a mesh as prtbake render takes it: --albedo, else the material's colour, map and vertex colours.
function albedoOf(mesh) {
  const m = mesh.material || {};
  const albedo =
    settings.albedo >= 0 ? new THREE.Vector3(settings.albedo, settings.albedo, settings.albedo)
    : m.color ? new THREE.Vector3(m.color.r, m.color.g, m.color.b) : new THREE.Vector3(1, 1, 1);
  const map = settings.albedo < 0 && m.map ? m.map : null;
  const colors = settings.albedo < 0 && m.vertexColors && !!mesh.geometry.attributes.color;
  return { albedo, map, colors };
}

// The glTF primitive a three.js mesh was made from, or null.
function primitiveOf(gltf, mesh) {
  const at = gltf.parser.associations.get(mesh);
  return at && at.meshes !== undefined && at.primitives !== undefined ? gltf.parser.json.meshes[at.meshes].primitives[at.primitives] : null;
}

// A transfer bake (prtbake bake --gltf): every baked mesh relit by light, through its lightmaps (PRTBAKE_lightmap)
// unless vertexValues=1, else its attributes. Returns how many meshes are lightmapped.
async function prepareTransfer(gltf, meshes, extras, light, model) {
  const json = gltf.parser.json;
  const conventions = !settings.vertexValues && json.extensions && json.extensions.PRTBAKE_lightmap;
  if (conventions && (conventions.version !== 1 || conventions.values !== "standard"))
    fail(model + ": PRTBAKE_lightmap version " + conventions.version + " is not this viewer's (1, standard values)");
  if (conventions && Math.ceil((conventions.coefficients * conventions.channels) / 4) + 1 > 16)
    fail(`${conventions.bands} bands x ${conventions.channels} channel(s) of lightmaps need more than WebGL's 16 textures`);
  // WebGL guarantees 16 vertex attributes: the transfer's, POSITION, and TEXCOORD_0 / COLOR_0 when used.
  const needed = extras.channels * Math.ceil(extras.coefficients / 4) + 3;
  if (!conventions && needed > 16)
    fail(`${extras.bands} bands x ${extras.channels} channel(s) need ${needed} vertex attributes, more than WebGL's 16: ` +
         "view a bake of fewer bands (1 channel: at most 7; 3 channels: at most 4)");
  let lightmapped = 0;
  for (const mesh of meshes) {
    if (!mesh.geometry.attributes._prt_sh0 && !mesh.geometry.attributes._prt_sh_r0) {
      mesh.visible = false; // not baked (a primitive mode prtbake skips)
      continue;
    }
    const { albedo, map, colors } = albedoOf(mesh);
    const lighting = meshLighting(light, extras, mesh);
    const primitive = conventions ? primitiveOf(gltf, mesh) : null;
    const lightmap = primitive && primitive.extensions && primitive.extensions.PRTBAKE_lightmap;
    if (lightmap) {
      const textures = await Promise.all(lightmap.textures.map((t) => loadLightmapTexture(new URL(t.uri, modelBase()).href)));
      mesh.material = lightmapMaterial(conventions, lightmap, textures, lighting, albedo, map, colors);
      ++lightmapped;
    } else mesh.material = transferMaterial(extras, lighting, albedo, map, colors);
  }
  return lightmapped;
}

// A static light bake (prtbake shade --gltf): vertex lighting (unlit COLOR_0) drawn as it is; irradiance lightmaps
// (PRTBAKE_irradiance_lightmap) as three.js's own lightMap of a Lambertian material (albedo / pi * intensity * E;
// the map at (u, 1 - v): EXRLoader stores the file's last row first). Returns how many meshes are lightmapped.
async function prepareLit(gltf, meshes) {
  let lightmapped = 0;
  for (const mesh of meshes) {
    const primitive = primitiveOf(gltf, mesh);
    const lm = primitive && primitive.extensions && primitive.extensions.PRTBAKE_irradiance_lightmap;
    if (mesh.material) mesh.material.side = THREE.DoubleSide; // both sides, as prtbake render draws them
    if (!lm) continue;
    const texture = await loadLightmapTexture(new URL(lm.texture.uri, modelBase()).href);
    texture.channel = lm.texCoord;
    if (settings.debug !== "no-flip") {  // (debug=no-flip looks it up at (u, v), for the tests' sensitivity checks)
      texture.offset.set(0, 1);
      texture.repeat.set(1, -1);
    }
    const { albedo, map, colors } = albedoOf(mesh);
    const material = new THREE.MeshLambertMaterial({ map, vertexColors: colors, lightMap: texture, lightMapIntensity: lm.intensity });
    material.color.setRGB(albedo.x, albedo.y, albedo.z, THREE.LinearSRGBColorSpace);
    material.side = THREE.DoubleSide;
    mesh.material = material;
    ++lightmapped;
  }
  return lightmapped;
}

async function main() {
  const model = params.get("model"), lightUrl = params.get("light");
  if (!model) fail("no model= parameter");
  const gltf = await new GLTFLoader().loadAsync(model);
  const extras = gltf.parser.json.asset && gltf.parser.json.asset.extras && gltf.parser.json.asset.extras.prtbake;
  const lit = extras && (extras.format === "prtbake-lightmap-lighting" || extras.format === "prtbake-vertex-lighting");
  if (!lit && (!extras || extras.values !== "standard")) fail(model + ": not a baked glTF of this prtbake (asset.extras.prtbake.values)");
  if (lit && settings.show !== "shaded") fail(model + ": a static light bake (prtbake shade --gltf) has its shaded view only");
  const light =
    settings.show === "shaded" && !lit ? await loadLight(lightUrl || fail("shaded needs light=")) : { bands: 1, rgb: [[0, 0, 0]] };
  const scene = gltf.scene;
  scene.updateMatrixWorld(true);
  const meshes = [];
  scene.traverse((o) => {
    if (o.isMesh) meshes.push(o);
  });
  const lightmapped = lit ? await prepareLit(gltf, meshes) : await prepareTransfer(gltf, meshes, extras, light, model);
  const { camera, target } = makeCamera(scene);
  let probeStatus = "";
  if (settings.probes) {
    // After the camera: the spheres are not part of the framed scene (as in prtbake render).
    if (settings.show !== "shaded") fail("probe-lit spheres are drawn in shaded views only");
    const name = params.get("probesName") || settings.probes;
    const probes = await loadProbes(settings.probes, name).catch((e) => fail(e.message));
    const { grid, volume } = makeProbeGrid(probes, light, settings.debug);
    const radius = settings.radius > 0 ? settings.radius : 0.04 * new THREE.Box3().setFromObject(scene, true).getSize(new THREE.Vector3()).length();
    const centres = settings.spheres || [volume.centre];
    scene.add(grid);
    scene.add(probeSpheres(centres, radius, settings.albedo >= 0 ? settings.albedo : 0.8));
    probeStatus = `, ${centres.length} probe-lit sphere(s) from ${probes.manifest.grid.count.join(" x ")} probes`;
  }
  const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
  renderer.outputColorSpace = THREE.LinearSRGBColorSpace;
  renderer.setPixelRatio(1);
  const rt = new THREE.WebGLRenderTarget(settings.width * settings.ss, settings.height * settings.ss, { type: THREE.FloatType });
  renderer.setClearColor(new THREE.Color().setRGB(...kBackground, THREE.LinearSRGBColorSpace), 1);
  const canvas = document.getElementById("image");
  canvas.width = settings.width;
  canvas.height = settings.height;
  const pixels = new Float32Array(settings.width * settings.ss * settings.height * settings.ss * 4);
  const draw = () => {
    renderer.setRenderTarget(rt);
    renderer.render(scene, camera);
    renderer.readRenderTargetPixels(rt, 0, 0, rt.width, rt.height, pixels);
    present(pixels, canvas);
  };
  draw();
  if (settings.interactive) {
    const controls = new OrbitControls(camera, canvas);
    controls.target.copy(target);
    controls.update();
    controls.addEventListener("change", draw);
  }
  const status = document.getElementById("status");
  status.textContent =
    (lit ? `${meshes.length} meshes, ${extras.format}` :
      `${meshes.length} meshes, ${extras.bands} bands, ${extras.channels} channel(s), frame ${extras.frame}, projection ${extras.projection}`) +
    probeStatus + (lightmapped ? `, ${lightmapped} lightmapped` : "");
  if (settings.interactive) {
    // The shaded / ao switch: the page again with the other view.
    const other = new URLSearchParams(location.search);
    other.set("show", settings.show === "ao" ? "shaded" : "ao");
    const a = document.createElement("a");
    a.href = "?" + other.toString();
    a.textContent = settings.show === "ao" ? " [show shaded]" : " [show ao]";
    a.style.color = "#8cf";
    status.appendChild(a);
  }
  window.__prtbakeReady = true;
}

main().catch((e) => {
  if (!window.__prtbakeError) window.__prtbakeError = String(e && e.stack ? e.stack : e);
});

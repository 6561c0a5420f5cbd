// screenshot.mjs - renders a baked glTF in headless Chromium through the viewer and writes the image:
//   node tools/viewer/screenshot.mjs BAKED.glb LIGHT.json -o shot.png [--width W --height H]
//        [--look-at EX EY EZ TX TY TZ] [--fov DEG] [--show shaded|ao] [--exposure STOPS] [--albedo A]
//        [--supersampling N] [--vertex-values] [--probes PROBES.json [--sphere-at X Y Z]... [--sphere-radius R]]
//        [--debug flip:K|no-phase|world|probe-transpose|probe-phase|probe-frame|swap-channels|no-flip]
// with the camera, framing, supersampling, tone mapping, exposure rule and --albedo of `prtbake render`, so
// that the two images of one bake and camera compare pixel for pixel (tools/viewer/test_viewer.sh). The
// browser is Debian's chromium (/usr/bin/chromium, or $CHROMIUM), driven by puppeteer-core; WebGL runs on
// SwiftShader (no GPU needed). The image is the page's canvas, exactly width x height pixels.
//   node tools/viewer/screenshot.mjs --batch JOBS: many screenshots in one browser, JOBS one line per screenshot,
//        each the arguments above as a JSON array of strings (tools/viewer/test_viewer.sh).
import fs from "node:fs";
import puppeteer from "puppeteer-core";
import { startServer } from "./serve.mjs";

function usage(message) {
  if (message) console.error("screenshot.mjs: " + message);
  console.error("usage: node tools/viewer/screenshot.mjs BAKED.glb LIGHT.json -o shot.png [--width W --height H] " +
                "[--look-at EX EY EZ TX TY TZ] [--fov DEG] [--show shaded|ao] [--exposure STOPS] [--albedo A] [--supersampling N] [--vertex-values] " +
                "[--probes PROBES.json [--sphere-at X Y Z]... [--sphere-radius R]]");
  process.exit(2);
}

// One screenshot's command line: { files, query, out, probes }.
function parseJob(args) {
  const files = [], query = new URLSearchParams();
  let out = null, probes = null;
  const spheres = [];
  for (let i = 0; i < args.length; ++i) {
    const a = args[i], next = () => (i + 1 < args.length ? args[++i] : usage(a + " needs a value"));
    const number = () => {
      const v = next();
      if (!/^-?[0-9]+(\.[0-9]+)?(e-?[0-9]+)?$/.test(v)) usage(a + ": not a number: " + v);
      return v;
    };
    if (a === "-o" || a === "--output") out = next();
    else if (a === "--width") query.set("width", number());
    else if (a === "--height") query.set("height", number());
    else if (a === "--fov") query.set("fov", number());
    else if (a === "--exposure") query.set("exposure", number());
    else if (a === "--albedo") query.set("albedo", number());
    else if (a === "--supersampling") query.set("ss", number());
    else if (a === "--show") {
      const v = next();
      if (v !== "shaded" && v !== "ao") usage("--show must be shaded or ao");
      query.set("show", v);
    } else if (a === "--look-at") {
      const v = [];
      for (let k = 0; k < 6; ++k) v.push(number());
      query.set("lookAt", v.join(","));
    } else if (a === "--probes") probes = next();
    else if (a === "--sphere-at") spheres.push([number(), number(), number()].join(","));
    else if (a === "--sphere-radius") query.set("radius", number());
    else if (a === "--vertex-values") query.set("vertexValues", "1");
    else if (a === "--debug") query.set("debug", next());
    else if (a.startsWith("-")) usage("unknown option " + a);
    else files.push(a);
  }
  if (!out) usage("-o is required");
  if (files.length < 1 || files.length > 2) usage("give BAKED.glb and LIGHT.json (LIGHT.json may be left out with --show ao)");
  for (const f of probes ? [...files, probes] : files) if (!fs.existsSync(f)) usage(f + ": no such file");
  if (spheres.length) query.set("spheres", spheres.join(";"));
  if (files.length < 2 && query.get("show") !== "ao") usage("a shaded image needs LIGHT.json");
  return { files, query, out, probes };
}

// --batch FILE: one screenshot's arguments per line (a JSON array of strings), all in one browser.
const argv = process.argv.slice(2);
const jobs =
  argv[0] === "--batch"
    ? fs.readFileSync(argv[1] || usage("--batch needs a file"), "utf8").split("\n").filter((l) => l.trim()).map((l) => parseJob(JSON.parse(l)))
    : [parseJob(argv)];
const chromium = process.env.CHROMIUM || "/usr/bin/chromium";
if (!fs.existsSync(chromium)) {
  console.error(`screenshot.mjs: ${chromium} not found (apt-get install chromium; tools/common.sh installs it)`);
  process.exit(1);
}
// SwiftShader's WebGL in headless Chromium on a machine without a GPU (ANGLE's software Vulkan backend).
const browser = await puppeteer.launch({
  executablePath: chromium,
  headless: true,
  args: ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist", "--disable-gpu-sandbox"],
});

// One screenshot in a fresh page and server; false (with the page's error and log printed) when the page failed.
async function shoot({ files, query, out, probes }) {
  const { server, url } = await startServer(files[0], files[1], 0, probes);
  const page = await browser.newPage();
  try {
    const logs = [];
    page.on("console", (m) => logs.push(m.text()));
    page.on("pageerror", (e) => logs.push(String(e)));
    await page.goto(url + "&" + query.toString(), { waitUntil: "load" });
    await page.waitForFunction(() => window.__prtbakeReady || window.__prtbakeError, { timeout: 120000 });
    const error = await page.evaluate(() => window.__prtbakeError || null);
    if (error) {
      console.error(`screenshot.mjs: ${files[0]}: ${error}\n${logs.join("\n")}`);
      return false;
    }
    const data = await page.evaluate(() => document.getElementById("image").toDataURL("image/png"));
    fs.writeFileSync(out, Buffer.from(data.split(",")[1], "base64"));
    console.log(`screenshot.mjs: ${await page.evaluate(() => document.getElementById("status").textContent)} -> ${out}`);
    return true;
  } finally {
    await page.close();
    server.close();
  }
}

let status = 0;
try {
  for (const job of jobs) if (!(await shoot(job))) status = 1;
} finally {
  await browser.close();
}
process.exit(status);

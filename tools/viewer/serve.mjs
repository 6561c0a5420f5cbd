// serve.mjs - the viewer's HTTP server on 127.0.0.1: the page (tools/viewer), three.js (its node_modules),
// and the files it shows, as /model (the baked .glb or .gltf) and /model-dir/NAME (the files of its folder: its
// lightmap textures), /light (a prtbake light file) and, with probes, /probes/NAME (PROBES.json or LIT.json and its
// buffer: the files of the manifest's folder).
//   node tools/viewer/serve.mjs BAKED.glb LIGHT.json [--probes PROBES.json] [--port N]     (tools/view.sh runs this)
import http from "node:http";
import fs from "node:fs";
import path from "node:path";
import { fileURLToPath } from "node:url";

const here = path.dirname(fileURLToPath(import.meta.url));
const types = { ".html": "text/html", ".js": "text/javascript", ".mjs": "text/javascript", ".json": "application/json",
                ".glb": "model/gltf-binary", ".gltf": "model/gltf+json", ".png": "image/png", ".bin": "application/octet-stream" };

// Starts the server; resolves to { server, url } (url: the page, without parameters).
export function startServer(model, light, port = 0, probes = null) {
  const routes = (p) => {
    if (p === "/" || p === "/index.html") return path.join(here, "index.html");
    if (p === "/model") return path.resolve(model);
    if (p === "/light") return light ? path.resolve(light) : null;
    const roots = { "/viewer/": here, "/node_modules/": path.join(here, "node_modules") };
    if (probes) roots["/probes/"] = path.dirname(path.resolve(probes));
    roots["/model-dir/"] = path.dirname(path.resolve(model)); // the files the model refers to (its lightmaps)
    for (const [prefix, root] of Object.entries(roots))
      if (p.startsWith(prefix)) {
        const f = path.resolve(root, "." + p.slice(prefix.length - 1));
        return f.startsWith(root + path.sep) ? f : null; // nothing outside its folder
      }
    return null;
  };
  const server = http.createServer((req, res) => {
    const p = decodeURIComponent(new URL(req.url, "http://x").pathname);
    const f = routes(p);
    if (!f || !fs.existsSync(f) || !fs.statSync(f).isFile()) {
      res.writeHead(404);
      res.end("not found");
      return;
    }
    const ext = p === "/model" ? path.extname(model).toLowerCase() : path.extname(f).toLowerCase();
    res.writeHead(200, { "Content-Type": types[ext] || "application/octet-stream", "Cache-Control": "no-store" });
    fs.createReadStream(f).pipe(res);
  });
  return new Promise((resolve, reject) => {
    server.on("error", reject);
    server.listen(port, "127.0.0.1", () => {
      const { port: p } = server.address();
      const ext = path.extname(model).toLowerCase();
      const probe = probes ? `&probes=/probes/${encodeURIComponent(path.basename(probes))}&probesName=${encodeURIComponent(path.basename(probes))}` : "";
      resolve({ server, url: `http://127.0.0.1:${p}/index.html?model=/model${ext === ".gltf" ? "&ext=.gltf" : ""}&light=/light${probe}` });
    });
  });
}

if (process.argv[1] && path.resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const args = process.argv.slice(2);
  const pi = args.indexOf("--port");
  const port = pi >= 0 ? Number(args.splice(pi, 2)[1]) : 8765;
  const qi = args.indexOf("--probes");
  const probes = qi >= 0 ? args.splice(qi, 2)[1] : null;
  if (args.length < 1 || !fs.existsSync(args[0]) || (args[1] && !fs.existsSync(args[1])) || (qi >= 0 && !(probes && fs.existsSync(probes)))) {
    console.error("usage: node tools/viewer/serve.mjs BAKED.glb [LIGHT.json] [--probes PROBES.json] [--port N]");
    process.exit(2);
  }
  const { url } = await startServer(args[0], args[1], port, probes);
  console.log(`prtbake viewer: ${url}&interactive=1${args[1] ? "" : "&show=ao"}`);
  console.log("(Ctrl-C stops it)");
}

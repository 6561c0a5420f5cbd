// Untrusted assets (asset_uri.h): a glTF may make prtbake read files inside its asset root only. Every way
// out (a relative "..", the same percent-encoded, an absolute path, a file: URI, a symbolic link to a file or
// to a folder; for buffers and for images) is refused by every subcommand that reads a glTF, with exit
// status 1, a message naming the file, the object, the URI and the rule, and no output; the file's bytes
// appear in nothing written. A URI into a subfolder works, and --asset-root widens the root.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "prt/gltf/asset_uri.h"
#include "prt/gltf/gltf_loader.h"
#include "prt/app/pipeline.h"
#include "test_util.h"

using nlohmann::json;
using testutil::commandLine;
using testutil::concat;
using testutil::run;

namespace {

using testutil::appendBytes;
using testutil::kExe;
const std::string kMarker = "SECRET-5f3a9c-NOT-FOR-OUTPUTS";

// One triangle's buffer (positions, normals, 3 unsigned short indices) followed by the marker, so that a
// buffer read from the wrong file would bake fine and carry the marker into the baked glTF.
std::string triangleBuffer() {
  std::string bin;
  for (float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) appendBytes(bin, v);
  for (int i = 0; i < 3; ++i)
    for (float v : {0.f, 0.f, 1.f}) appendBytes(bin, v);
  for (uint16_t i : {0, 1, 2, 0}) appendBytes(bin, i);
  return bin + kMarker;
}

// A one-triangle glTF whose buffer is `bufferUri`, and with an image `imageUri` if given.
std::string triangleGltf(const std::string& bufferUri, const std::string& imageUri = "") {
  json j = json::parse(R"({
    "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2}]}],
    "accessors": [
      {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
      {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"},
      {"bufferView": 2, "componentType": 5123, "count": 3, "type": "SCALAR"}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 36},
                    {"buffer": 0, "byteOffset": 72, "byteLength": 6}]})");
  j["buffers"] = json::array({{{"uri", bufferUri}, {"byteLength", triangleBuffer().size()}}});
  if (!imageUri.empty()) {
    j["images"] = json::array({{{"uri", imageUri}}});
    j["textures"] = json::array({{{"source", 0}}});
    j["materials"] = json::array({{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}});
    j["meshes"][0]["primitives"][0]["material"] = 0;
  }
  return j.dump(1);
}

// library/            the asset root of --asset-root tests
//   outside/secret.bin, secret.png   files no asset in assets/ may read
//   assets/           the assets' folder: good.gltf (its buffer in sub/), link.bin -> ../outside/secret.bin,
//                     linkdir -> ../outside
// plus a good bake of good.gltf (bake.json, and shard.json: shard 0/1) for render, error and merge.
struct Library {
  testutil::TempDir dir;
  std::string root, assets, outside, out;
  Library() {
    root = dir.file("library");
    assets = root + "/assets";
    outside = root + "/outside";
    out = dir.file("out");
    for (const std::string& d : {assets + "/sub", outside, out}) std::filesystem::create_directories(d);
    testutil::writeAll(outside + "/secret.bin", triangleBuffer());
    testutil::writeAll(outside + "/secret.png", "\x89PNG\r\n\x1a\n" + kMarker);
    testutil::writeAll(assets + "/sub/tri.bin", triangleBuffer().substr(0, 80) + std::string(kMarker.size(), ' '));
    testutil::writeAll(assets + "/good.gltf", triangleGltf("sub/tri.bin"));
    std::filesystem::create_symlink(outside + "/secret.bin", assets + "/link.bin");
    std::filesystem::create_directory_symlink("../outside", assets + "/linkdir");
    const std::vector<std::string> bake = {kExe, "bake", assets + "/good.gltf", "--samples", "8", "-q", "-o"};
    EXPECT_EQ(run(concat(bake, {dir.file("bake.json")})).status, 0);
    EXPECT_EQ(run(concat(bake, {dir.file("shard.json"), "--shard", "0/1"})).status, 0);
  }
  // Writes assets/NAME.gltf and returns its path.
  std::string asset(const std::string& name, const std::string& bufferUri, const std::string& imageUri = "") const {
    const std::string path = assets + "/" + name + ".gltf";
    testutil::writeAll(path, triangleGltf(bufferUri, imageUri));
    return path;
  }
  // Every command that reads the glTF `input`, each writing into out/.
  std::vector<std::vector<std::string>> commands(const std::string& input, const std::vector<std::string>& extra = {}) const {
    const std::string bake = dir.file("bake.json");
    return {
        concat({kExe, "bake", input, "-o", out + "/b.json", "--gltf", out + "/b.glb", "--samples", "8", "-q"}, extra),
        concat({kExe, "render", bake, "--scene", input, "--show", "ao", "--width", "32", "--height", "24", "-o", out + "/r.png"}, extra),
        concat({kExe, "render", bake, "--scene", input, "--show", "error", "--width", "32", "--height", "24", "-o", out + "/e.png"}, extra),
        concat({kExe, "error", bake, "--scene", input}, extra),
        concat({kExe, "merge", out + "/m.json", dir.file("shard.json"), "--gltf", out + "/m.glb", "--input", input}, extra),
    };
  }
};

// No file under dir but those in `except` holds the marker.
void expectNoMarker(const std::string& dir, const std::string& except) {
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (!e.is_symlink() && e.is_regular_file() && !prt::insideRoot(e.path().string(), except)) {
      EXPECT_EQ(testutil::readAll(e.path().string()).find(kMarker), std::string::npos) << e.path();
    }
}

}  // namespace

TEST(Trust, EveryEscapeIsRefusedByEverySubcommand) {
  Library lib;
  const std::string abs = lib.outside + "/secret.bin";
  struct Case {
    std::string name, buffer, image, message;
  };
  const std::string root = std::filesystem::canonical(lib.assets).string();
  const std::vector<Case> cases = {
      {"rel", "../outside/secret.bin", "", "buffers[0]: its uri \"../outside/secret.bin\" resolves to "},
      {"deep", "sub/../../outside/secret.bin", "", "resolves to "},
      {"pct", "%2E%2E/outside/secret.bin", "", "buffers[0]: its uri \"%2E%2E/outside/secret.bin\" resolves to "},
      {"pctslash", "..%2Foutside%2Fsecret.bin", "", "resolves to "},
      {"abs", abs, "", "buffers[0]: its uri \"" + abs + "\" is an absolute path"},
      {"pctabs", "%2F" + abs.substr(1), "", "is an absolute path"},
      {"file", "file://" + abs, "", "buffers[0]: its uri \"file://" + abs + "\" has the scheme \"file:\""},
      {"http", "http://127.0.0.1/secret.bin", "", "has the scheme \"http:\""},
      {"link", "link.bin", "", "buffers[0]: its uri \"link.bin\" passes through a symbolic link to "},
      {"linkdir", "linkdir/secret.bin", "", "passes through a symbolic link to "},
      {"home", "~/secret.bin", "", "buffers[0]: cannot open its file"},  // no shell expansion: a file named "~"
      {"imgrel", "sub/tri.bin", "../outside/secret.png", "images[0]: its uri \"../outside/secret.png\" resolves to "},
      {"imgpct", "sub/tri.bin", "..%2Foutside/secret.png", "images[0]: its uri \"..%2Foutside/secret.png\" resolves to "},
      {"imgabs", "sub/tri.bin", lib.outside + "/secret.png", "images[0]: its uri \"" + lib.outside + "/secret.png\" is an absolute path"},
      {"imgfile", "sub/tri.bin", "file://" + lib.outside + "/secret.png", "images[0]: its uri \"file://"},
      {"imglink", "sub/tri.bin", "linkdir/secret.png", "images[0]: its uri \"linkdir/secret.png\" passes through a symbolic link to "},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string input = lib.asset(c.name, c.buffer, c.image);
    for (const std::vector<std::string>& cmd : lib.commands(input)) {
      const auto r = run(cmd);
      EXPECT_EQ(r.status, 1) << commandLine(cmd) << "\n" << r.output;
      EXPECT_NE(r.output.find("prtbake: error: " + input + ": "), std::string::npos) << commandLine(cmd) << "\n" << r.output;
      EXPECT_NE(r.output.find(c.message), std::string::npos) << commandLine(cmd) << "\n" << r.output;
      if (c.message.find("resolves to") != std::string::npos || c.message.find("symbolic link") != std::string::npos) {
        EXPECT_NE(r.output.find("outside the asset root " + root), std::string::npos) << r.output;
      }
      EXPECT_TRUE(std::filesystem::is_empty(lib.out)) << commandLine(cmd);
    }
    // The library call says the same.
    prt::Scene scene;
    std::string error;
    EXPECT_FALSE(prt::loadGltf(input, prt::LoadOptions(), &scene, &error));
    EXPECT_NE(error.find(c.message), std::string::npos) << error;
  }
  expectNoMarker(lib.dir.path.string(), lib.outside);
}

TEST(Trust, SubfoldersAndTheAssetRootWork) {
  Library lib;
  // A URI into a subfolder, plain or percent-encoded, and a "." segment.
  for (const char* uri : {"sub/tri.bin", "sub%2Ftri.bin", "./sub/../sub/tri.bin"}) {
    const std::string input = lib.asset("ok", uri);
    for (const std::vector<std::string>& cmd : lib.commands(input)) EXPECT_EQ(run(cmd).status, 0) << commandLine(cmd);
    std::filesystem::remove_all(lib.out);
    std::filesystem::create_directory(lib.out);
  }
  // --asset-root library/ lets assets/ read ../outside: the baked glTF then holds those bytes, as asked.
  const std::string input = lib.asset("wide", "../outside/secret.bin", "linkdir/secret.png");
  for (const std::vector<std::string>& cmd : lib.commands(input, {"--asset-root", lib.root})) {
    const auto r = run(cmd);
    EXPECT_EQ(r.status, 0) << commandLine(cmd) << "\n" << r.output;
  }
  EXPECT_NE(testutil::readAll(lib.out + "/b.glb").find(kMarker), std::string::npos);
  EXPECT_NE(testutil::readAll(lib.out + "/m.glb").find(kMarker), std::string::npos);
  std::filesystem::remove_all(lib.out);
  std::filesystem::create_directory(lib.out);
  // An asset root that does not hold the glTF, or does not exist, is refused (exit 1) before anything is read.
  for (const auto& [root, message] : std::vector<std::pair<std::string, std::string>>{
           {lib.outside, "the glTF file is not inside the asset root " + lib.outside},
           {lib.dir.file("none"), "the asset root " + lib.dir.file("none") + " (--asset-root) is not an existing directory"}}) {
    for (const std::vector<std::string>& cmd : lib.commands(input, {"--asset-root", root})) {
      const auto r = run(cmd);
      EXPECT_EQ(r.status, 1) << commandLine(cmd) << "\n" << r.output;
      EXPECT_NE(r.output.find(message), std::string::npos) << commandLine(cmd) << "\n" << r.output;
    }
  }
  EXPECT_TRUE(std::filesystem::is_empty(lib.out));
  // The pipeline's option is the CLI's.
  prt::PipelineOptions o;
  o.input = input;
  o.output = lib.out + "/p.json";
  o.settings.samples = 4;
  EXPECT_FALSE(prt::runBakePipeline(o).ok);
  o.assetRoot = lib.root;
  EXPECT_TRUE(prt::runBakePipeline(o).ok);
}

TEST(Trust, TheRuleItself) {
  // Whole path components: /a/bc is not inside /a/b.
  EXPECT_TRUE(prt::insideRoot("/a/b", "/a/b"));
  EXPECT_TRUE(prt::insideRoot("/a/b/c", "/a/b"));
  EXPECT_FALSE(prt::insideRoot("/a/bc", "/a/b"));
  EXPECT_FALSE(prt::insideRoot("/a", "/a/b"));
  EXPECT_TRUE(prt::insideRoot("/x/y", "/"));
  // RFC 3986 percent-decoding: '+' is a plus, %2B too, %20 a space; malformed escapes and NUL are refused.
  EXPECT_EQ(prt::percentDecode("a+b%2Bc%20d%2e%2E"), "a+b+c d..");
  EXPECT_TRUE(prt::badPercentEscape("a%zz"));
  EXPECT_TRUE(prt::badPercentEscape("a%2"));
  EXPECT_TRUE(prt::badPercentEscape("a%00b"));
  EXPECT_FALSE(prt::badPercentEscape("a%41"));
  // Schemes (RFC 3986 3.1), a Windows drive letter among them; a colon after a '/' is part of a path.
  testutil::TempDir dir;
  const std::string base = std::filesystem::canonical(dir.path).string();
  std::string path, problem;
  for (const char* uri : {"file:x.bin", "HTTPS://h/x", "c:x.bin", "C:/x.bin", "a+b.c-d:x", "data:x"}) {
    EXPECT_FALSE(prt::assetFile(uri, base, base, &path, &problem)) << uri;
    EXPECT_NE(problem.find("has the scheme"), std::string::npos) << problem;
  }
  for (const char* uri : {"./c:x.bin", "sub/a:b.bin", "1a:x.bin", "%41:x"}) {
    EXPECT_TRUE(prt::assetFile(uri, base, base, &path, &problem)) << uri << ": " << problem;
  }
  EXPECT_FALSE(prt::assetFile(std::string("x\0/../../../etc/passwd", 22), base, base, &path, &problem));
  EXPECT_NE(problem.find("holds a NUL character"), std::string::npos) << problem;
  EXPECT_TRUE(prt::assetFile("%41:x", base, base, &path, &problem));
  EXPECT_EQ(path, base + "/A:x");
  // A missing file inside the root resolves (its reader says it is missing); ".." through a missing folder
  // is resolved lexically, as the kernel would refuse it anyway.
  EXPECT_TRUE(prt::assetFile("none/x.bin", base, base, &path, &problem));
  EXPECT_EQ(path, base + "/none/x.bin");
  EXPECT_FALSE(prt::assetFile("none/../../x.bin", base, base, &path, &problem));
}

// The CLI end to end: every bundled asset, determinism of the files, and bad input.
#include <gtest/gtest.h>

#include <array>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <tuple>

#include "prt/files/output.h"
#include "test_util.h"

using testutil::commandLine;
using testutil::concat;
using testutil::run;

namespace {
using testutil::kAssets;
using testutil::kExe;

std::vector<std::string> bundledAssets() { return testutil::gltfFilesIn(kAssets); }

// Files in dir other than those named.
std::vector<std::string> strayFiles(const std::string& dir, const std::set<std::string>& expected) {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (!expected.count(e.path().filename().string())) out.push_back(e.path().filename().string());
  return out;
}
}  // namespace

TEST(Cli, VersionAndHelp) {
  auto v = run({kExe, "--version"});
  EXPECT_EQ(v.status, 0);
  EXPECT_NE(v.output.find("prtbake " PRTBAKE_VERSION), std::string::npos);
  auto h = run({kExe, "--help"});
  EXPECT_EQ(h.status, 0);
  for (const char* sub : {"bake", "compare", "info", "merge", "light", "sky", "render", "error"})  // the listed subcommands
    EXPECT_NE(h.output.find("\n  " + std::string(sub) + " "), std::string::npos) << sub << "\n" << h.output;
  auto bh = run({kExe, "bake", "--help"});
  EXPECT_EQ(bh.status, 0);
  for (const char* opt : {"--bands", "--samples", "--projection", "--frame", "--seed", "--threads", "--scene", "--quiet"})
    EXPECT_NE(bh.output.find(opt), std::string::npos) << opt;
  // No subcommand, no input: the command line (2), naming what is missing.
  const auto none = run({kExe});
  EXPECT_EQ(none.status, 2) << none.output;
  EXPECT_NE(none.output.find("prtbake: error: A subcommand is required"), std::string::npos) << none.output;
  const auto noInput = run({kExe, "bake"});
  EXPECT_EQ(noInput.status, 2) << noInput.output;
  EXPECT_NE(noInput.output.find("prtbake: error: input is required"), std::string::npos) << noInput.output;
  // A bad option on an input that exists: 2, the message naming the option and its value, nothing written.
  // The same options with a good value on a missing input: 1, naming the file.
  testutil::TempDir dir;
  const std::string box = kAssets + "/box_room.glb";
  for (const auto& [option, bad, good] :
       std::vector<std::array<std::string, 3>>{{"--bands", "9", "3"}, {"--projection", "fancy", "standard"}}) {
    const auto r = run({kExe, "bake", box, "-o", dir.file("o.json"), "--samples", "4", option, bad});
    EXPECT_EQ(r.status, 2) << option << "\n" << r.output;
    EXPECT_NE(r.output.find("prtbake: error: " + option + ": "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(bad), std::string::npos) << r.output;
    EXPECT_TRUE(testutil::fileNames(dir.path.string()).empty()) << option;
    const auto missing = run({kExe, "bake", dir.file("x.glb"), "-o", dir.file("o.json"), "--samples", "4", option, good});
    EXPECT_EQ(missing.status, 1) << option << "\n" << missing.output;
    EXPECT_NE(missing.output.find("prtbake: error: " + dir.file("x.glb") + ": cannot open"), std::string::npos) << missing.output;
    EXPECT_TRUE(testutil::fileNames(dir.path.string()).empty()) << option;
  }
}

// testutil::run has no shell in between: each argument reaches the command as written (a quote, "$", ";", a
// backquote or a space in a file name meant something to the shell before); and its options.
TEST(Cli, RunPassesEachArgumentAsWritten) {
  testutil::TempDir dir;
  const std::string name = dir.file("it's $HOME; `x` \\ \"y\" *.glb");
  const auto r = run({kExe, "bake", name, "-o", dir.file("o.json"), "--samples", "4"});
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find(name + ": cannot open"), std::string::npos) << r.output;
  EXPECT_TRUE(testutil::fileNames(dir.path.string()).empty());
  testutil::RunOptions o;
  o.cwd = dir.path.string();
  o.env = {"PRT_RUN_TEST=a'b c"};
  EXPECT_EQ(run({"pwd"}, o).output, std::filesystem::canonical(dir.path).string() + "\n");
  EXPECT_NE(run({"env"}, o).output.find("PRT_RUN_TEST=a'b c\n"), std::string::npos);
  const auto cat = run({"cat"});  // stdin is /dev/null
  EXPECT_EQ(cat.status, 0);
  EXPECT_EQ(cat.output, "");
  const auto ls = run({"ls", dir.file("none")});
  EXPECT_EQ(ls.status, 2);
  EXPECT_NE(ls.output.find("No such file"), std::string::npos) << ls.output;  // stderr is captured
  o.discardStderr = true;
  EXPECT_EQ(run({"ls", dir.file("none")}, o).output, "");
  const auto none = run({"prtbake-no-such-program"});
  EXPECT_EQ(none.status, -1);
  EXPECT_NE(none.output.find("not found in PATH"), std::string::npos) << none.output;
}

TEST(Cli, BakesEveryBundledAsset) {
  const auto assets = bundledAssets();
  ASSERT_GE(assets.size(), 3u);
  for (const std::string& a : assets) {
    testutil::TempDir dir;
    const std::string out = dir.file("out.json");
    auto r = run({kExe, "bake", a, "-o", out, "--samples", "64", "--bands", "3"});
    ASSERT_EQ(r.status, 0) << a << "\n" << r.output;
    EXPECT_NE(r.output.find("Mrays/s"), std::string::npos) << r.output;  // the summary line
    prt::StoredBake files;
    std::string error;
    ASSERT_TRUE(prt::readBake(out, &files, &error)) << error;
    EXPECT_EQ(files.result.bands, 3);
    EXPECT_EQ(files.result.coefficientCount, 9);
    EXPECT_STREQ(prt::toString(files.settings.projection), "optimal");
    EXPECT_STREQ(prt::toString(files.settings.frame), "mesh");
    EXPECT_EQ(files.settings.samples, 64);
    EXPECT_EQ(files.result.rays, uint64_t(files.result.vertices) * 64);
    EXPECT_GT(files.result.vertices, 0u);
    EXPECT_EQ(files.result.coefficients.size(), files.result.vertices * 9);
    for (float c : files.result.coefficients) ASSERT_TRUE(std::isfinite(c));
    EXPECT_TRUE(strayFiles(dir.path.string(), {"out.json", "out.bin"}).empty());
    // --quiet prints nothing on success.
    auto q = run({kExe, "bake", a, "-o", out, "--samples", "16", "--quiet"});
    EXPECT_EQ(q.status, 0);
    EXPECT_EQ(q.output, "");
  }
}

TEST(Cli, ManifestFieldsAndByteIdenticalAcrossThreads) {
  testutil::TempDir dir;
  const std::string in = kAssets + "/box_room.glb";
  const std::vector<std::string> base = {kExe,           "bake",     in,        "--samples", "128",    "--bands", "4",
                                         "--projection", "standard", "--frame", "world",     "--seed", "7",       "-q"};
  ASSERT_EQ(run(concat(base, {"--threads", "1", "-o", dir.file("a.json")})).status, 0);
  ASSERT_EQ(run(concat(base, {"--threads", "2", "-o", dir.file("b.json")})).status, 0);
  EXPECT_EQ(testutil::readAll(dir.file("a.bin")), testutil::readAll(dir.file("b.bin")));
  auto ja = nlohmann::json::parse(testutil::readAll(dir.file("a.json")));
  auto jb = nlohmann::json::parse(testutil::readAll(dir.file("b.json")));
  ja["stats"].erase("seconds");
  jb["stats"].erase("seconds");
  ja["buffer"].erase("uri");
  jb["buffer"].erase("uri");
  EXPECT_EQ(ja, jb);
  // The documented fields.
  EXPECT_EQ(ja["format"], "prtbake-transfer");
  EXPECT_EQ(ja["version"], 1);
  EXPECT_EQ(ja["generator"], "prtbake " PRTBAKE_VERSION);
  EXPECT_EQ(ja["input"], "box_room.glb");
  EXPECT_EQ(ja["basis"]["type"], "real-sh");
  EXPECT_EQ(ja["basis"]["phase"], "condon-shortley");
  EXPECT_EQ(ja["basis"]["index"], "l*(l+1)+m");
  EXPECT_EQ(ja["bands"], 4);
  EXPECT_EQ(ja["coefficients"], 16);
  EXPECT_EQ(ja["channels"], 1);
  EXPECT_EQ(ja["quantity"], "shadowed-diffuse-transfer");
  EXPECT_EQ(ja["projection"], "standard");
  EXPECT_EQ(ja["frame"], "world");
  EXPECT_EQ(ja["samples"], 128);
  EXPECT_EQ(ja["seed"], 7);
  EXPECT_EQ(ja["buffer"]["componentType"], "float32");
  EXPECT_EQ(ja["buffer"]["layout"], "vertex-major: [vertex][channel][coefficient], little-endian");
  const auto nodes = ja["instances"];
  ASSERT_EQ(nodes.size(), 2u);
  EXPECT_EQ(nodes[1]["firstVertex"], nodes[0]["vertexCount"]);
  EXPECT_EQ(ja["buffer"]["byteLength"], ja["stats"]["vertices"].get<size_t>() * 16 * 4);
  EXPECT_EQ(nlohmann::json::parse(testutil::readAll(dir.file("a.json")))["buffer"]["uri"], "a.bin");
}

namespace {
// Runs a bake of an input that cannot be used, with good options, that must fail as such: exit status 1, one
// message naming the file and `mention`, nothing new written, and an existing output left as it was.
void expectCleanFailure(const std::string& input, const std::string& mention) {
  testutil::TempDir dir;
  const std::string out = dir.file("out.json");
  testutil::writeAll(out, "previous manifest");
  testutil::writeAll(dir.file("out.bin"), "previous buffer");
  auto r = run({kExe, "bake", input, "-o", out, "--samples", "16"});
  EXPECT_EQ(r.status, 1) << input << "\n" << r.output;
  EXPECT_NE(r.output.find("prtbake: error: " + input + ": "), std::string::npos) << "message must name the file: " << r.output;
  EXPECT_NE(r.output.find(mention), std::string::npos) << r.output;
  EXPECT_EQ(testutil::readAll(out), "previous manifest");
  EXPECT_EQ(testutil::readAll(dir.file("out.bin")), "previous buffer");
  EXPECT_TRUE(strayFiles(dir.path.string(), {"out.json", "out.bin"}).empty());
  // And with no previous output, nothing at all is left behind.
  testutil::TempDir empty;
  auto r2 = run({kExe, "bake", input, "-o", empty.file("o.json"), "--samples", "16"});
  EXPECT_EQ(r2.status, 1) << r2.output;
  EXPECT_NE(r2.output.find("prtbake: error: " + input + ": "), std::string::npos) << r2.output;
  EXPECT_TRUE(strayFiles(empty.path.string(), {}).empty());
}
}  // namespace

TEST(Cli, BadInputFailsCleanly) {
  testutil::TempDir dir;
  expectCleanFailure(dir.file("missing.glb"), "cannot open");

  const std::string text = dir.file("notes.gltf");
  testutil::writeAll(text, "these are not the droids you are looking for\n");
  expectCleanFailure(text, "not a glTF");

  const std::string full = testutil::readAll(kAssets + "/sphere_on_plane.glb");
  const std::string truncated = dir.file("truncated.glb");
  testutil::writeAll(truncated, full.substr(0, full.size() / 2));
  expectCleanFailure(truncated, "truncated");

  const std::string badJson = dir.file("broken.gltf");
  testutil::writeAll(badJson, "{\"asset\": {\"version\": \"2.0\"}, \"meshes\": [");
  expectCleanFailure(badJson, "broken.gltf");
}

TEST(Cli, UnwritableOutputFails) {
  // A good input and good options: the output alone fails (1), named, before the bake.
  auto r = run({kExe, "bake", kAssets + "/torus_knot.glb", "-o", "/nonexistent-dir/out.json", "--samples", "4"});
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("prtbake: error: /nonexistent-dir/out.json: cannot write into the folder /nonexistent-dir/"), std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("Mrays/s"), std::string::npos) << r.output;  // no bake ran
}

// Option values are checked as the user wrote them: decimal integers only (CLI11 alone reads "010" as octal
// 8 and wraps "-1" into an unsigned option's 2^64 - 1), finite decimal numbers (strtod also reads nan, inf
// and hex), and combinations that would be ignored are refused. Every such command line exits 2, naming the
// option, before anything is read or written (several of these exited 1, or named the output file instead).
TEST(Cli, OptionValuesAreCheckedAsWritten) {
  testutil::TempDir dir;
  const std::string box = kAssets + "/box_room.glb";
  const std::vector<std::string> bake = {kExe, "bake", box, "-o", dir.file("o.json"), "--samples", "4", "-q"};
  const std::vector<std::string> sky = {kExe, "sky", "-o", dir.file("s.exr")};
  const std::vector<std::string> render = {kExe, "render", dir.file("o.json"), "--scene", box, "--show", "ao", "-o", dir.file("r.png")};
  const std::vector<std::string> bakeNoOut = {kExe, "bake", box, "--samples", "4", "-q"};
  const std::vector<std::string> renderNoOut = {kExe, "render", dir.file("o.json"), "--scene", box, "--show", "ao"};
  const std::vector<std::string> error = {kExe, "error", dir.file("o.json"), "--scene", box};
  const std::vector<std::pair<std::vector<std::string>, std::string>> bad = {
      {concat(bake, {"--seed", "-1"}), "--seed: not a non-negative decimal integer: -1"},
      {concat(bake, {"--seed", "18446744073709551616"}), "--seed: over 2^64 - 1"},
      {concat(bake, {"--max-vertices", "-1"}), "--max-vertices: not a non-negative decimal integer"},
      {concat(bake, {"--samples", "0100"}), "--samples: a decimal integer has no leading zeros: 0100"},
      {concat(bake, {"--bands", "0x3"}), "--bands: not a decimal integer"},
      {concat(bake, {"--scene", "-2"}), "--scene: Value -2 not in range -1 to 2147483647"},
      {concat(bake, {"--threads", "99999999999"}), "--threads: Value 99999999999 not in range 0 to 2147483647"},
      {concat(bake, {"--origin-offset", "nan"}), "--origin-offset: not a finite decimal number >= 0"},
      {concat(bake, {"--origin-offset", "0x10"}), "--origin-offset: not a finite decimal number >= 0: 0x10"},
      {concat(bake, {"--regularization", "1e999"}), "--regularization: not a finite decimal number >= 0"},
      {concat(bake, {"--regularization", "0.01", "--projection", "standard"}), "--regularization applies to the optimal projection only"},
      {concat(bake, {"--gltf", ""}), "--gltf: empty file name"},
      {concat(bake, {"--gltf", dir.file("copy.txt")}), "copy.txt: the baked glTF's name must end in .glb or .gltf"},
      {concat(bake, {"--gltf", dir.file("copy.glb"), "--shard", "0/2"}), "a baked glTF needs the whole bake"},
      {concat(bake, {"--shard", "abc"}), "--shard abc: expected I/N"},
      {concat(bake, {"--shard", "3/2"}), "--shard 3/2: expected I/N"},
      {concat(bake, {"--shard", "01/2"}), "--shard 01/2: expected I/N"},
      {concat(bake, {"--shard", ""}), "--shard : expected I/N"},
      {concat(sky, {"--sun-radiance", "1e39"}), "--sun-radiance must be in [0, 1e30]"},
      {concat(sky, {"--sun-elevation", "nan"}), "--sun-elevation: not a finite decimal number: nan"},
      {concat(sky, {"--sun-elevation", "91"}), "--sun-elevation must be in [-90, 90] degrees"},
      {concat(sky, {"--width", "2"}), "--width and --height must be 4x2 to 16384x8192"},
      // An 8-bit sky clipped the radiance at 1 (light of it gave L00 1.26 instead of 1.80).
      {{kExe, "sky", "-o", dir.file("s.png")}, "s.png: the sky is linear radiance: write it as .exr or .hdr"},
      {concat(render, {"--fov", "nan"}), "--fov: not a finite decimal number: nan"},
      {concat(render, {"--fov", "170"}), "--fov must be in (1, 170) degrees"},
      {concat(render, {"--albedo", "1.5"}), "--albedo must be at most 1"},
      {concat(render, {"--exposure", "inf"}), "--exposure: not a finite decimal number: inf"},
      {concat(render, {"--error-scale", "-1"}), "--error-scale: not a finite decimal number >= 0"},
      {concat(render, {"--look-at", "0", "0", "5", "0", "0", "nan"}), "--look-at: not a finite decimal number: nan"},
      {concat(render, {"--supersampling", "9"}), "--supersampling must be 1 to 8"},
      {concat(error, {"--lambda", "nan"}), "--lambda: not a finite decimal number >= 0: nan"},
      {concat(error, {"--lambda", "inf"}), "--lambda: not a finite decimal number >= 0: inf"},
      {concat(error, {"--threads", "-1"}), "--threads: not a non-negative decimal integer: -1"},
      // Names: empty, two outputs in one file, an output that is an input named on the command line, an
      // image format render cannot write, a shaded render without a light, a camera without a direction.
      {concat(bakeNoOut, {"-o", ""}), "-o: empty file name"},
      {concat(bakeNoOut, {"-o", dir.file("same.glb"), "--gltf", dir.file("same.glb")}),
       "same.glb: two outputs would be written to this one file"},
      {{kExe, "bake", dir.file("in.glb"), "-o", dir.file("in.glb"), "-q"}, "in.glb: is one of the files this command reads"},
      {{kExe, "light", dir.file("env.hdr"), "-o", ""}, "-o: empty file name"},
      {{kExe, "light", dir.file("env.hdr"), "-o", dir.file("env.hdr")}, "env.hdr: is one of the files this command reads"},
      {{kExe, "render", dir.file("o.json"), "--scene", box, "-o", dir.file("r.png")}, "shaded rendering needs --light LIGHT.json"},
      {concat(render, {"--look-at", "1", "1", "1", "1", "1", "1"}), "--look-at: the eye and the target coincide"},
      {concat(renderNoOut, {"-o", dir.file("r.txt")}),
       "r.txt: the image must be .png, .jpg, .bmp or .tga (tone-mapped) or .exr or .hdr (linear)"},
  };
  // The inputs named above exist (their content is never read: the command line is refused first).
  testutil::writeAll(dir.file("in.glb"), testutil::readAll(kAssets + "/box_room.glb"));
  testutil::writeAll(dir.file("env.hdr"), "not read");
  for (const auto& [cmd, message] : bad) {
    const auto r = run(cmd);
    EXPECT_EQ(r.status, 2) << commandLine(cmd);
    EXPECT_NE(r.output.find("prtbake: error: "), std::string::npos) << commandLine(cmd) << "\n" << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << commandLine(cmd) << "\n" << r.output;
    EXPECT_LT(r.output.size(), 2000u) << commandLine(cmd) << "\n" << r.output;  // no 300-digit ranges
  }
  EXPECT_TRUE(strayFiles(dir.path.string(), {"in.glb", "env.hdr"}).empty());
  EXPECT_EQ(testutil::readAll(dir.file("in.glb")), testutil::readAll(kAssets + "/box_room.glb"));
  EXPECT_EQ(testutil::readAll(dir.file("env.hdr")), "not read");
  EXPECT_FALSE(std::filesystem::exists(dir.file("o.json")));
  ASSERT_EQ(run(concat(bake, {"--seed", "18446744073709551615"})).status, 0);  // the largest seed is fine
  // Usage errors exit 2 (compare's "bad input"), not CLI11's own codes (105-114).
  for (const std::vector<std::string>& t : std::vector<std::vector<std::string>>{
           {"--rms", "nan"}, {"--max-abs", "inf"}, {"--worst", "-2"}, {"--no-such-option"}, {"--format", "xml"}}) {
    const auto r = run(concat({kExe, "compare", dir.file("o.json"), dir.file("o.json")}, t));
    EXPECT_EQ(r.status, 2) << commandLine(t);
    EXPECT_NE(r.output.find(t[0]), std::string::npos) << commandLine(t) << "\n" << r.output;
  }
  const auto m = run({kExe, "merge", dir.file("m.json"), dir.file("o.json"), "--input", "x.glb"});
  EXPECT_EQ(m.status, 2);
  EXPECT_NE(m.output.find("--input x.glb: only used with --gltf"), std::string::npos) << m.output;
  const auto e = run({kExe, "merge", dir.file("m.json"), dir.file("o.json"), "--gltf", "", "--input", "x.glb"});
  EXPECT_EQ(e.status, 2);
  EXPECT_NE(e.output.find("--gltf: empty file name"), std::string::npos) << e.output;
  EXPECT_EQ(run({kExe, "--help"}).status, 0);
  EXPECT_EQ(run({kExe, "bake", "--help"}).status, 0);
}

// The README's exit-status table, subcommand by subcommand: 0 on success (compare: within tolerance); 1 for
// input that cannot be used (here: a file that does not exist) or an output that cannot be written (here:
// into a folder that does not exist); 2 for a command line that does not parse or a value out of range.
TEST(Cli, ExitStatusTable) {
  testutil::TempDir dir;
  const std::string box = kAssets + "/box_room.glb", none = dir.file("none.json");
  const std::string bake = dir.file("b.json"), shard = dir.file("s.json"), gone = dir.file("gone/"), light = dir.file("l.json");
  ASSERT_EQ(run({kExe, "bake", box, "--samples", "8", "-q", "-o", bake}).status, 0);
  ASSERT_EQ(run({kExe, "bake", box, "--samples", "8", "-q", "--shard", "0/1", "-o", shard}).status, 0);
  ASSERT_EQ(run({kExe, "sky", "--width", "64", "--height", "32", "-o", dir.file("sky.exr")}).status, 0);
  using Args = std::vector<std::string>;  // a command line after "prtbake"; empty: none of this kind
  // Each failure is of one kind only (a missing input with good options and a writable output, ...), and its
  // message names it: the missing input, the output in the missing folder, `badOption` (what the command line
  // gets wrong).
  struct Row {
    std::string name;
    Args ok, badInput, badOutput, badCommandLine;
    std::string badOption;
  };
  const Args render = {"render", bake, "--scene", box, "--show", "ao", "--width", "32", "--height", "24"};
  const std::vector<Row> rows = {
      {"bake",
       {"bake", box, "--samples", "8", "-q", "-o", dir.file("b2.json")},
       {"bake", none, "-q", "-o", dir.file("b3.json")},
       {"bake", box, "--samples", "8", "-q", "-o", gone + "b.json"},
       {"bake", box, "--bands", "0", "-o", dir.file("b4.json")},
       "--bands"},
      {"render",
       concat(render, {"-o", dir.file("r.png")}),
       {"render", none, "--scene", box, "--show", "ao", "-o", dir.file("r2.png")},
       concat(render, {"-o", gone + "r.png"}),
       concat(render, {"--width", "x", "-o", dir.file("r3.png")}),
       "--width"},
      {"error",
       {"error", bake, "--scene", box},
       {"error", none, "--scene", box},
       {},
       {"error", bake, "--scene", box, "--lambda", "nan"},
       "--lambda"},
      {"sky",
       {"sky", "--width", "64", "--height", "32", "-o", dir.file("s2.exr")},
       {},
       {"sky", "-o", gone + "s.exr"},
       {"sky", "--width", "-1", "-o", "x.exr"},
       "--width"},
      {"light",
       {"light", dir.file("sky.exr"), "-o", light},
       {"light", dir.file("none.exr"), "-o", dir.file("l2.json")},
       {"light", dir.file("sky.exr"), "-o", gone + "l.json"},
       {"light", dir.file("sky.exr"), "--bands", "0", "-o", "l3.json"},
       "--bands"},
      {"compare", {"compare", bake, bake}, {"compare", bake, none}, {}, {"compare", bake, bake, "--rms", "nan"}, "--rms"},
      {"info", {"info", bake}, {"info", none}, {}, {"info"}, "manifest is required"},
      {"merge",
       {"merge", dir.file("m.json"), shard},
       {"merge", dir.file("m2.json"), none},
       {"merge", gone + "m.json", shard},
       {"merge", dir.file("m3.json")},
       "shards is required"},
      {"shade",
       {"shade", bake, "--scene", box, "--light", light, "-o", dir.file("lit.json")},
       {"shade", none, "--scene", box, "--light", light, "-o", dir.file("lit2.json")},
       {"shade", bake, "--scene", box, "--light", light, "-o", gone + "lit.json"},
       {"shade", bake, "--scene", box, "-o", dir.file("lit3.json")},
       "--light is required"},
  };
  // The argument of args under `folder` (the missing input, the output in the missing folder).
  const auto argumentIn = [](const Args& args, const std::string& folder) {
    for (const std::string& a : args)
      if (a.rfind(folder, 0) == 0) return a;
    return std::string("(no argument in ") + folder + ")";
  };
  testutil::RunOptions inDir;  // a relative output name is written (if it ever were) where it is seen below
  inDir.cwd = dir.path.string();
  for (const Row& row : rows) {
    SCOPED_TRACE(row.name);
    for (const auto& [args, status, named] : std::vector<std::tuple<Args, int, std::string>>{
             {row.ok, 0, ""},
             {row.badInput, 1, argumentIn(row.badInput, dir.file("none")) + ": "},
             {row.badOutput, 1, argumentIn(row.badOutput, gone) + ": cannot write into the folder"},
             {row.badCommandLine, 2, row.badOption}}) {
      if (args.empty()) continue;  // the subcommand reads no file, or writes none
      const auto r = run(concat({kExe}, args), inDir);
      EXPECT_EQ(r.status, status) << commandLine(args) << "\n" << r.output;
      if (status != 0) {
        EXPECT_NE(r.output.find("prtbake: error: " + named), std::string::npos) << commandLine(args) << "\n" << r.output;
      }
    }
  }
  // The failures wrote nothing: only the successes' outputs are new.
  EXPECT_EQ(testutil::fileNames(dir.path.string()),
            (std::set<std::string>{"b.json", "b.bin", "s.json", "s.bin", "sky.exr", "b2.json", "b2.bin", "r.png", "s2.exr", "l.json",
                                   "m.json", "m.bin", "lit.json", "lit.bin"}));
  // compare outside its tolerance, and of bakes that cannot be compared: 1.
  ASSERT_EQ(run({kExe, "bake", box, "--samples", "8", "-q", "--seed", "3", "-o", dir.file("seed.json")}).status, 0);
  ASSERT_EQ(run({kExe, "bake", box, "--samples", "8", "-q", "--bands", "2", "-o", dir.file("b2b.json")}).status, 0);
  EXPECT_EQ(run({kExe, "compare", bake, dir.file("seed.json")}).status, 1);
  EXPECT_EQ(run({kExe, "compare", bake, dir.file("b2b.json")}).status, 1);
  EXPECT_FALSE(std::filesystem::exists(gone));
}

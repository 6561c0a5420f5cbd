// The small helpers every layer shares (scene/paths.h, scene/input_file.h): a path's parts, printf into a
// string, the size-limited read of an input file.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <string>

#include "prt/scene/input_file.h"
#include "prt/scene/paths.h"
#include "test_util.h"

TEST(Paths, FileNameAndFolder) {
  EXPECT_EQ(prt::fileName("out/a.json"), "a.json");
  EXPECT_EQ(prt::fileName("/x/y/a.json"), "a.json");
  EXPECT_EQ(prt::fileName("a.json"), "a.json");
  EXPECT_EQ(prt::fileName("out/"), "");
  EXPECT_EQ(prt::fileName(""), "");
  EXPECT_EQ(prt::folderOf("out/a.json"), "out/");
  EXPECT_EQ(prt::folderOf("/x/y/a.json"), "/x/y/");
  EXPECT_EQ(prt::folderOf("/a.json"), "/");
  EXPECT_EQ(prt::folderOf("a.json"), "");
  EXPECT_EQ(prt::folderOf(""), "");
  // The two parts make the path again.
  for (const std::string p : {"out/a.json", "a.json", "/a", "x/y/", "a b/c d.glb"}) EXPECT_EQ(prt::folderOf(p) + prt::fileName(p), p);
}

TEST(Paths, Formatted) {
  EXPECT_EQ(prt::formatted("%g", 0.5), "0.5");
  EXPECT_EQ(prt::formatted("(%.6g, %.6g)", 1.0 / 3.0, 2e20), "(0.333333, 2e+20)");
  EXPECT_EQ(prt::formatted("%016llx", 0xabcull), "0000000000000abc");
  EXPECT_EQ(prt::formatted("%s", ""), "");
  // Longer than any fixed buffer.
  const std::string long1000(1000, 'x');
  EXPECT_EQ(prt::formatted("<%s>", long1000.c_str()), "<" + long1000 + ">");
}

TEST(Paths, ReadInputFile) {
  testutil::TempDir dir;
  const std::string bytes("a\0b\nc", 5);
  testutil::writeAll(dir.file("f.bin"), bytes);
  std::string data, error;
  ASSERT_TRUE(prt::readInputFile(dir.file("f.bin"), "a test file", 5, &data, &error)) << error;
  EXPECT_EQ(data, bytes);
  EXPECT_TRUE(error.empty());
  testutil::writeAll(dir.file("empty"), "");
  ASSERT_TRUE(prt::readInputFile(dir.file("empty"), "a test file", 0, &data, &error)) << error;
  EXPECT_EQ(data, "");
  EXPECT_FALSE(prt::readInputFile(dir.file("f.bin"), "a test file", 4, &data, &error));
  EXPECT_EQ(error, dir.file("f.bin") + ": the file is 5 bytes, over the limit of 4");
  EXPECT_FALSE(prt::readInputFile(dir.file("none"), "a test file", 100, &data, &error));
  EXPECT_EQ(error, dir.file("none") + ": cannot open the file");
  EXPECT_FALSE(prt::readInputFile(dir.path.string(), "a test file", 100, &data, &error));
  EXPECT_EQ(error, dir.path.string() + ": is a directory, not a test file");
  ASSERT_EQ(mkfifo(dir.file("fifo").c_str(), 0600), 0);  // would block an open for ever
  EXPECT_FALSE(prt::readInputFile(dir.file("fifo"), "a test file", 100, &data, &error));
  EXPECT_EQ(error, dir.file("fifo") + ": not a regular file");
}

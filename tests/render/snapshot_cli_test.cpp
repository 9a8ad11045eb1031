// SPDX-License-Identifier: MIT
// `vkskin snapshot` as a user runs it: same command -> same bytes, a PNG of the requested size,
// and the error cases (one SPEC 8 line, no file left behind).
#include "app/cli.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>

namespace vkskin::cli_test {
namespace {

// Width and height from the PNG's IHDR chunk (big-endian, bytes 16..23).
std::pair<uint32_t, uint32_t> png_size(const std::string& png) {
  auto be32 = [&](size_t at) {
    return uint32_t(uint8_t(png[at])) << 24 | uint32_t(uint8_t(png[at + 1])) << 16 |
           uint32_t(uint8_t(png[at + 2])) << 8 | uint32_t(uint8_t(png[at + 3]));
  };
  if (png.size() < 24 || png.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0 || png.compare(12, 4, "IHDR") != 0) return {0, 0};
  return {be32(16), be32(20)};
}

TEST(SnapshotCli, TwoRunsGiveTheSameBytes) {
  const auto dir = scratch_dir();
  const std::string common = "snapshot " + model("Fox.glb") + " --clip Walk --time 0.4 --size 400x300 --validate --out ";
  const CliRun a = run_vkskin(common + quote(dir / "a.png"));
  ASSERT_EQ(a.status, 0) << a.err;
  EXPECT_EQ(a.err, "");
  const CliRun b = run_vkskin(common + quote(dir / "b.png"));
  ASSERT_EQ(b.status, 0) << b.err;
  const std::string pa = read_text(dir / "a.png"), pb = read_text(dir / "b.png");
  EXPECT_EQ(png_size(pa), std::make_pair(400u, 300u));
  EXPECT_EQ(pa, pb);
  // Another time is another picture.
  ASSERT_EQ(run_vkskin("snapshot " + model("Fox.glb") + " --clip Walk --time 0.6 --size 400x300 --out " + quote(dir / "c.png")).status, 0);
  EXPECT_NE(read_text(dir / "c.png"), pa);
}

TEST(SnapshotCli, CameraOverrideAndDefaultName) {
  const auto dir = scratch_dir();
  const CliRun run = run_vkskin("snapshot " + model("CesiumMan.glb") + " --size 64x48 --camera 0,1,4:0,1,0 --dqs --no-grid --out " +
                                quote(dir / "cam.png"));
  ASSERT_EQ(run.status, 0) << run.err;
  EXPECT_EQ(png_size(read_text(dir / "cam.png")), std::make_pair(64u, 48u));
  // Without --out: FILE's stem + .png in the current folder.
  const CliRun here = run_vkskin("snapshot " + model("CesiumMan.glb") + " --size 32x32", "cd " + quote(dir) + " &&");
  ASSERT_EQ(here.status, 0) << here.err;
  EXPECT_TRUE(std::filesystem::is_regular_file(dir / "CesiumMan.png"));
}

TEST(SnapshotCli, BadInputIsOneErrorLineAndNoFile) {
  const auto dir = scratch_dir();
  const std::string out = quote(dir / "x.png");
  const std::string m = "snapshot " + model("CesiumMan.glb") + " ";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {m + "--size 0x720", "command line: --size: '0': out of range"},
      {m + "--size 1280x0", "command line: --size: '0': out of range"},
      {m + "--size 1280", "expected WIDTHxHEIGHT"},
      {m + "--size 12x34x5", "expected WIDTHxHEIGHT"},
      {m + "--size 0x10x", "expected WIDTHxHEIGHT"},
      {m + "--size 100000x100", "is outside 1x1.."},
      {m + "--size 100x4000000000", "is outside 1x1.."},
      {m + "--camera 1,2,3:1,2,3", "the eye is at the target point"},
      {m + "--camera 1,2,3", "expected ex,ey,ez:tx,ty,tz"},
      {m + "--camera 1,2:3,4,5", "expected ex,ey,ez:tx,ty,tz"},
      {m + "--camera 1,2,3:4,5,6:7", "expected ex,ey,ez:tx,ty,tz"},
      {m + "--camera 1,2,nan:0,0,0", "not a finite number"},
      {m + "--camera 1,2,0x3:0,0,0", "hexadecimal"},
      {m + "--camera '1,2,3 :0,0,0'", "trailing characters"},
      {m + "--time abc", "--time"},
      {m + "--clip NoSuchClip", "NoSuchClip"},
      {"snapshot " + model("quad_skin_posed.glb") + " --clip 7", "clip"},
  };
  for (const auto& [args, expected] : cases) {
    SCOPED_TRACE(args);
    const CliRun run = run_vkskin(args + " --out " + out);
    expect_one_error(run, expected);
    EXPECT_FALSE(std::filesystem::exists(dir / "x.png"));
  }
  // A file with no skinned mesh (BVH) has nothing to draw.
  const auto bvh = dir / "one.bvh";
  {
    std::ofstream f(bvh);
    f << "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n End Site\n {\n  OFFSET 0 1 0\n }\n}\n"
         "MOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0\n";
  }
  expect_one_error(run_vkskin("snapshot " + quote(bvh) + " --out " + out), "has no skinned mesh to draw");
  EXPECT_FALSE(std::filesystem::exists(dir / "x.png"));
  // The PNG cannot overwrite its input.
  expect_one_error(run_vkskin("snapshot " + model("CesiumMan.glb") + " --out " + model("CesiumMan.glb")), "--out");
}

}  // namespace
}  // namespace vkskin::cli_test

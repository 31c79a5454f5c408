// End-to-end tests of `pfs extract`: the built binary on fixture grids, its exit statuses and
// outputs.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <utility>
#include <vector>

#include "pfs/bspline.hpp"
#include "test_files.hpp"

namespace pfsd {
namespace {

using pfsd::testing::read_file;
using pfsd::testing::TempDir;

const std::string kPfs = PFS_BINARY_DIR "/service/pfs";
const std::string kGrids = PFS_FIXTURE_DIR "/grids";

struct PfsRun {
  int status = -1;
  std::string out, err;
};

// Runs `pfs <args>` through the shell, capturing standard output and error.
PfsRun pfs(const TempDir& dir, const std::string& args) {
  const std::string out = dir.file("stdout.txt"), err = dir.file("stderr.txt");
  const std::string cmd = "'" + kPfs + "' " + args + " >'" + out + "' 2>'" + err + "'";
  const int rc = std::system(cmd.c_str());
  PfsRun r;
  r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.out = read_file(out);
  r.err = read_file(err);
  return r;
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(CliExtract, RoadGivesAFullMapJsonPngAndSummary) {
  TempDir dir;
  const PfsRun r = pfs(dir, "extract " + kGrids + "/road.yaml --ego 0,0,0 --json " +
                             dir.file("m.json") + " --png " + dir.file("m.png"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  const YAML::Node doc = YAML::LoadFile(dir.file("m.json"));  // JSON parses as YAML
  EXPECT_EQ(doc["boundary"]["degree"].as<int>(), 2);
  ASSERT_EQ(doc["boundary"]["control_points"].size(), 70U);
  ASSERT_EQ(doc["boundary"]["attributes"].size(), 70U);
  EXPECT_TRUE(doc["timing_us"]["total"].as<double>() > 0.0);
  // The free road is x in [-5, 40), y in (-4, 4): the control points stay near it (the curve
  // is conservative, it hugs the free space from inside).
  for (const auto& p : doc["boundary"]["control_points"]) {
    EXPECT_GT(p[0].as<double>(), -5.5);
    EXPECT_LT(p[0].as<double>(), 40.5);
    EXPECT_LT(std::abs(p[1].as<double>()), 4.5);
  }
  EXPECT_TRUE(contains(r.out, "control points: 70")) << r.out;
  EXPECT_TRUE(contains(r.out, "primitives: ")) << r.out;
  EXPECT_TRUE(contains(r.out, "unknown fraction: ")) << r.out;
  EXPECT_TRUE(contains(r.out, "total time: ")) << r.out;
  const cv::Mat png = cv::imread(dir.file("m.png"), cv::IMREAD_COLOR);
  ASSERT_FALSE(png.empty());
  EXPECT_EQ(png.cols % 300, 0);
  EXPECT_EQ(png.rows * 3, png.cols);  // 300 x 100 cells at the same scale
}

TEST(CliExtract, JsonToStandardOutputMovesTheSummaryToStandardError) {
  TempDir dir;
  const PfsRun r = pfs(dir, "extract " + kGrids + "/road.yaml --ego=-2,0.5,0.1 --json -");
  ASSERT_EQ(r.status, 0) << r.err;
  const YAML::Node doc = YAML::Load(r.out);
  EXPECT_EQ(doc["boundary"]["control_points"].size(), 70U);
  EXPECT_TRUE(contains(r.err, "control points: 70")) << r.err;
}

TEST(CliExtract, ConfigFileSetsOptions) {
  TempDir dir;
  const std::string cfg =
      dir.write("c.yaml", "dds:\n  domain: 4\nextractor:\n  control_points: 30\n  degree: 3\n");
  const PfsRun r = pfs(dir, "extract " + kGrids + "/road.yaml --ego 0,0,0 --config " + cfg +
                             " --json " + dir.file("m.json"));
  ASSERT_EQ(r.status, 0) << r.err;
  const YAML::Node doc = YAML::LoadFile(dir.file("m.json"));
  EXPECT_EQ(doc["boundary"]["degree"].as<int>(), 3);
  EXPECT_EQ(doc["boundary"]["control_points"].size(), 30U);
}

TEST(CliExtract, NoFreeSegmentGivesAValidEmptyMap) {
  TempDir dir;
  const PfsRun r = pfs(dir, "extract " + kGrids + "/unknown.yaml --ego 2,1.5,0 --json " +
                             dir.file("m.json") + " --png " + dir.file("m.png"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "no free segment")) << r.err;
  const YAML::Node doc = YAML::LoadFile(dir.file("m.json"));
  EXPECT_TRUE(doc["boundary"]["control_points"].IsSequence());
  EXPECT_EQ(doc["boundary"]["control_points"].size(), 0U);
  EXPECT_EQ(doc["primitives"].size(), 0U);
  EXPECT_TRUE(contains(r.out, "control points: 0")) << r.out;
  EXPECT_FALSE(cv::imread(dir.file("m.png")).empty());
}

TEST(CliExtract, EgoOutsideTheGridNamesTheExtent) {
  TempDir dir;
  const PfsRun r = pfs(dir, "extract " + kGrids + "/road.yaml --ego 50,0,0 --json " +
                             dir.file("m.json"));
  EXPECT_EQ(r.status, 1);
  EXPECT_TRUE(contains(r.err, "outside the grid")) << r.err;
  EXPECT_TRUE(contains(r.err, "x in [-5.000, 43.000) m and y in [-8.000, 8.000) m")) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;  // one line
  EXPECT_FALSE(std::filesystem::exists(dir.file("m.json")));
}

// The same image with an origin yaw: the ego pose is read and the map written in the map frame,
// so the map is the unrotated one turned by the yaw about the origin.
TEST(CliExtract, OriginYawTurnsTheMapWithTheGrid) {
  TempDir dir;
  const double yaw = 0.7, c = std::cos(yaw), s = std::sin(yaw);
  const double ox = -5.0, oy = -8.0;  // road.yaml's origin
  dir.write("turned.yaml", "image: " + kGrids + "/road.png\nresolution: 0.16\norigin: [" +
                               std::to_string(ox) + ", " + std::to_string(oy) + ", " +
                               std::to_string(yaw) + "]\n");
  auto turn = [&](double x, double y) {  // aligned (road.yaml's frame) -> turned map frame
    return std::pair<double, double>{ox + c * (x - ox) - s * (y - oy), oy + s * (x - ox) + c * (y - oy)};
  };
  const auto [ex, ey] = turn(0.0, 0.5);
  const PfsRun plain = pfs(dir, "extract " + kGrids + "/road.yaml --ego 0,0.5,0.1 --json " +
                                     dir.file("a.json"));
  ASSERT_EQ(plain.status, 0) << plain.err;
  const PfsRun turned =
      pfs(dir, "extract " + dir.file("turned.yaml") + " --ego=" + std::to_string(ex) + "," +
                   std::to_string(ey) + "," + std::to_string(0.1 + yaw) + " --json " +
                   dir.file("b.json") + " --png " + dir.file("b.png"));
  ASSERT_EQ(turned.status, 0) << turned.err;
  const YAML::Node a = YAML::LoadFile(dir.file("a.json")), b = YAML::LoadFile(dir.file("b.json"));
  ASSERT_EQ(a["boundary"]["control_points"].size(), 70U);
  ASSERT_EQ(b["boundary"]["control_points"].size(), 70U);
  for (std::size_t i = 0; i < 70; ++i) {
    const YAML::Node p = a["boundary"]["control_points"][i], q = b["boundary"]["control_points"][i];
    const auto [x, y] = turn(p[0].as<double>(), p[1].as<double>());
    // The ego pose went through text with 6 decimals: the maps agree to well under a cell.
    EXPECT_NEAR(q[0].as<double>(), x, 0.02) << i;
    EXPECT_NEAR(q[1].as<double>(), y, 0.02) << i;
  }
  ASSERT_EQ(a["primitives"].size(), b["primitives"].size());
  EXPECT_FALSE(cv::imread(dir.file("b.png")).empty());
  // Outside: (0, 0.5) of the unturned frame is inside, its mirror across the origin is not.
  const PfsRun out = pfs(dir, "extract " + dir.file("turned.yaml") + " --ego=" +
                                  std::to_string(2 * ox - ex) + "," + std::to_string(2 * oy - ey) +
                                  ",0 --json " + dir.file("c.json"));
  EXPECT_EQ(out.status, 1);
  EXPECT_TRUE(contains(out.err, "turned by the origin yaw 0.700000 rad")) << out.err;
}

TEST(CliExtract, BadEgoAndMissingOptionsAreCommandLineErrors) {
  TempDir dir;
  const std::string grid = kGrids + "/road.yaml";
  for (const std::string ego : {"1,2", "1,2,3,4", "a,b,c", "1,,3", "1,2,nan", "1,2,3,"}) {
    const PfsRun r = pfs(dir, "extract " + grid + " --ego '" + ego + "' --json " + dir.file("m.json"));
    EXPECT_EQ(r.status, 2) << ego;
    EXPECT_TRUE(contains(r.err, "--ego")) << ego << ": " << r.err;
  }
  EXPECT_EQ(pfs(dir, "extract " + grid + " --ego 0,0,0").status, 2);        // no --json
  EXPECT_EQ(pfs(dir, "extract --ego 0,0,0 --json -").status, 2);            // no grid
  EXPECT_EQ(pfs(dir, "extract " + grid + " --ego 0,0,0 --json - --bogus").status, 2);
}

TEST(CliExtract, BadConfigIsAConfigurationError) {
  TempDir dir;
  const std::string grid = kGrids + "/road.yaml";
  const std::string typo = dir.write("t.yaml", "extractor:\n  control_points: 30\n  degre: 3\n");
  PfsRun r = pfs(dir, "extract " + grid + " --ego 0,0,0 --config " + typo + " --json -");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.err, typo + ":3: key 'extractor.degre': unknown key")) << r.err;
  const std::string range = dir.write("r.yaml", "extractor:\n  free_threshold: 0.2\n");
  r = pfs(dir, "extract " + grid + " --ego 0,0,0 --config " + range + " --json -");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.err, "free_threshold")) << r.err;
  r = pfs(dir, "extract " + grid + " --ego 0,0,0 --config " + dir.file("none.yaml") + " --json -");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.err, "none.yaml")) << r.err;
}

TEST(CliExtract, BadGridFilesAreInputErrors) {
  TempDir dir;
  PfsRun r = pfs(dir, "extract " + dir.file("nope.yaml") + " --ego 0,0,0 --json -");
  EXPECT_EQ(r.status, 1);
  EXPECT_TRUE(contains(r.err, "nope.yaml")) << r.err;
  const std::string key = dir.write(
      "k.yaml", "image: " + kGrids + "/road.png\nresolution: 0.16\norigin: [0, 0, 0]\nnegat: 1\n");
  r = pfs(dir, "extract " + key + " --ego 1,1,0 --json -");
  EXPECT_EQ(r.status, 1);
  EXPECT_TRUE(contains(r.err, "k.yaml:4: key 'negat': unknown key")) << r.err;
  dir.write("bad.png", "not a png");
  const std::string img =
      dir.write("i.yaml", "image: bad.png\nresolution: 0.16\norigin: [0, 0, 0]\n");
  r = pfs(dir, "extract " + img + " --ego 1,1,0 --json -");
  EXPECT_EQ(r.status, 1);
  EXPECT_TRUE(contains(r.err, "bad.png")) << r.err;
  EXPECT_TRUE(r.out.empty());
}

TEST(CliExtract, UnwritableOutputIsAnError) {
  TempDir dir;
  const std::string grid = kGrids + "/road.yaml";
  PfsRun r = pfs(dir, "extract " + grid + " --ego 0,0,0 --json " + dir.file("no/dir/m.json"));
  EXPECT_EQ(r.status, 1);
  EXPECT_TRUE(contains(r.err, "no/dir/m.json")) << r.err;
  r = pfs(dir, "extract " + grid + " --ego 0,0,0 --json " + dir.file("m.json") + " --png " +
                   dir.file("no/dir/m.png"));
  EXPECT_EQ(r.status, 1);
  EXPECT_TRUE(contains(r.err, "no/dir/m.png")) << r.err;
}

TEST(CliExtract, RealWillowMap) {
  TempDir dir;
  const std::string grid = PFS_FIXTURE_DIR "/willow/willow-2010-02-18-0.10.yaml";
  // An office robot, not a car: the default 1.1 m disc does not fit its doorways.
  const std::string cfg = dir.write("robot.yaml", "extractor:\n  vehicle_radius_m: 0.3\n");
  // A pose in a corridor of the office (one of the fidelity test's poses).
  const PfsRun r = pfs(dir, "extract " + grid + " --ego 30,33,2.8 --config " + cfg + " --json " +
                                dir.file("m.json") + " --png " + dir.file("m.png"));
  ASSERT_EQ(r.status, 0) << r.err;
  const YAML::Node doc = YAML::LoadFile(dir.file("m.json"));
  EXPECT_EQ(doc["boundary"]["control_points"].size(), 70U);
  EXPECT_LE(doc["primitives"].size(), 5U);
  // The curve (not its control points, which may lie outside it) stays near the map's extent
  // (56.6 m x 60.8 m). Where free space reaches the image's edge the spline overshoots it: up
  // to 1.25 m at the bottom edge with this pose (a fidelity matter of the extractor, reported);
  // this test only guards against a map in the wrong frame or scale.
  std::vector<pfs::Vec2> cp, curve;
  for (const auto& p : doc["boundary"]["control_points"]) {
    cp.emplace_back(p[0].as<double>(), p[1].as<double>());
  }
  pfs::sample_closed_bspline(cp, 2, 8, curve);
  for (const pfs::Vec2& p : curve) {
    EXPECT_GT(p.x(), -1.5);
    EXPECT_LT(p.x(), 56.6 + 1.5);
    EXPECT_GT(p.y(), -1.5);
    EXPECT_LT(p.y(), 60.8 + 1.5);
  }
  const cv::Mat png = cv::imread(dir.file("m.png"), cv::IMREAD_COLOR);
  ASSERT_FALSE(png.empty());
  EXPECT_EQ(png.cols * 608, png.rows * 566);
}

}  // namespace
}  // namespace pfsd

#include "pfsd/formats/grid_file.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "pfsd/config/yaml_reader.hpp"
#include "test_files.hpp"

namespace pfsd {
namespace {

using pfsd::testing::TempDir;

// An ASCII PGM (P2) image: rows top-down as in the file.
std::string pgm(int width, int height, const std::vector<int>& values) {
  std::string s = "P2\n" + std::to_string(width) + " " + std::to_string(height) + "\n255\n";
  for (int v : values) s += std::to_string(v) + "\n";
  return s;
}

std::string yaml(const std::string& image, const std::string& extra = "") {
  return "image: " + image + "\nresolution: 0.5\norigin: [-1.0, 2.0, 0.0]\nnegate: 0\n" +
         "occupied_thresh: 0.65\nfree_thresh: 0.196\n" + extra;
}

// Expects load_grid_file to throw a ConfigError whose message contains every piece of `parts`.
void expect_error(const std::string& yaml_path, const std::vector<std::string>& parts) {
  try {
    load_grid_file(yaml_path);
    ADD_FAILURE() << "no error for " << yaml_path;
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    for (const auto& p : parts) EXPECT_NE(what.find(p), std::string::npos) << what << " / " << p;
  }
}

TEST(GridFile, TrinaryQuantisesAndFlipsRowsToTheOrigin) {
  TempDir dir;
  // Top image row: 0 (black), 205 (map_saver's unknown), 254 (free);
  // bottom image row: 255 (white), 100 (between the thresholds), 0.
  dir.write("g.pgm", pgm(3, 2, {0, 205, 254, 255, 100, 0}));
  const GridFile g = load_grid_file(dir.write("g.yaml", yaml("g.pgm")));
  ASSERT_EQ(g.width, 3);
  ASSERT_EQ(g.height, 2);
  EXPECT_DOUBLE_EQ(g.resolution_m, 0.5);
  EXPECT_DOUBLE_EQ(g.origin_m.x(), -1.0);
  EXPECT_DOUBLE_EQ(g.origin_m.y(), 2.0);
  const pfs::GridView v = g.view();
  EXPECT_EQ(v.stride, 3);
  // Grid row 0 is the image's bottom row.
  EXPECT_FLOAT_EQ(v.at(0, 0), 1.0F);
  EXPECT_FLOAT_EQ(v.at(1, 0), 0.5F);
  EXPECT_FLOAT_EQ(v.at(2, 0), 0.0F);
  EXPECT_FLOAT_EQ(v.at(0, 1), 0.0F);
  EXPECT_FLOAT_EQ(v.at(1, 1), 0.5F);
  EXPECT_FLOAT_EQ(v.at(2, 1), 1.0F);
  EXPECT_DOUBLE_EQ(g.max_x_m(), 0.5);
  EXPECT_DOUBLE_EQ(g.max_y_m(), 3.0);
  EXPECT_TRUE(g.contains({-1.0, 2.0}));
  EXPECT_FALSE(g.contains({0.5, 2.5}));  // the upper bound is exclusive
}

TEST(GridFile, ThresholdsAreStrictLikeMapServer) {
  // occ = (255 - v) / 255: black gives exactly 1, white exactly 0. With occupied_thresh 1 and
  // free_thresh 0 neither passes the strict comparisons, so both are unknown.
  TempDir dir;
  dir.write("g.pgm", pgm(2, 1, {0, 255}));
  const GridFile g = load_grid_file(dir.write(
      "g.yaml",
      "image: g.pgm\nresolution: 1\norigin: [0, 0, 0]\noccupied_thresh: 1.0\nfree_thresh: 0.0\n"));
  EXPECT_FLOAT_EQ(g.view().at(0, 0), 0.5F);
  EXPECT_FLOAT_EQ(g.view().at(1, 0), 0.5F);
}

TEST(GridFile, DefaultsAreMapServerDefaults) {
  TempDir dir;
  dir.write("g.pgm", pgm(1, 1, {255}));
  const GridFile g =
      load_grid_file(dir.write("g.yaml", "image: g.pgm\nresolution: 1\norigin: [0, 0, 0]\n"));
  EXPECT_FALSE(g.negate);
  EXPECT_DOUBLE_EQ(g.occupied_thresh, 0.65);
  EXPECT_DOUBLE_EQ(g.free_thresh, 0.196);
  EXPECT_EQ(g.mode, GridMode::kTrinary);
}

TEST(GridFile, NegateSwapsBlackAndWhite) {
  TempDir dir;
  dir.write("g.pgm", pgm(2, 1, {0, 255}));
  const GridFile g = load_grid_file(dir.write(
      "g.yaml", "image: g.pgm\nresolution: 1\norigin: [0, 0, 0]\nnegate: 1\n"));
  EXPECT_TRUE(g.negate);
  EXPECT_FLOAT_EQ(g.view().at(0, 0), 1.0F);
  EXPECT_FLOAT_EQ(g.view().at(1, 0), 0.0F);
}

TEST(GridFile, ScaleModeInterpolatesBetweenTheThresholds) {
  TempDir dir;
  dir.write("g.pgm", pgm(4, 1, {0, 100, 180, 255}));
  const GridFile g = load_grid_file(dir.write("g.yaml", yaml("g.pgm", "mode: scale\n")));
  EXPECT_EQ(g.mode, GridMode::kScale);
  const pfs::GridView v = g.view();
  EXPECT_FLOAT_EQ(v.at(0, 0), 0.0F);
  EXPECT_FLOAT_EQ(v.at(3, 0), 1.0F);
  // In between: occupancy 1% at free_thresh rising to 99% at occupied_thresh.
  const auto expected = [](int pixel) {
    const double occ = (255.0 - pixel) / 255.0;
    const double ratio = (occ - 0.196) / (0.65 - 0.196);
    return static_cast<float>(1.0 - (1.0 + 98.0 * ratio) / 100.0);
  };
  EXPECT_FLOAT_EQ(v.at(1, 0), expected(100));
  EXPECT_FLOAT_EQ(v.at(2, 0), expected(180));
  EXPECT_LT(v.at(1, 0), v.at(2, 0));  // darker is more occupied
  EXPECT_GT(v.at(1, 0), 0.0F);
  EXPECT_LT(v.at(2, 0), 1.0F);
}

TEST(GridFile, ScaleModeTransparentPixelIsUnknownAndAlphaIsNotAveraged) {
  TempDir dir;
  // RGBA (OpenCV order BGRA): an opaque white pixel, a transparent mid-gray one.
  cv::Mat img(1, 2, CV_8UC4);
  img.at<cv::Vec4b>(0, 0) = {255, 255, 255, 255};
  img.at<cv::Vec4b>(0, 1) = {128, 128, 128, 0};
  ASSERT_TRUE(cv::imwrite(dir.file("g.png"), img));
  const GridFile g = load_grid_file(dir.write("g.yaml", yaml("g.png", "mode: scale\n")));
  EXPECT_FLOAT_EQ(g.view().at(0, 0), 1.0F);
  EXPECT_FLOAT_EQ(g.view().at(1, 0), 0.5F);
}

TEST(GridFile, TrinaryModeAveragesAlphaLikeMapServer) {
  // map_server's trinary mode averages the alpha channel in with the colours: an opaque black
  // gray+alpha pixel averages to 127.5, occupancy 0.5, which is between the thresholds.
  TempDir dir;
  cv::Mat img(1, 1, CV_8UC4, cv::Scalar(0, 0, 0, 255));
  ASSERT_TRUE(cv::imwrite(dir.file("g.png"), img));
  const GridFile g = load_grid_file(dir.write("g.yaml", yaml("g.png")));
  // (0 + 0 + 0 + 255) / 4 = 63.75 -> occupancy 0.75 > 0.65: occupied.
  EXPECT_FLOAT_EQ(g.view().at(0, 0), 0.0F);
  cv::Mat white(1, 1, CV_8UC4, cv::Scalar(100, 100, 100, 255));
  ASSERT_TRUE(cv::imwrite(dir.file("w.png"), white));
  // (300 + 255) / 4 = 138.75 -> occupancy 0.456: unknown (without alpha it would be 0.608, too).
  const GridFile w = load_grid_file(dir.write("w.yaml", yaml("w.png")));
  EXPECT_FLOAT_EQ(w.view().at(0, 0), 0.5F);
}

TEST(GridFile, RgbChannelsAreAveraged) {
  TempDir dir;
  cv::Mat img(1, 2, CV_8UC3);
  img.at<cv::Vec3b>(0, 0) = {255, 255, 240};  // mean 250: free
  img.at<cv::Vec3b>(0, 1) = {0, 0, 60};       // mean 20: occupied
  ASSERT_TRUE(cv::imwrite(dir.file("g.png"), img));
  const GridFile g = load_grid_file(dir.write("g.yaml", yaml("g.png")));
  EXPECT_FLOAT_EQ(g.view().at(0, 0), 1.0F);
  EXPECT_FLOAT_EQ(g.view().at(1, 0), 0.0F);
}

TEST(GridFile, RawModeReadsPercentAndOutOfRangeIsUnknown) {
  TempDir dir;
  dir.write("g.pgm", pgm(3, 1, {0, 30, 200}));
  const GridFile g = load_grid_file(dir.write("g.yaml", yaml("g.pgm", "mode: raw\n")));
  EXPECT_FLOAT_EQ(g.view().at(0, 0), 1.0F);
  EXPECT_FLOAT_EQ(g.view().at(1, 0), 0.7F);
  EXPECT_FLOAT_EQ(g.view().at(2, 0), 0.5F);
}

TEST(GridFile, ImagePathIsRelativeToTheYamlFolderOrAbsolute) {
  TempDir dir;
  dir.write("maps/img/g.pgm", pgm(1, 1, {255}));
  const GridFile rel = load_grid_file(dir.write("maps/g.yaml", yaml("img/g.pgm")));
  EXPECT_EQ(rel.image_path, dir.file("maps/img/g.pgm"));
  const GridFile abs = load_grid_file(dir.write("other/a.yaml", yaml(dir.file("maps/img/g.pgm"))));
  EXPECT_FLOAT_EQ(abs.view().at(0, 0), 1.0F);
}

TEST(GridFile, MissingOrUnreadableFilesNameTheFile) {
  TempDir dir;
  expect_error(dir.file("nope.yaml"), {"nope.yaml", "cannot open"});
  expect_error(dir.write("a.yaml", yaml("missing.pgm")), {"a.yaml", "image", "missing.pgm",
                                                          "does not exist"});
  dir.write("bad.pgm", "this is not an image\n");
  expect_error(dir.write("b.yaml", yaml("bad.pgm")), {"b.yaml", "bad.pgm", "cannot read"});
  expect_error(dir.write("c.yaml", "image: [unterminated\n"), {"c.yaml", "not valid YAML"});
}

// ROS 1's map_server keeps the high byte of a 16-bit sample (SDL_image); so does the reader. A
// raw map's occupancies 0..100 would not survive that, so raw 16-bit images are refused.
TEST(GridFile, SixteenBitImagesKeepTheirHighByte) {
  TempDir dir;
  // One row: 0 (occupied), 0xCDFF (high byte 205: unknown), 0xFE00 (254: free), and 0x66FF
  // (102: occupancy 0.6, between the thresholds; as 16-bit 0.6 too).
  cv::Mat img(1, 4, CV_16UC1);
  img.at<std::uint16_t>(0, 0) = 0;
  img.at<std::uint16_t>(0, 1) = 0xCDFF;
  img.at<std::uint16_t>(0, 2) = 0xFE00;
  img.at<std::uint16_t>(0, 3) = 0x66FF;
  ASSERT_TRUE(cv::imwrite(dir.file("g.png"), img));
  const GridFile g = load_grid_file(dir.write("g.yaml", yaml("g.png")));
  ASSERT_EQ(g.width, 4);
  const pfs::GridView v = g.view();
  EXPECT_FLOAT_EQ(v.at(0, 0), 0.0F);
  EXPECT_FLOAT_EQ(v.at(1, 0), 0.5F);
  EXPECT_FLOAT_EQ(v.at(2, 0), 1.0F);
  EXPECT_FLOAT_EQ(v.at(3, 0), 0.5F);
  // Scale mode on a 16-bit RGB image: the high bytes, averaged over the channels.
  cv::Mat rgb(1, 1, CV_16UC3, cv::Scalar(0x66FF, 0x66FF, 0x66FF));
  ASSERT_TRUE(cv::imwrite(dir.file("c.png"), rgb));
  const GridFile c = load_grid_file(dir.write("c.yaml", yaml("c.png", "mode: scale\n")));
  const double occ = (255.0 - 0x66) / 255.0;
  EXPECT_NEAR(c.view().at(0, 0), 1.0 - (1.0 + 98.0 * (occ - 0.196) / (0.65 - 0.196)) / 100.0,
              1e-6);
  expect_error(dir.write("r.yaml", yaml("g.png", "mode: raw\n")), {"r.yaml", "mode", "16-bit"});
  cv::Mat f(2, 2, CV_32FC1, cv::Scalar(0.5));
  ASSERT_TRUE(cv::imwrite(dir.file("f.tiff"), f));
  expect_error(dir.write("f.yaml", yaml("f.tiff")), {"f.tiff", "8-bit or 16-bit"});
}

TEST(GridFile, BadKeysAndValuesNameFileLineAndKey) {
  TempDir dir;
  dir.write("g.pgm", pgm(1, 1, {255}));
  expect_error(dir.write("u.yaml", yaml("g.pgm", "imgae: x.pgm\n")), {"u.yaml:7", "imgae", "unknown key"});
  expect_error(dir.write("t.yaml", "image: g.pgm\nresolution: fine\norigin: [0, 0, 0]\n"),
               {"t.yaml:2", "resolution", "number"});
  expect_error(dir.write("z.yaml", "image: g.pgm\nresolution: 0\norigin: [0, 0, 0]\n"),
               {"resolution", "(0, 1000]"});
  expect_error(dir.write("o.yaml", "image: g.pgm\nresolution: 1\norigin: [0, 0]\n"),
               {"o.yaml:3", "origin", "3 numbers"});
  expect_error(dir.write("y.yaml", "image: g.pgm\nresolution: 1\norigin: [0, 0, .nan]\n"),
               {"y.yaml:3", "origin", "finite"});
  expect_error(dir.write("i.yaml", "image: g.pgm\nresolution: 1\norigin: [.inf, 0, 0]\n"),
               {"origin", "finite"});
  expect_error(dir.write("m.yaml", yaml("g.pgm", "mode: fancy\n")), {"mode", "trinary, scale, raw"});
  expect_error(dir.write("n.yaml", "image: g.pgm\nresolution: 1\norigin: [0, 0, 0]\nnegate: 2\n"),
               {"n.yaml:4", "negate"});
  expect_error(dir.write("f.yaml", "image: g.pgm\nresolution: 1\norigin: [0, 0, 0]\n"
                                   "occupied_thresh: 0.3\nfree_thresh: 0.4\n"),
               {"free_thresh", "below occupied_thresh"});
  expect_error(dir.write("r.yaml", "resolution: 1\norigin: [0, 0, 0]\n"), {"image", "required"});
  expect_error(dir.write("s.yaml", "- image\n- g.pgm\n"), {"s.yaml", "mapping"});
  expect_error(dir.write("th.yaml", "image: g.pgm\nresolution: 1\norigin: [0, 0, 0]\n"
                                    "occupied_thresh: 1.5\n"),
               {"occupied_thresh", "out of range"});
}

// map_server's origin yaw turns the image's axes about the origin; map_saver's 0.000000 is none.
TEST(GridFile, OriginYawTurnsTheGridAboutItsOrigin) {
  TempDir dir;
  dir.write("g.pgm", pgm(4, 2, {255, 255, 255, 255, 0, 0, 0, 0}));
  const GridFile zero = load_grid_file(dir.write("z.yaml", "image: g.pgm\nresolution: 0.5\n"
                                                           "origin: [1.0, 2.0, 0.0000000001]\n"));
  EXPECT_EQ(zero.origin_yaw_rad, 0.0);
  EXPECT_EQ(zero.aligned_in_map().inverse_transform(pfs::Vec2(3.3, -7.1)),
            pfs::Vec2(3.3, -7.1));  // exact, untouched
  const GridFile g = load_grid_file(
      dir.write("q.yaml", "image: g.pgm\nresolution: 0.5\norigin: [1.0, 2.0, 1.5707963267948966]\n"));
  EXPECT_DOUBLE_EQ(g.origin_yaw_rad, M_PI / 2);
  EXPECT_EQ(g.width, 4);
  EXPECT_EQ(g.height, 2);
  // The grid's +x (its columns, 2 m) runs along the map's +y, its +y (rows, 1 m) along -x.
  const pfs::Vec2 a = g.aligned_in_map().inverse_transform(pfs::Vec2(0.5, 3.5));
  EXPECT_NEAR(a.x(), 2.5, 1e-12);
  EXPECT_NEAR(a.y(), 2.5, 1e-12);
  EXPECT_TRUE(g.contains(pfs::Vec2(0.5, 3.5)));   // 0.5 m into the rows, 1.5 m along the columns
  EXPECT_FALSE(g.contains(pfs::Vec2(1.5, 3.5)));  // behind the origin across the rows
  EXPECT_FALSE(g.contains(pfs::Vec2(0.5, 4.5)));  // past the 2 m of columns
  const pfs::Vec2 back = g.aligned_in_map().transform(a);
  EXPECT_NEAR(back.x(), 0.5, 1e-12);
  EXPECT_NEAR(back.y(), 3.5, 1e-12);
  const pfs::Pose2 pose = g.aligned_in_map().between(pfs::Pose2{0.5, 3.5, 2.0});
  EXPECT_NEAR(pose.yaw_rad, 2.0 - M_PI / 2, 1e-12);
}

TEST(GridFile, NegateAcceptsBooleans) {
  TempDir dir;
  dir.write("g.pgm", pgm(1, 1, {0}));
  const GridFile g = load_grid_file(
      dir.write("g.yaml", "image: g.pgm\nresolution: 1\norigin: [0, 0, 0]\nnegate: true\n"));
  EXPECT_FLOAT_EQ(g.view().at(0, 0), 1.0F);
}

TEST(GridFile, RealWillowMapMatchesItsPixels) {
  const std::string yaml_path = PFS_FIXTURE_DIR "/willow/willow-2010-02-18-0.10.yaml";
  if (!std::filesystem::exists(yaml_path)) GTEST_SKIP() << "fixture not copied in yet";
  const GridFile g = load_grid_file(yaml_path);
  ASSERT_EQ(g.width, 566);
  ASSERT_EQ(g.height, 608);
  const cv::Mat img = cv::imread(g.image_path, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(img.type(), CV_8UC1);
  int free = 0, occupied = 0, unknown = 0;
  for (int r = 0; r < g.height; ++r) {
    for (int c = 0; c < g.width; ++c) {
      // The grid's row r is the image's row height-1-r; 205 is map_saver's unknown value.
      const int pixel = img.at<unsigned char>(g.height - 1 - r, c);
      const float f = g.view().at(c, r);
      // With thresholds 0.65 / 0.196: occupancy (255 - p) / 255 > 0.65 for p <= 89, < 0.196 for
      // p >= 206 (205, map_saver's unknown, gives 0.19608 and stays unknown).
      const float expected = pixel <= 89 ? 0.0F : pixel >= 206 ? 1.0F : 0.5F;
      ASSERT_EQ(f, expected) << "pixel " << pixel << " at column " << c << ", grid row " << r;
      free += f == 1.0F;
      occupied += f == 0.0F;
      unknown += f == 0.5F;
    }
  }
  EXPECT_EQ(free + occupied + unknown, g.width * g.height);  // trinary: nothing else
  EXPECT_GT(free, g.width * g.height / 10);
  EXPECT_GT(occupied, 100);
  EXPECT_GT(unknown, g.width * g.height / 10);
}

}  // namespace
}  // namespace pfsd

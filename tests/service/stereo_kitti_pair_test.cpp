// The road plane measured on a real stereo pair from a car (issue #24): KITTI odometry's
// residential street in ../shared/data/real/kitti-pair (read there; never copied, nor anything
// derived from it: the disparity is computed here at test time). With the mounting's pitch set
// to 0 the estimate must find the pair's own 0.58 deg nose-down and 1.658 m (measured from the
// road's v-disparity profile, the pair's README) within 0.1 deg and 2 cm, and with it the
// camera's lane at 24-40 m must turn from obstacle to mostly free.
// Skipped when the pair is absent.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <vector>

#include "pfs/mapping/ground_plane.hpp"
#include "pfs/mapping/occupancy_grid.hpp"
#include "pfs/mapping/stereo_model.hpp"

namespace pfs {
namespace {

constexpr double kDeg = M_PI / 180.0;

std::filesystem::path pair_dir() {
  if (const char* d = std::getenv("PFS_KITTI_PAIR_DIR")) return d;
  return std::filesystem::path(PFS_SOURCE_DIR) / ".." / "shared" / "data" / "real" / "kitti-pair";
}

/// Winner-take-all block matching on x-gradients (9 x 9 SAD, 96 disparities, parabola
/// sub-pixel, 10 % uniqueness): a plain stand-in for StereoSGBM (Debian's OpenCV calib3d is not
/// among the project's dependencies). Disparity in 1/16 px, 0 = invalid.
cv::Mat block_match(const cv::Mat& left, const cv::Mat& right) {
  constexpr int kDisparities = 96, kBlock = 9;
  cv::Mat lx, rx;
  cv::Sobel(left, lx, CV_32F, 1, 0, 3);
  cv::Sobel(right, rx, CV_32F, 1, 0, 3);
  const auto clip = [](cv::Mat& m) { cv::max(cv::min(m, 31.0), -31.0, m); };
  clip(lx);
  clip(rx);
  const int w = left.cols, h = left.rows;
  constexpr float kInf = std::numeric_limits<float>::infinity();
  cv::Mat best(h, w, CV_32F, cv::Scalar(kInf)), second(h, w, CV_32F, cv::Scalar(kInf));
  cv::Mat before(h, w, CV_32F, cv::Scalar(kInf)), after(h, w, CV_32F, cv::Scalar(kInf));
  cv::Mat best_d(h, w, CV_32S, cv::Scalar(-1));
  cv::Mat prev, cost, diff(h, w, CV_32F);
  for (int d = 0; d < kDisparities; ++d) {
    diff.setTo(cv::Scalar(62.0));
    cv::absdiff(lx.colRange(d, w), rx.colRange(0, w - d), diff.colRange(d, w));
    cv::boxFilter(diff, cost, CV_32F, cv::Size(kBlock, kBlock));
    for (int y = 0; y < h; ++y) {
      const float* c = cost.ptr<float>(y);
      const float* p = d > 0 ? prev.ptr<float>(y) : nullptr;
      float* b = best.ptr<float>(y);
      float* s = second.ptr<float>(y);
      float* bf = before.ptr<float>(y);
      float* af = after.ptr<float>(y);
      int* bd = best_d.ptr<int>(y);
      for (int x = d; x < w; ++x) {
        if (bd[x] == d - 1) af[x] = c[x];
        if (c[x] < b[x]) {
          if (bd[x] >= 0 && d - bd[x] > 1) s[x] = std::min(s[x], b[x]);
          b[x] = c[x];
          bd[x] = d;
          bf[x] = p ? p[x] : kInf;
          af[x] = kInf;
        } else if (d - bd[x] > 1) {
          s[x] = std::min(s[x], c[x]);
        }
      }
    }
    cost.copyTo(prev);
  }
  cv::Mat out(h, w, CV_16U, cv::Scalar(0));
  for (int y = kBlock / 2; y < h - kBlock / 2; ++y) {
    for (int x = kDisparities; x < w - kBlock / 2; ++x) {
      const int d = best_d.at<int>(y, x);
      const float b = best.at<float>(y, x), s = second.at<float>(y, x);
      const float bf = before.at<float>(y, x), af = after.at<float>(y, x);
      if (d < 1 || d >= kDisparities - 1 || !(b * 1.1f < s) || !std::isfinite(bf) ||
          !std::isfinite(af))
        continue;
      const float denom = bf - 2.0f * b + af;
      const float sub = denom > 0.0f ? 0.5f * (bf - af) / denom : 0.0f;
      out.at<std::uint16_t>(y, x) =
          static_cast<std::uint16_t>(std::lround((static_cast<float>(d) + std::clamp(sub, -0.5f, 0.5f)) * 16.0f));
    }
  }
  return out;
}

/// The pair as pfsd receives it, with the mounting's pitch 0 (README: KITTI's calibration).
DisparityImage kitti_image(const cv::Mat& disparity16) {
  DisparityImage im;
  im.width = static_cast<std::uint32_t>(disparity16.cols);
  im.height = static_cast<std::uint32_t>(disparity16.rows);
  im.fx_px = im.fy_px = 718.856;
  im.cx_px = 607.1928;
  im.cy_px = 185.2157;
  im.baseline_m = 0.5372;
  im.disparity_scale = 1.0 / 16.0;
  im.invalid_value = 0;
  im.mounting.z_m = 1.65;  // "about 1.65 m above the road"; pitch and roll 0
  im.data.assign(disparity16.begin<std::uint16_t>(), disparity16.end<std::uint16_t>());
  return im;
}

struct Carriageway {
  int occupied = 0, free = 0, cells = 0;
};

/// Three insertions of the image (a cell needs three to pass the free threshold) with the
/// camera at `mounting`, then the cells of the carriageway 24-40 m ahead, the camera's lane
/// (|y| < 1 m: the motorbike at 24 m and the parked cars are to the side of it).
Carriageway map_carriageway(const DisparityImage& im, const MountingPose& mounting) {
  OccupancyGridOptions go;
  go.size_x_m = go.size_y_m = 100.0;
  OccupancyGrid grid(go);
  StereoInverseModel model(StereoModelOptions{}, grid);
  for (int i = 0; i < 3; ++i) model.insert(im, mounting, Pose2{}, grid);
  Carriageway c;
  const double res = grid.resolution_m();
  for (double x = 24.0; x <= 40.0; x += res) {
    for (double y = -0.96; y <= 0.96; y += res) {
      const LogOdds l = grid.log_odds_at({x, y});
      ++c.cells;
      if (l > 0) ++c.occupied;
      if (l < 0) ++c.free;
    }
  }
  return c;
}

TEST(KittiPair, GroundPlaneEstimateMatchesTheMeasuredPitchAndHeightAndFreesTheRoad) {
  const auto dir = pair_dir();
  if (!std::filesystem::exists(dir / "left.png")) GTEST_SKIP() << "no KITTI pair at " << dir;
  const cv::Mat left = cv::imread((dir / "left.png").string(), cv::IMREAD_GRAYSCALE);
  const cv::Mat right = cv::imread((dir / "right.png").string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(left.empty());
  ASSERT_EQ(left.size(), right.size());
  ASSERT_EQ(left.cols, 1241);
  const DisparityImage im = kitti_image(block_match(left, right));
  const double valid =
      static_cast<double>(std::count_if(im.data.begin(), im.data.end(),
                                        [](std::uint16_t d) { return d != 0; })) /
      static_cast<double>(im.data.size());
  std::printf("[ kitti    ] block matching: %.0f %% of the pixels valid\n", 100.0 * valid);

  GroundPlaneOptions o;
  o.enabled = true;
  GroundPlaneEstimator est(o, im.data.size());
  GroundPlaneOutcome outcome{};
  const MountingPose measured = est.update(im, &outcome);
  ASSERT_EQ(outcome, GroundPlaneOutcome::kAccepted);
  const GroundPlane g = *est.current();
  std::printf("[ kitti    ] ground plane: pitch %.3f deg, roll %.3f deg, height %.4f m "
              "(%d road pixels, rms %.2f px)\n",
              g.pitch_rad / kDeg, g.roll_rad / kDeg, g.height_m, g.inliers, g.rms_px);
  EXPECT_NEAR(g.pitch_rad / kDeg, 0.58, 0.1);
  EXPECT_NEAR(g.height_m, 1.658, 0.02);

  const Carriageway before = map_carriageway(im, im.mounting);
  const Carriageway after = map_carriageway(im, measured);
  std::printf("[ kitti    ] carriageway 24-40 m, |y| < 1 m (%d cells): occupied %d, free %d "
              "with the mounting; occupied %d, free %d with the estimate\n",
              before.cells, before.occupied, before.free, after.occupied, after.free);
  // The unknown pitch made the lane an obstacle; the estimate makes most of it free. Not yet all
  // of it: this test's block matcher (not StereoSGBM) leaves mismatches that still mark some
  // 6 % of the lane's cells occupied (docs/grid-mapping.md, "Ground plane").
  EXPECT_GT(before.occupied, 4 * after.occupied);
  EXPECT_GT(after.free, 10 * std::max(1, before.free));
  EXPECT_GT(after.free, 3 * after.occupied);
}

}  // namespace
}  // namespace pfs

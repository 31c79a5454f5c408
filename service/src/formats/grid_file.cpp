#include "pfsd/formats/grid_file.hpp"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <system_error>

#include "pfsd/config/yaml_reader.hpp"

namespace pfsd {
namespace {

// Origin yaw below this magnitude is taken as zero (files written by map_saver print 0.000000).
constexpr double kYawTolerance_rad = 1e-9;

bool read_negate(YamlMap& map) {
  // map_server writes `negate: 0`; a YAML boolean is accepted too.
  const YAML::Node n = map.raw("negate");
  if (!n.IsDefined()) return false;
  if (n.IsScalar()) {
    const std::string& s = n.Scalar();
    if (s == "0") return false;
    if (s == "1") return true;
    bool b = false;
    if (YAML::convert<bool>::decode(n, b)) return b;
  }
  throw map.error("negate", "expected 0, 1, true or false");
}

GridMode read_mode(YamlMap& map) {
  const std::string m = map.get_enum("mode", "trinary", {"trinary", "scale", "raw"});
  if (m == "scale") return GridMode::kScale;
  if (m == "raw") return GridMode::kRaw;
  return GridMode::kTrinary;
}

}  // namespace

pfs::GridView GridFile::view() const {
  pfs::GridView v;
  v.free_probability = free_probability.data();
  v.width = width;
  v.height = height;
  v.stride = width;
  v.resolution_m = resolution_m;
  v.origin_m = origin_m;
  return v;
}

float pixel_free_probability(const unsigned char* channels, int count, bool has_alpha,
                             bool negate, double occupied_thresh, double free_thresh,
                             GridMode mode) {
  // map_server (ROS 1, image_loader.cpp): trinary mode averages alpha in with the colour
  // channels ("to preserve existing behavior"); the other modes leave it out.
  const int avg_channels = (mode == GridMode::kTrinary || !has_alpha) ? count : count - 1;
  int sum = 0;
  for (int k = 0; k < avg_channels; ++k) sum += channels[k];
  double color_avg = static_cast<double>(sum) / avg_channels;
  if (negate) color_avg = 255.0 - color_avg;

  if (mode == GridMode::kRaw) {
    // The pixel value is the occupancy in percent; map_server stores it in an int8, where
    // anything outside 0..100 is not a valid occupancy: treat it as unknown.
    const int value = static_cast<int>(color_avg);
    if (value < 0 || value > 100) return 0.5F;
    return static_cast<float>(1.0 - value / 100.0);
  }

  const double occ = (255.0 - color_avg) / 255.0;
  if (occ > occupied_thresh) return 0.0F;
  if (occ < free_thresh) return 1.0F;
  const bool transparent = has_alpha && channels[count - 1] == 0;
  if (mode == GridMode::kTrinary || transparent) return 0.5F;
  // Scale: map_server's 1 + 98 * ratio percent, kept continuous instead of rounded.
  const double ratio = (occ - free_thresh) / (occupied_thresh - free_thresh);
  return static_cast<float>(1.0 - (1.0 + 98.0 * ratio) / 100.0);
}

GridFile load_grid_file(const std::string& yaml_path) {
  YamlMap map(load_yaml_file(yaml_path), yaml_path);
  GridFile g;
  g.yaml_path = yaml_path;

  const std::string image = map.require_string("image");
  if (image.empty()) throw map.error("image", "must name an image file");
  const double res = map.require_double("resolution");
  if (!(res > 0.0) || res > 1000.0) throw map.error("resolution", "must be in (0, 1000] m/cell");
  g.resolution_m = res;
  const std::vector<double> origin = map.require_doubles("origin", 3);
  if (!std::isfinite(origin[0]) || !std::isfinite(origin[1]) || !std::isfinite(origin[2])) {
    throw map.error("origin", "must be three finite numbers");
  }
  g.origin_m = pfs::Vec2(origin[0], origin[1]);
  // map_saver prints 0.000000; a yaw that small is taken as none, so such maps stay exact.
  g.origin_yaw_rad = std::abs(origin[2]) > kYawTolerance_rad ? origin[2] : 0.0;
  g.negate = read_negate(map);
  g.occupied_thresh = map.get_double("occupied_thresh", g.occupied_thresh, 0.0, 1.0);
  g.free_thresh = map.get_double("free_thresh", g.free_thresh, 0.0, 1.0);
  g.mode = read_mode(map);
  if (g.free_thresh > g.occupied_thresh ||
      (g.mode == GridMode::kScale && g.free_thresh == g.occupied_thresh)) {
    throw map.error("free_thresh", "must be below occupied_thresh (" +
                                       std::to_string(g.occupied_thresh) + ")");
  }
  map.finish();

  std::filesystem::path img(image);
  if (img.is_relative()) img = std::filesystem::path(yaml_path).parent_path() / img;
  g.image_path = img.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(img, ec)) {
    throw map.error("image", "image file '" + g.image_path + "' does not exist");
  }
  cv::Mat pixels;
  try {
    pixels = cv::imread(g.image_path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw map.error("image", "cannot read image file '" + g.image_path + "': " + e.what());
  }
  if (pixels.empty()) {
    throw map.error("image", "cannot read image file '" + g.image_path +
                                 "' (not a readable PGM or PNG image)");
  }
  if ((pixels.depth() != CV_8U && pixels.depth() != CV_16U) || pixels.channels() < 1 ||
      pixels.channels() > 4) {
    throw map.error("image", "image file '" + g.image_path +
                                 "' must have 8-bit or 16-bit gray, gray+alpha, RGB or RGBA "
                                 "pixels");
  }
  if (static_cast<long long>(pixels.cols) * pixels.rows > kMaxGridCells) {
    throw map.error("image", "image file '" + g.image_path + "' has " +
                                 std::to_string(pixels.cols) + "x" + std::to_string(pixels.rows) +
                                 " pixels, more than the " + std::to_string(kMaxGridCells) +
                                 " cells accepted");
  }
  if (pixels.depth() == CV_16U) {
    // ROS 1's map_server reads a 16-bit image through SDL_image, which keeps the high byte of
    // each sample (png_set_strip_16); so does this. A raw map's values are occupancies 0..100,
    // which the high byte would lose.
    if (g.mode == GridMode::kRaw) {
      throw map.error("mode", "image file '" + g.image_path +
                                  "' has 16-bit pixels; mode raw needs 8-bit values 0..100");
    }
    cv::Mat eight(pixels.rows, pixels.cols, CV_MAKETYPE(CV_8U, pixels.channels()));
    for (int r = 0; r < pixels.rows; ++r) {
      const std::uint16_t* in = pixels.ptr<std::uint16_t>(r);
      unsigned char* out = eight.ptr<unsigned char>(r);
      for (int k = 0; k < pixels.cols * pixels.channels(); ++k)
        out[k] = static_cast<unsigned char>(in[k] >> 8);
    }
    pixels = eight;
  }

  g.width = pixels.cols;
  g.height = pixels.rows;
  const int n = pixels.channels();
  const bool has_alpha = n == 2 || n == 4;
  g.free_probability.resize(static_cast<std::size_t>(g.width) * static_cast<std::size_t>(g.height));
  for (int r = 0; r < g.height; ++r) {
    const unsigned char* row = pixels.ptr<unsigned char>(r);
    // Image rows grow downward; grid row 0 is at the origin, the image's bottom row.
    float* out = g.free_probability.data() +
                 static_cast<std::ptrdiff_t>(g.height - 1 - r) * g.width;
    for (int c = 0; c < g.width; ++c) {
      out[c] = pixel_free_probability(row + static_cast<std::ptrdiff_t>(c) * n, n, has_alpha,
                                      g.negate, g.occupied_thresh, g.free_thresh, g.mode);
    }
  }
  return g;
}

}  // namespace pfsd

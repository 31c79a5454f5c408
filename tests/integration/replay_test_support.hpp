// What the record/replay and real-drive tests share: the project's binaries as child processes,
// a scratch folder per test process, and the maps of an MCAP file compared by rasterised IoU.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "pfs/grid_view.hpp"
#include "pfs/metrics.hpp"
#include "pfs_msgs/msg/PfsMapPubSubTypes.h"
#include "pfsd/dds/cdr.hpp"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/topics.hpp"
#include "pfsd/formats/mcap.hpp"
#include "support/child_process.hpp"

namespace pfsd::test {

namespace fs = std::filesystem;
inline const fs::path kBin = fs::path(PFS_BINARY_DIR) / "service";
inline const fs::path kSource = PFS_SOURCE_DIR;

using Proc = pfs_test::Proc;

/// Runs a command to its end; its exit status.
inline int run(const std::vector<std::string>& args, const fs::path& log) {
  Proc p(args, log);
  return p.wait();
}

/// The scratch folders this process made, removed when it exits (tests clean up after
/// themselves; the child processes are gone by then: every Proc is scoped to its test).
struct ScratchFolders {
  std::vector<fs::path> dirs;
  ~ScratchFolders() {
    for (const auto& d : dirs) {
      std::error_code ec;
      fs::remove_all(d, ec);
    }
  }
};
inline ScratchFolders g_scratch_folders;

/// A file name in this test process's own scratch folder.
inline fs::path scratch(const std::string& prefix, const std::string& name) {
  const fs::path d = fs::temp_directory_path() / (prefix + "-" + std::to_string(::getpid()));
  if (!fs::exists(d)) {
    fs::create_directories(d);
    g_scratch_folders.dirs.push_back(d);
  }
  return d / name;
}

/// The rt/pfs/map samples of a recording, by stamp.
inline std::map<pfs::StampNs, pfs::PfsMap> maps_of(const fs::path& file) {
  std::map<pfs::StampNs, pfs::PfsMap> out;
  mcap::Reader reader(file.string());
  std::uint16_t map_channel = 0;
  for (const auto& [id, ch] : reader.channels())
    if (ch.topic == topics::kPfsMap) map_channel = id;
  pfs_msgs::msg::PfsMap msg;
  reader.for_each_message([&](const mcap::MessageView& m) {
    if (m.channel_id != map_channel) return true;
    pfs::PfsMap map;
    if (dds::deserialize<pfs_msgs::msg::PfsMapPubSubType>(m.data, msg) &&
        !from_msg(msg, map).has_value())
      out[map.stamp_ns] = map;
    return true;
  });
  return out;
}

/// IoU of two maps' free regions, rasterised at 0.2 m on 80 m x 80 m around the map frame's
/// origin (the ego vehicle).
inline double map_iou(const pfs::PfsMap& a, const pfs::PfsMap& b) {
  static const float kUnknown = 0.5f;
  pfs::GridView view;
  view.free_probability = &kUnknown;  // geometry only
  view.width = view.height = 400;
  view.stride = 400;
  view.resolution_m = 0.2;
  view.origin_m = pfs::Vec2(-40.0, -40.0);
  cv::Mat ra, rb;
  pfs::rasterize_pfs_free(a, view, ra);
  pfs::rasterize_pfs_free(b, view, rb);
  const double inter = cv::countNonZero(ra & rb), uni = cv::countNonZero(ra | rb);
  return uni > 0 ? inter / uni : 1.0;
}

/// Maps of `live` matched by stamp with those of `offline`: how many, mean and worst IoU.
struct MapAgreement {
  int matched = 0;
  double mean_iou = 0.0;
  double worst_iou = 1.0;
  int below_99 = 0;
};
inline MapAgreement agreement(const std::map<pfs::StampNs, pfs::PfsMap>& live,
                              const std::map<pfs::StampNs, pfs::PfsMap>& offline) {
  MapAgreement a;
  double sum = 0.0;
  for (const auto& [stamp, map] : live) {
    const auto it = offline.find(stamp);
    if (it == offline.end()) continue;
    const double v = map_iou(map, it->second);
    ++a.matched;
    sum += v;
    a.worst_iou = std::min(a.worst_iou, v);
    if (v < 0.99) ++a.below_99;
  }
  a.mean_iou = a.matched > 0 ? sum / a.matched : 0.0;
  return a;
}

}  // namespace pfsd::test

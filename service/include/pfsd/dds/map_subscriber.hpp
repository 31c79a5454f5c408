// For the processes that subscribe to the map: a reader of rt/pfs/map (full maps) or of a V2V
// topic (rt/pfs/v2v, or rt/pfs/v2v/received) with the shipped QoS profiles, that checks each
// sample (conversions.hpp), builds a pfs::MapQuery from it and hands the newest one, its age and
// its frame to a callback. docs/consumers.md shows it in use.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include "pfs/map_query.hpp"
#include "pfs_msgs/msg/PfsMapPubSubTypes.h"
#include "pfs_msgs/msg/PfsMapV2VPubSubTypes.h"
#include "pfsd/dds/dds.hpp"
#include "pfsd/dds/topics.hpp"

namespace pfsd::dds {

/// One received map, ready to query. The geometry is in the map frame (for pfsd's maps: the ego
/// frame at `stamp_ns`); `map_pose_in_world` places it in `frame_id`.
struct MapUpdate {
  std::shared_ptr<const pfs::MapQuery> query;  ///< never null in a callback
  pfs::StampNs stamp_ns = 0;
  /// Receive time minus stamp (the subscriber's clock, MapSubscriberOptions::now): what the
  /// map's content is old when it reaches the callback.
  double age_s = 0.0;
  /// The world frame's name (full maps: header.frame_id). V2V samples carry no name: their pose
  /// is in the shared frame, and frame_id is MapSubscriberOptions::v2v_frame_id.
  std::string frame_id;
  pfs::Pose2 map_pose_in_world;
  bool inputs_stale = false;     ///< full maps: a sensor of the sender timed out
  std::uint32_t vehicle_id = 0;  ///< V2V samples: the sender
};

struct MapSubscriberOptions {
  enum class Source : std::uint8_t { kFullMap, kV2v };
  Source source = Source::kFullMap;
  /// Topic; "" = rt/pfs/map for kFullMap, rt/pfs/v2v for kV2v.
  std::string topic;
  /// Reader profile from the loaded XML (load_profiles); "" = the shipped one for the source
  /// (pfsd.map.reader: reliable, transient local, so a late joiner gets the latest map at once;
  /// pfsd.v2v.reader).
  std::string reader_profile;
  pfs::MapQueryOptions query;
  std::string v2v_frame_id = "shared";
  /// The clock of age_s, in the stamps' epoch; default: the system clock.
  std::function<pfs::StampNs()> now;
};

/// Thread-safety: the callback runs on a Fast DDS thread, one sample at a time, after the query
/// object is built (about 0.5 ms for a 70-point map); keep it short or hand the update off.
/// latest() may be called from any thread.
class MapSubscriber {
 public:
  using Callback = std::function<void(const MapUpdate&)>;

  /// Throws DdsError when the reader cannot be created (unknown profile, ...).
  MapSubscriber(Participant& participant, MapSubscriberOptions options, Callback callback);

  /// The newest map accepted so far (null before the first).
  std::shared_ptr<const MapUpdate> latest() const;
  std::uint64_t accepted() const { return accepted_.load(); }
  /// Samples refused by the checks (bounds, non-finite values, a V2V sample that does not decode).
  std::uint64_t rejected() const { return rejected_.load(); }
  int matched() const;
  bool wait_for_writers(int n, std::chrono::milliseconds timeout) const;

 private:
  bool build_query(MapUpdate& u);  ///< from scratch_; false (counted) when MapQuery refuses it
  void deliver(MapUpdate&& update);
  void on_full(const pfs_msgs::msg::PfsMap& msg);
  void on_v2v(const pfs_msgs::msg::PfsMapV2V& msg);

  MapSubscriberOptions options_;
  Callback callback_;
  mutable std::mutex mutex_;
  std::shared_ptr<const MapUpdate> latest_;
  std::atomic<std::uint64_t> accepted_{0}, rejected_{0};
  pfs::PfsMap scratch_;
  std::unique_ptr<Reader<pfs_msgs::msg::PfsMap, pfs_msgs::msg::PfsMapPubSubType>> full_reader_;
  std::unique_ptr<Reader<pfs_msgs::msg::PfsMapV2V, pfs_msgs::msg::PfsMapV2VPubSubType>> v2v_reader_;
};

}  // namespace pfsd::dds

#include "pfsd/dds/map_subscriber.hpp"

#include <chrono>
#include <utility>

#include "pfs/v2v_codec.hpp"
#include "pfsd/dds/conversions.hpp"

namespace pfsd::dds {

MapSubscriber::MapSubscriber(Participant& participant, MapSubscriberOptions options,
                             Callback callback)
    : options_(std::move(options)), callback_(std::move(callback)) {
  if (!options_.now) {
    options_.now = [] {
      return static_cast<pfs::StampNs>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                           std::chrono::system_clock::now().time_since_epoch())
                                           .count());
    };
  }
  const bool full = options_.source == MapSubscriberOptions::Source::kFullMap;
  if (options_.topic.empty()) options_.topic = full ? topics::kPfsMap : topics::kPfsV2v;
  if (options_.reader_profile.empty()) {
    options_.reader_profile = full ? profiles::kMapReader : profiles::kV2vReader;
  }
  if (full) {
    full_reader_ = std::make_unique<Reader<pfs_msgs::msg::PfsMap, pfs_msgs::msg::PfsMapPubSubType>>(
        participant, options_.topic, options_.reader_profile,
        [this](const pfs_msgs::msg::PfsMap& m, const fdds::SampleInfo&) { on_full(m); });
  } else {
    v2v_reader_ = std::make_unique<Reader<pfs_msgs::msg::PfsMapV2V, pfs_msgs::msg::PfsMapV2VPubSubType>>(
        participant, options_.topic, options_.reader_profile,
        [this](const pfs_msgs::msg::PfsMapV2V& m, const fdds::SampleInfo&) { on_v2v(m); });
  }
}

std::shared_ptr<const MapUpdate> MapSubscriber::latest() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return latest_;
}

int MapSubscriber::matched() const {
  return full_reader_ ? full_reader_->matched() : v2v_reader_->matched();
}

bool MapSubscriber::wait_for_writers(int n, std::chrono::milliseconds timeout) const {
  return wait_until([&] { return matched() >= n; }, timeout);
}

void MapSubscriber::deliver(MapUpdate&& update) {
  update.age_s = 1e-9 * static_cast<double>(options_.now() - update.stamp_ns);
  auto shared = std::make_shared<const MapUpdate>(std::move(update));
  {
    std::lock_guard<std::mutex> lock(mutex_);
    latest_ = shared;
  }
  accepted_.fetch_add(1);
  if (callback_) callback_(*shared);
}

bool MapSubscriber::build_query(MapUpdate& u) {
  try {
    u.query = std::make_shared<const pfs::MapQuery>(scratch_, options_.query);
    return true;
  } catch (const std::invalid_argument&) {  // a map the checks let through but MapQuery refuses
    rejected_.fetch_add(1);
    return false;
  }
}

void MapSubscriber::on_full(const pfs_msgs::msg::PfsMap& msg) {
  if (from_msg(msg, scratch_).has_value()) {
    rejected_.fetch_add(1);
    return;
  }
  MapUpdate u;
  if (!build_query(u)) return;
  u.stamp_ns = scratch_.stamp_ns;
  u.frame_id = msg.header().frame_id();
  u.map_pose_in_world = scratch_.map_pose_in_world;
  u.inputs_stale = msg.inputs_stale();
  deliver(std::move(u));
}

void MapSubscriber::on_v2v(const pfs_msgs::msg::PfsMapV2V& msg) {
  pfs::V2vHeader header;
  if (decode_msg(msg, scratch_, header).has_value()) {
    rejected_.fetch_add(1);
    return;
  }
  MapUpdate u;
  if (!build_query(u)) return;
  u.stamp_ns = header.stamp_ns;
  u.frame_id = options_.v2v_frame_id;
  u.map_pose_in_world = header.reference_pose_in_world;
  u.vehicle_id = header.vehicle_id;
  deliver(std::move(u));
}

}  // namespace pfsd::dds

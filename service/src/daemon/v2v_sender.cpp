#include "pfsd/daemon/v2v_sender.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "pfsd/daemon/tuning.hpp"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/msg_bounds.hpp"

namespace pfsd {

V2vSender::V2vSender(const DaemonConfig& config)
    : vehicle_id_(static_cast<std::uint32_t>(config.service.vehicle_id)),
      enu_(enu_frame(config.shared_frame)),
      rate_rule_(config.v2v.max_rate_hz, tuning::kV2vRateSlackNs),
      position_step_m_(config.v2v.position_step_m) {
  bytes_.reserve(tuning::kV2vPayloadReserve);
  configure(config);
}

void V2vSender::configure(const DaemonConfig& config) {
  rate_control_.configure(config.v2v.fit_to_sample, config.extractor.control_points,
                          config.v2v.min_control_points,
                          std::max(4, config.extractor.degree + 1));
}

const pfs_msgs::msg::PfsMapV2V& V2vSender::encode(
    const pfs::PfsMap& map, const std::optional<pfs::SharedPlacement>& shared) {
  pfs::V2vEncodeOptions eo;
  eo.position_step_m = position_step_m_;
  eo.max_bytes = bounds::kV2vPayloadBytes;  // the whole CDR sample within 200 bytes
  // The map frame's pose in the shared frame, as WGS84 (none: the sample says so).
  pfs::V2vSharedPose pose;
  if (shared && enu_) {
    pose = pfs::shared_pose_of(*enu_, shared->map_pose_in_shared, shared->sigma_position_m,
                               shared->sigma_yaw_rad);
  }
  last_shared_ = pose.valid;
  pfs::encode_v2v(map, vehicle_id_, pose, eo, bytes_, &report_);
  to_msg(vehicle_id_, bytes_, msg_);
  return msg_;
}

std::optional<int> V2vSender::sent(pfs::StampNs stamp_ns, bool written) {
  if (written) {
    rate_rule_.sent(stamp_ns);
    ++published_;
    if (last_shared_) ++with_shared_frame_;
    last_bytes_ = bytes_.size();
    last_error_m_ = std::max(report_.max_curve_error_m, report_.max_primitive_error_m);
    if (!report_.error_within_target) ++above_target_;
    bytes_total_ += bytes_.size();
  }

  const pfs::V2vEncodeReport& r = report_;
  const int now = rate_control_.points();
  if (!rate_control_.sample(r.error_within_target, r.coarsened, r.bytes)) return std::nullopt;
  const int next = rate_control_.points();
  const double error_mm = 1e3 * std::max(r.max_curve_error_m, r.max_primitive_error_m);
  if (rate_control_.backoff() > 0) {
    spdlog::info("V2V sample {} B, error {:.1f} mm above the target even with {} control points: "
                 "back to {}, no change for the next {} samples",
                 r.bytes, error_mm, now, next, rate_control_.backoff());
  } else {
    spdlog::info("V2V sample {} B, error {:.1f} mm{}: {} -> {} control points", r.bytes,
                 error_mm, r.error_within_target ? " with room to spare" : " above the target",
                 now, next);
  }
  return next;
}

}  // namespace pfsd

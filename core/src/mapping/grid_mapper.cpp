#include "pfs/mapping/grid_mapper.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace pfs {

namespace {
template <class Options>
void validate_section(const Options& o, const char* section) {
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string(section) + "." + e.what());
  }
}
/// Decay is applied in steps of at least this much measurement time, so a burst of samples does
/// not sweep the whole grid each time.
constexpr double kDecayStepS = 0.1;
}  // namespace

void GridMapperOptions::validate() const {
  validate_section(grid, "grid");
  validate_section(ego_motion, "ego_motion");
  validate_section(radar, "radar");
  validate_section(stereo, "stereo");
  validate_section(laser, "laser");
  validate_section(limits, "limits");
  validate_section(ground_plane, "ground_plane");
}

GridMapper::GridMapper(const GridMapperOptions& options, const Pose2& start_pose)
    : options_((options.validate(), options)),
      ego_(options_.ego_motion, start_pose),
      grid_(options_.grid),
      radar_(options_.radar, grid_),
      stereo_(options_.stereo, grid_),
      ground_(options_.ground_plane, options_.limits.max_image_pixels),
      laser_(options_.laser) {
  grid_.recenter(start_pose.position());
}

SampleError GridMapper::reject(SampleError e) {
  ++rejected_[static_cast<std::size_t>(e)];
  return e;
}

SampleError GridMapper::add_ego_motion(const EgoMotion& sample, std::optional<StampNs> now_ns) {
  const SampleError e = ego_.add(sample, now_ns);
  if (e != SampleError::kNone) reject(e);
  return e;
}

SampleError GridMapper::prepare(StampNs stamp_ns, EgoPoseResult& pose) {
  pose = ego_.pose_at(stamp_ns);
  if (!pose.ok()) return pose.error;
  // A stamp newer than anything the ego-motion history can place belongs to a history it has
  // since restarted from (a looped replay went back in time): kept, it would stop recentring
  // and decay for as long as the loop is behind it. Within one history it cannot happen: every
  // stamp kept here had a pose, and the history only grows forward.
  const auto abandoned = [&](const std::optional<StampNs>& t) {
    return t && *t > ego_.latest_stamp_ns() && !ego_.covers(*t);
  };
  if (abandoned(last_stamp_ns_)) last_stamp_ns_.reset();
  if (abandoned(last_decay_stamp_ns_)) last_decay_stamp_ns_.reset();
  // Recentre only forward in time, so a slightly late measurement does not scroll the grid back.
  if (!last_stamp_ns_ || stamp_ns >= *last_stamp_ns_) {
    grid_.recenter(pose.pose_in_world.position());
    last_stamp_ns_ = stamp_ns;
  }
  const double tau = options_.grid.decay_time_constant_s;
  if (tau > 0.0) {
    if (!last_decay_stamp_ns_) {
      last_decay_stamp_ns_ = stamp_ns;
    } else {
      const double dt_s = seconds_between(*last_decay_stamp_ns_, stamp_ns);
      if (dt_s >= kDecayStepS) {
        grid_.decay(std::exp(-dt_s / tau));
        last_decay_stamp_ns_ = stamp_ns;
      }
    }
  }
  return SampleError::kNone;
}

MapperUpdate GridMapper::insert_radar(const RadarScan& scan) {
  MapperUpdate out;
  out.error = validate_radar_scan(scan, options_.limits);
  EgoPoseResult pose;
  if (out.error == SampleError::kNone) out.error = prepare(scan.stamp_ns, pose);
  if (out.error != SampleError::kNone) {
    reject(out.error);
    return out;
  }
  const RadarUpdateStats s = radar_.insert(scan, pose.pose_in_world, pose.rates, grid_);
  out.cells_changed = s.cells_changed;
  out.detections_moving = s.detections_moving;
  out.footprint_cells = s.footprint_cells;
  return out;
}

MapperUpdate GridMapper::insert_disparity(const DisparityImage& image) {
  MapperUpdate out;
  out.error = validate_disparity_image(image, options_.limits);
  EgoPoseResult pose;
  if (out.error == SampleError::kNone) out.error = prepare(image.stamp_ns, pose);
  if (out.error != SampleError::kNone) {
    reject(out.error);
    return out;
  }
  // The camera's pose to the road as measured from this image (and those before), bounded
  // around the image's mounting; the mounting itself while disabled or not yet measured.
  const MountingPose mounting = ground_.update(image);
  const StereoUpdateStats s = stereo_.insert(image, mounting, pose.pose_in_world, grid_);
  out.cells_changed = s.cells_changed;
  return out;
}

MapperUpdate GridMapper::insert_laser(const LaserScan& scan) {
  MapperUpdate out;
  out.error = validate_laser_scan(scan, options_.limits);
  EgoPoseResult pose;
  if (out.error == SampleError::kNone) out.error = prepare(scan.stamp_ns, pose);
  if (out.error != SampleError::kNone) {
    reject(out.error);
    return out;
  }
  const LaserUpdateStats s = laser_.insert(scan, pose.pose_in_world, grid_);
  out.cells_changed = s.cells_changed;
  out.beams_no_return = s.beams_no_return;
  out.beams_discarded = s.beams_discarded;
  return out;
}

}  // namespace pfs

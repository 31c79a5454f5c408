#include "pfsd/config/daemon_config.hpp"

#include "pfsd/dds/dds.hpp"
#include "pfsd/dds/interfaces.hpp"
#include "pfsd/dds/socket_buffers.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "pfsd/config/option_table.hpp"
#include "pfsd/dds/msg_bounds.hpp"

namespace pfsd {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

const OptionTable<ServiceOptions>& service_table() {
  static const auto table = [] {
    OptionTable<ServiceOptions> t;
    t.integer("vehicle_id", &ServiceOptions::vehicle_id, 0, 4294967295LL, "",
              "this vehicle's id in V2V samples and Status")
        .integer("domain_id", &ServiceOptions::domain_id, 0, 232, "",
                 "DDS domain of the in-vehicle topics")
        .bounded_text("world_frame_id", &ServiceOptions::world_frame_id, bounds::kFrameIdChars,
                      "frame_id of the world (odometry) frame in headers (subscribers reject "
                      "a longer header frame_id)")
        .text("qos_file", &ServiceOptions::qos_file,
              "Fast DDS XML profiles; \"\" = the shipped pfsd_qos.xml (installed data dir, or "
              "config/qos/ of the source tree)")
        .choice("transport", &ServiceOptions::transport,
                {dds::kTransportNames[0], dds::kTransportNames[1], dds::kTransportNames[2]},
                "in-vehicle transport: default = UDP + shared memory, udp = UDP only (containers), "
                "loopback = UDP on 127.0.0.1 only (tests)")
        .real("status_period_s", &ServiceOptions::status_period_s, 0.05, 60, "s",
              "period of rt/pfs/status")
        .boolean("debug_grid", &ServiceOptions::debug_grid, "publish the grid on rt/pfs/grid")
        .real("debug_grid_period_s", &ServiceOptions::debug_grid_period_s, 0.05, 60, "s",
              "period of rt/pfs/grid")
        .choice("log_level", &ServiceOptions::log_level,
                {"trace", "debug", "info", "warn", "error"}, "log level")
        .integer("socket_buffer_bytes", &ServiceOptions::socket_buffer_bytes, 0, 2147483647, "B",
                 "UDP receive and send socket buffers of the in-vehicle participant; 0 = room "
                 "for two disparity images of limits.max_image_pixels (2 B a pixel, + 1/8). "
                 "Linux caps it at net.core.rmem_max / wmem_max: pfsd warns at start with the "
                 "sysctl to set");
    return t;
  }();
  return table;
}

const OptionTable<RealtimeOptions>& realtime_table() {
  static const auto table = [] {
    OptionTable<RealtimeOptions> t;
    t.integer("fifo_priority", &RealtimeOptions::fifo_priority, 0, 99, "",
              "SCHED_FIFO priority of the pipeline thread; 0 = normal scheduling")
        .integer("cpu", &RealtimeOptions::cpu, -1, 1023, "",
                 "CPU the pipeline thread is pinned to; -1 = any")
        .boolean("lock_memory", &RealtimeOptions::lock_memory,
                 "mlockall() so the pipeline never page-faults");
    return t;
  }();
  return table;
}

const OptionTable<PipelineOptions>& pipeline_table() {
  static const auto table = [] {
    OptionTable<PipelineOptions> t;
    t.real("cycle_budget_ms", &PipelineOptions::cycle_budget_ms, 0, 10000, "ms",
           "a cycle (insert + extract + publish) longer than this is counted as an overrun", true)
        .real("max_ego_wait_s", &PipelineOptions::max_ego_wait_s, 0, 5, "s",
              "how long a measurement waits for ego-motion covering its stamp (or its "
              "extrapolation horizon, ego_motion.max_extrapolation_s) before it is rejected")
        .real("radar_timeout_s", &PipelineOptions::radar_timeout_s, 0, 60, "s",
              "radar silent longer than this is reported stale", true)
        .real("stereo_timeout_s", &PipelineOptions::stereo_timeout_s, 0, 60, "s",
              "stereo camera silent longer than this is reported stale", true)
        .real("ego_timeout_s", &PipelineOptions::ego_timeout_s, 0, 60, "s",
              "ego-motion silent longer than this is reported stale", true)
        .boolean("stereo_required", &PipelineOptions::stereo_required,
                 "when false, a vehicle without a stereo camera is not degraded")
        .boolean("radar_required", &PipelineOptions::radar_required,
                 "when false, a vehicle without radar is not degraded (a camera-only vehicle: "
                 "images make the maps while no scan arrives)")
        .real("radar_expected_rate_hz", &PipelineOptions::radar_expected_rate_hz, 0, 10000, "Hz",
              "scans per second the radar sends; fewer accepted than min_rate_fraction of it "
              "over rate_window_s: degraded (Status inputs[].rate_low); 0 = not judged")
        .real("stereo_expected_rate_hz", &PipelineOptions::stereo_expected_rate_hz, 0, 10000,
              "Hz", "images per second the camera sends (as radar_expected_rate_hz): a camera "
              "losing images is degraded, not silently stale; 0 = not judged")
        .real("ego_expected_rate_hz", &PipelineOptions::ego_expected_rate_hz, 0, 10000, "Hz",
              "ego-motion samples per second (as radar_expected_rate_hz); 0 = not judged")
        .real("min_rate_fraction", &PipelineOptions::min_rate_fraction, 0, 1, "",
              "an input whose accepted rate is below this fraction of its expected rate is low")
        .real("rate_window_s", &PipelineOptions::rate_window_s, 0.1, 600, "s",
              "rates are judged over windows at least this long (from an input's first sample)",
              true)
        .integer("input_queue_slots", &PipelineOptions::input_queue_slots, 2, 64, "",
                 "preallocated slots per sensor topic (ego-motion gets 16 times as many)")
        .boolean("check_future_stamps", &PipelineOptions::check_future_stamps,
                 "reject ego-motion stamped ahead of the wall clock (turn off for replays "
                 "faster than real time)")
        .real("max_map_rate_hz", &PipelineOptions::max_map_rate_hz, 0, 1000, "Hz",
              "at most this many maps per second of measurement time (by stamp): a scan within "
              "1 / rate of the last map is inserted into the grid but makes no map; 0 = one map "
              "per scan");
    return t;
  }();
  return table;
}

const OptionTable<V2vOptions>& v2v_table() {
  static const auto table = [] {
    OptionTable<V2vOptions> t;
    t.boolean("enabled", &V2vOptions::enabled, "publish rt/pfs/v2v")
        .choice("radio", &V2vOptions::radio, {"in_process", "separate"},
                "where the V2V participant lives: in_process (pfsd's), or separate (the radio "
                "process pfsd-radio, started with this same file: a crash or hang on the radio "
                "side leaves the maps flowing; docs/security.md)")
        .integer("domain_id", &V2vOptions::domain_id, 0, 232, "", "DDS domain of the V2V network")
        .text("participant_profile", &V2vOptions::participant_profile,
              "participant profile of the V2V participant (UDP only)")
        .text("interfaces", &V2vOptions::interfaces,
              "network interfaces (names or IPv4 addresses, comma-separated) the V2V participant "
              "sends on and receives from: the radio; \"\" = every interface. One that this host "
              "does not have is an error at start, with the list of those it has")
        .integer("bandwidth_bytes_per_s", &V2vOptions::bandwidth_bytes_per_s, 100, 10000000,
                 "B/s", "flow-controller limit of the V2V writer (CAN: 50 kB/s)")
        .integer("max_message_size", &V2vOptions::max_message_size, 400, 65500, "B",
                 "UDP datagram size of the V2V participant; equal on every vehicle")
        .real("position_step_m", &V2vOptions::position_step_m, 0.001, 0.1, "m",
              "finest control-point lattice step (nearest points: error <= step / sqrt(3), "
              "0.033 gives 1.9 cm); a map that does not fit 188 B is sent coarser with a "
              "curve search (docs/v2v-format.md)")
        .real("max_rate_hz", &V2vOptions::max_rate_hz, 0, 100, "Hz",
              "at most this many samples per second, by map stamp; 0 = one per map")
        .boolean("subscribe", &V2vOptions::subscribe, "receive and count other vehicles' samples")
        .integer("max_vehicles", &V2vOptions::max_vehicles, 1, 4096, "",
                 "other vehicles the V2V reader keeps apart (its DDS instances: max_instances, "
                 "max_samples = max_vehicles x history depth); beyond them a new vehicle is not "
                 "heard until one goes away")
        .boolean("fit_to_sample", &V2vOptions::fit_to_sample,
                 "while a sample misses its 1.91 cm target within 188 B, give the maps fewer "
                 "control points (full map and sample stay one map; docs/pfsd.md)")
        .integer("min_control_points", &V2vOptions::min_control_points, 4, 255, "",
                 "fit_to_sample goes no lower than this (at or above "
                 "extractor.control_points: never lowered)");
    return t;
  }();
  return table;
}

const OptionTable<V2vReceiveOptions>& receive_table() {
  static const auto table = [] {
    using R = V2vReceiveOptions;
    OptionTable<R> t;
    t.boolean("publish", &R::publish,
              "publish other vehicles' maps, placed in our odometry frame, on "
              "rt/pfs/v2v/received (needs shared_frame; docs/v2v.md)")
        .integer("max_vehicles", &R::max_vehicles, 1, 1024, "",
                 "vehicles whose latest placed map is kept; when full the stalest goes (a flood "
                 "of forged ids cannot grow memory or pipeline time)")
        .real("max_age_s", &R::max_age_s, 0, 60, "s",
              "a sample stamped longer ago than this (wall clock = the shared GNSS clock) is "
              "rejected (too_old)", true)
        .real("max_future_s", &R::max_future_s, 0, 10, "s",
              "a sample stamped further ahead of our clock is rejected (stamp_in_future)")
        .real("max_distance_m", &R::max_distance_m, 0, 100000, "m",
              "a sender's map frame farther than this from our vehicle is rejected (too_far)",
              true)
        .real("max_sigma_position_m", &R::max_sigma_position_m, 0, 1000, "m",
              "a sender whose shared-frame position class is above this is rejected "
              "(uncertain)", true)
        .real("max_sigma_yaw_rad", &R::max_sigma_yaw_rad, 0, 3.2, "rad",
              "a sender whose heading class is above this is rejected (uncertain)", true)
        .integer("queue_slots", &R::queue_slots, 1, 256, "",
                 "decoded samples waiting for the pipeline thread (the oldest goes when full)");
    return t;
  }();
  return table;
}

const OptionTable<SharedFrameConfig>& shared_frame_table() {
  static const auto table = [] {
    using S = SharedFrameConfig;
    OptionTable<S> t;
    t.boolean("enabled", &S::enabled,
              "this vehicle has a shared frame: it reads rt/vehicle/global_pose (ENU around the "
              "origin below), sends its V2V samples in WGS84 and places received maps")
        .real("latitude_deg", &S::latitude_deg, -90, 90, "deg",
              "WGS84 latitude of the ENU origin (the same on every vehicle)")
        .real("longitude_deg", &S::longitude_deg, -180, 180, "deg",
              "WGS84 longitude of the ENU origin")
        .real("altitude_m", &S::altitude_m, -1000, 10000, "m",
              "ellipsoidal height of the ENU origin")
        .bounded_text("frame_id", &S::frame_id, bounds::kFrameIdChars,
                      "header.frame_id the global poses must carry (another: frame_mismatch)")
        .real("timeout_s", &S::timeout_s, 0, 60, "s",
              "global pose silent longer than this is reported stale", true)
        .integer("queue_slots", &S::queue_slots, 1, 1024, "",
                 "preallocated slots of the global pose input")
        .real("max_sigma_m", &S::max_sigma_m, 0, 1000, "m",
              "a global pose whose position sigma (larger axis) is above this is rejected "
              "(uncertain)", true)
        .real("max_age_s", &S::max_age_s, 0, 600, "s",
              "the fit is stale once its newest global pose is older than this; maps then "
              "have no shared frame", true)
        .real("window_s", &S::window_s, 0, 3600, "s",
              "global poses within this of the newest enter the fit", true)
        .integer("max_pairs", &S::max_pairs, 1, 10000, "", "at most this many in the fit")
        .real("gate_sigma", &S::gate_sigma, 0, 100, "",
              "a global pose off the fit by more than this many sigmas (its own and the fit's) "
              "plus gate_floor_m is rejected (outlier)", true)
        .real("gate_floor_m", &S::gate_floor_m, 0, 1000, "m",
              "the gate's allowance for odometry drift inside the window")
        .integer("restart_confirm_samples", &S::restart_confirm_samples, 1, 10000, "",
                 "this many consecutive outliers that agree with one another restart the fit "
                 "(at most max_pairs)")
        .real("drift_fraction", &S::drift_fraction, 0, 1, "",
              "odometry position drift per metre travelled that weights older poses down "
              "(above the odometry's own: a rigid fit cannot follow a drifting track)")
        .real("yaw_drift_rad_per_m", &S::yaw_drift_rad_per_m, 0, 1, "rad/m",
              "odometry yaw drift per metre travelled that weights older poses down");
    return t;
  }();
  return table;
}

const OptionTable<CooperativeConfig>& cooperative_table() {
  static const auto table = [] {
    using C = CooperativeConfig;
    OptionTable<C> t;
    t.boolean("enabled", &C::enabled,
              "publish rt/pfs/map/cooperative: the received maps (v2v.receive, shared_frame) "
              "fused into a copy of the ego grid; the ego map stays ego-only (docs/v2v.md)")
        .real("free_log_odds", &C::free_log_odds, 0, 10, "",
              "free evidence a fresh, exactly placed received free cell adds")
        .real("obstacle_log_odds", &C::obstacle_log_odds, 0, 10, "",
              "occupied evidence a fresh received obstacle cell adds")
        .real("age_time_constant_s", &C::age_time_constant_s, 0, 3600, "s",
              "a received map's weight is exp(-age / this)", true)
        .real("max_age_s", &C::max_age_s, 0, 60, "s", "older received maps add nothing")
        .real("sigma_reference_m", &C::sigma_reference_m, 0, 100, "m",
              "a received map's weight is 1 / (1 + (placement sigma / this)^2)", true)
        .real("max_sigma_m", &C::max_sigma_m, 0, 100, "m",
              "maps placed with a larger sigma add nothing")
        .real("margin_sigmas", &C::margin_sigmas, 0, 10, "",
              "received free space is shrunk by this many placement sigmas")
        .real("ego_occupied_below", &C::ego_occupied_below, 0, 0.5, "",
              "a cell the ego grid has below this free probability is never changed")
        .real("ego_clearance_m", &C::ego_clearance_m, 0, 100, "m",
              "nothing received is written this close to the ego")
        .integer("max_maps", &C::max_maps, 1, 1024, "",
                 "received maps fused per ego map at most (the freshest first)");
    return t;
  }();
  return table;
}


const OptionTable<LaserInputOptions>& laser_table() {
  static const auto table = [] {
    OptionTable<LaserInputOptions> t;
    t.boolean("enabled", &LaserInputOptions::enabled,
              "subscribe to rt/sensors/laser/scan (sensor_msgs/LaserScan; one laser, its "
              "mounting below: the message's frame_id is not looked up)")
        .real("timeout_s", &LaserInputOptions::timeout_s, 0, 60, "s",
              "laser silent longer than this is reported stale", true)
        .boolean("required", &LaserInputOptions::required,
                 "when false, a vehicle without the laser is not degraded");
    return t;
  }();
  return table;
}

// laser.mounting: R = Rz(yaw) Ry(pitch) Rx(roll), as every MountingPose.
const OptionTable<pfs::MountingPose>& mounting_table() {
  static const auto table = [] {
    using M = pfs::MountingPose;
    constexpr double kTurn = 2.0 * M_PI;
    OptionTable<M> t;
    t.real("x_m", &M::x_m, -100, 100, "m", "forward of the vehicle origin (rear-axle centre)")
        .real("y_m", &M::y_m, -100, 100, "m", "to the left")
        .real("z_m", &M::z_m, -100, 100, "m", "above the ground (not used by the planar model)")
        .real("roll_rad", &M::roll_rad, -kTurn, kTurn, "rad",
              "about x; pi = mounted upside down (mirrors the bearings)")
        .real("pitch_rad", &M::pitch_rad, -kTurn, kTurn, "rad",
              "about y; beams are projected onto the ground plane")
        .real("yaw_rad", &M::yaw_rad, -kTurn, kTurn, "rad",
              "about z, counter-clockwise; 0 = looking forward");
    return t;
  }();
  return table;
}

const OptionTable<pfs::OccupancyGridOptions>& grid_table() {
  static const auto table = [] {
    OptionTable<pfs::OccupancyGridOptions> t;
    t.real("size_x_m", &pfs::OccupancyGridOptions::size_x_m, 0, 1000, "m",
           "grid extent along world x", true)
        .real("size_y_m", &pfs::OccupancyGridOptions::size_y_m, 0, 1000, "m",
              "grid extent along world y", true)
        .real("resolution_m", &pfs::OccupancyGridOptions::resolution_m, 0, 10, "m",
              "cell size", true)
        .real("min_occupancy_probability", &pfs::OccupancyGridOptions::min_occupancy_probability,
              0, 0.5, "", "clamp: the most free a cell can get", true)
        .real("max_occupancy_probability", &pfs::OccupancyGridOptions::max_occupancy_probability,
              0.5, 1, "", "clamp: the most occupied a cell can get")
        .real("decay_time_constant_s", &pfs::OccupancyGridOptions::decay_time_constant_s, 0,
              kInf, "s", "decay of evidence toward unknown; 0 = none");
    return t;
  }();
  return table;
}

const OptionTable<pfs::EgoMotionOptions>& ego_table() {
  static const auto table = [] {
    OptionTable<pfs::EgoMotionOptions> t;
    t.integer("history_size_samples", &pfs::EgoMotionOptions::history_size_samples, 16, 1000000,
              "", "ego-motion samples kept (1024 = about 10 s at 100 Hz)")
        .real("max_gap_s", &pfs::EgoMotionOptions::max_gap_s, 0, 60, "s",
              "a larger gap between samples is reported, not integrated", true)
        .real("max_jump_s", &pfs::EgoMotionOptions::max_jump_s, 0, 1e9, "s",
              "a forward gap up to this restarts the history at once; a larger jump, or a "
              "stamp going back, only once restart_confirm_samples samples continue it "
              "(stamp_jump / stamp_backwards until then); at least max_gap_s",
              true)
        .integer("restart_confirm_samples", &pfs::EgoMotionOptions::restart_confirm_samples, 1,
                 1000, "",
                 "consecutive samples that confirm a jump or a step back as a restarted source "
                 "(a looped replay); 1 = believe one sample")
        .real("max_future_s", &pfs::EgoMotionOptions::max_future_s, 0, 60, "s",
              "tolerance for stamps ahead of the wall clock")
        .real("max_extrapolation_s", &pfs::EgoMotionOptions::max_extrapolation_s, 0, 0.5, "s",
              "a measurement up to this much newer than the newest ego-motion sample is placed "
              "with the CTRV-extrapolated pose at once instead of waiting; 0 = always wait")
        .real("max_speed_mps", &pfs::EgoMotionOptions::max_speed_mps, 0, 200, "m/s",
              "|speed| above this: sample rejected", true)
        .real("max_yaw_rate_radps", &pfs::EgoMotionOptions::max_yaw_rate_radps, 0, 100, "rad/s",
              "|yaw rate| above this: sample rejected", true);
    return t;
  }();
  return table;
}

const OptionTable<pfs::RadarModelOptions>& radar_table() {
  static const auto table = [] {
    using R = pfs::RadarModelOptions;
    OptionTable<R> t;
    t.real("hit_probability", &R::hit_probability, 0.5, 1, "",
           "occupancy probability at a detection's centre", true)
        .real("miss_probability", &R::miss_probability, 0, 0.5, "",
              "occupancy probability of a cell a beam crossed", true)
        .real("occupied_extent_sigma", &R::occupied_extent_sigma, 0, 10, "sigma",
              "occupied evidence spreads as a Gaussian, cut at this many sigma", true)
        .real("free_margin_sigma", &R::free_margin_sigma, 0, 10, "sigma",
              "free evidence stops this many range sigma before a detection")
        .real("min_range_sigma_m", &R::min_range_sigma_m, 0, 10, "m",
              "lower bound of the range accuracy", true)
        .real("min_azimuth_sigma_rad", &R::min_azimuth_sigma_rad, 0, 1, "rad",
              "lower bound of the azimuth accuracy", true)
        .real("beam_half_width_rad", &R::beam_half_width_rad, 0, 0.5, "rad",
              "a detection hides what lies behind it within this angle of its azimuth")
        .boolean("free_when_no_detection", &R::free_when_no_detection,
                 "beams in the field of view that no detection shadows are weakly free up to the range below")
        .real("no_detection_free_range_m", &R::no_detection_free_range_m, 0, 1000, "m",
              "range of that free space; 0 = the scan's range_max_m")
        .real("no_detection_miss_probability", &R::no_detection_miss_probability, 0, 0.5, "",
              "occupancy probability of a cell on a beam that saw nothing (at least miss_probability)", true)
        .integer("detection_list_capacity", &R::detection_list_capacity, 0, 100000, "",
                 "a scan with this many detections is a full, truncated list: its empty beams are free only up to its farthest detection; 0 = never")
        .real("moving_range_rate_threshold_mps", &R::moving_range_rate_threshold_mps, 0, 100,
              "m/s", "drop detections whose ego-compensated range rate exceeds this; 0 = keep all");
    return t;
  }();
  return table;
}

const OptionTable<pfs::LaserModelOptions>& laser_model_table() {
  static const auto table = [] {
    using L = pfs::LaserModelOptions;
    OptionTable<L> t;
    t.real("hit_probability", &L::hit_probability, 0.5, 1, "",
           "occupancy probability of a return's cell", true)
        .real("miss_probability", &L::miss_probability, 0, 0.5, "",
              "occupancy probability of a cell a beam crossed", true)
        .real("free_margin_m", &L::free_margin_m, 0, 10, "m",
              "free evidence stops this far before a return")
        .real("max_range_m", &L::max_range_m, 0, 1000, "m",
              "readings are used up to this range: a farther return is free up to it and not "
              "occupied",
              true)
        .boolean("free_beyond_range", &L::free_beyond_range,
                 "a beam with no return (at or beyond range_max, or +inf) is free up to "
                 "min(range_max, max_range_m); false: it changes nothing");
    return t;
  }();
  return table;
}

const OptionTable<pfs::StereoModelOptions>& stereo_table() {
  static const auto table = [] {
    using S = pfs::StereoModelOptions;
    OptionTable<S> t;
    t.real("hit_probability", &S::hit_probability, 0.5, 1, "",
           "occupancy probability of an obstacle cell", true)
        .real("miss_probability", &S::miss_probability, 0, 0.5, "",
              "occupancy probability of a free cell", true)
        .real("ground_tolerance_m", &S::ground_tolerance_m, 0, 5, "m",
              "|height| up to this is ground")
        .real("obstacle_min_height_m", &S::obstacle_min_height_m, 0, 10, "m",
              "lowest height of an obstacle point")
        .real("obstacle_max_height_m", &S::obstacle_max_height_m, 0, 20, "m",
              "higher points (bridges, branches) are ignored")
        .real("min_depth_m", &S::min_depth_m, 0, 100, "m", "nearer points are skipped")
        .real("max_depth_m", &S::max_depth_m, 0, 500, "m", "farther points are skipped", true)
        .real("disparity_sigma_px", &S::disparity_sigma_px, 0, 10, "px",
              "disparity noise: sigma_z = z^2 / (f b) sigma_d", true)
        .real("free_margin_sigma", &S::free_margin_sigma, 0, 10, "sigma",
              "a column's free ray stops this many sigma_z before its first obstacle")
        .integer("pixel_step", &S::pixel_step, 1, 64, "px", "use every n-th pixel in u and v");
    return t;
  }();
  return table;
}

const OptionTable<pfs::GroundPlaneOptions>& ground_plane_table() {
  static const auto table = [] {
    using G = pfs::GroundPlaneOptions;
    OptionTable<G> t;
    t.boolean("enabled", &G::enabled,
              "measure the stereo camera's pitch, roll and height above the road from each "
              "image's road pixels and map with them instead of the images' mounting "
              "(docs/grid-mapping.md, \"Ground plane\")")
        .real("max_pitch_deviation_rad", &G::max_pitch_deviation_rad, 0, 0.5, "rad",
              "an estimate further than this from the image's mounting pitch is implausible: "
              "rejected and counted (Status.ground_plane_rejected)", true)
        .real("max_roll_deviation_rad", &G::max_roll_deviation_rad, 0, 0.5, "rad",
              "the same for roll", true)
        .real("max_height_deviation_m", &G::max_height_deviation_m, 0, 5, "m",
              "the same for the height above the road (the mounting's z_m)", true)
        .real("min_depth_m", &G::min_depth_m, 0, 1000, "m", "road pixels nearer are not used",
              true)
        .real("max_depth_m", &G::max_depth_m, 0, 1000, "m", "road pixels farther are not used",
              true)
        .real("inlier_tolerance_px", &G::inlier_tolerance_px, 0, 100, "px",
              "disparity residual of a road pixel in the final fit", true)
        .integer("pixel_step", &G::pixel_step, 1, 64, "px", "use every n-th pixel in u and v")
        .integer("min_inliers", &G::min_inliers, 3, 10000000, "",
                 "fewer road pixels: the image gives no estimate (the previous one stays)")
        .real("smoothing_weight", &G::smoothing_weight, 0, 1, "",
              "weight of a new image's estimate in the smoothed one; 1 = none", true);
    return t;
  }();
  return table;
}

const OptionTable<pfs::SampleLimits>& limits_table() {
  static const auto table = [] {
    using L = pfs::SampleLimits;
    OptionTable<L> t;
    t.integer("max_detections", &L::max_detections, 1, 4096, "", "detections per radar scan")
        .integer("max_image_pixels", &L::max_image_pixels, 1, 4194304, "px",
                 "width x height of a disparity image (also the preallocated slot size)")
        .integer("max_image_width", &L::max_image_width, 1, 16384, "px",
                 "columns of a disparity image (bounds the stereo model's per-column buffers)")
        .integer("max_image_height", &L::max_image_height, 1, 16384, "px",
                 "rows of a disparity image (bounds the stereo model's per-row buffers)")
        .real("max_range_m", &L::max_range_m, 0, 10000, "m",
              "upper bound for a scan's range_max_m", true)
        .real("fov_tolerance_rad", &L::fov_tolerance_rad, 0, 0.1, "rad",
              "slack at the field-of-view edge")
        .integer("max_laser_beams", &L::max_laser_beams, 1,
                 static_cast<long long>(bounds::kLaserBeams), "",
                 "beams per laser scan (the message's ranges are unbounded; a longer scan is "
                 "rejected)")
        .real("max_laser_range_m", &L::max_laser_range_m, 0, 10000, "m",
              "upper bound for a laser scan's range_max", true)
        .real("max_range_accuracy_m", &L::max_range_accuracy_m, 0, 100, "m",
              "a radar scan with a coarser range accuracy is rejected (accuracy_out_of_limits): "
              "the accuracies set each detection's footprint, so they bound a scan's cost",
              true)
        .real("max_azimuth_accuracy_rad", &L::max_azimuth_accuracy_rad, 0, M_PI, "rad",
              "a radar scan with a coarser azimuth accuracy is rejected (accuracy_out_of_limits)",
              true);
    return t;
  }();
  return table;
}

template <class T>
void read_section(YamlMap& root, const char* name, const OptionTable<T>& table, T& out) {
  YamlMap section = root.get_map(name);
  table.read(section, out);
  section.finish();
}

template <class F>
void check(YamlMap& root, const char* section, F&& validate) {
  try {
    validate();
  } catch (const std::invalid_argument& e) {
    throw root.error(section, e.what());
  }
}

void append_table(std::ostringstream& s, const std::string& section,
                  const std::vector<OptionDescriptor>& rows) {
  s << "\n## `" << section << "`\n\n| key | type | unit | range | default | description |\n"
    << "|---|---|---|---|---|---|\n";
  for (const auto& r : rows) {
    s << "| `" << r.key << "` | " << r.type << " | " << r.unit << " | " << r.range << " | `"
      << r.default_value << "` | " << r.description << " |\n";
  }
}

/// `depth` 1: a mapping nested in the section written just before (laser.mounting).
void append_yaml(std::ostringstream& s, const std::string& section,
                 const std::vector<OptionDescriptor>& rows, int depth = 0) {
  const std::string indent(2 * static_cast<std::size_t>(depth), ' ');
  s << (depth == 0 ? "\n" : "") << indent << section << ":\n";
  for (const auto& r : rows) {
    s << indent << "  " << r.key << ": "
      << (r.default_value.empty() ? "\"\"" : r.default_value);
    s << "  # " << (r.unit.empty() ? "" : "[" + r.unit + "] ") << r.description << "\n";
  }
}

}  // namespace

const OptionTable<pfs::MountingPose>& mounting_option_table() { return mounting_table(); }

DaemonConfig load_daemon_config(const std::string& path) {
  return daemon_config_from_text(read_config_text(path), path);
}

DaemonConfig daemon_config_from_text(const std::string& text, const std::string& path) {
  DaemonConfig c;
  c.path = path;
  const YAML::Node node = parse_yaml_text(text, path);
  // An empty file (or one of comments only) is more likely a truncated copy than a wish for
  // every default; on SIGHUP it would silently reset every reloadable section.
  if (node.IsNull()) {
    throw ConfigError(path, 0, "", "the file is empty: write `{}` for all defaults");
  }
  YamlMap root(node, path);
  read_section(root, "service", service_table(), c.service);
  read_section(root, "realtime", realtime_table(), c.realtime);
  read_section(root, "pipeline", pipeline_table(), c.pipeline);
  {
    YamlMap section = root.get_map("v2v");
    v2v_table().read(section, c.v2v);
    YamlMap receive = section.get_map("receive");
    receive_table().read(receive, c.v2v.receive);
    receive.finish();
    section.finish();
  }
  read_section(root, "shared_frame", shared_frame_table(), c.shared_frame);
  read_section(root, "cooperative", cooperative_table(), c.cooperative);
  {
    YamlMap section = root.get_map("laser");
    laser_table().read(section, c.laser);
    YamlMap mounting = section.get_map("mounting");
    mounting_table().read(mounting, c.laser.mounting);
    mounting.finish();
    section.finish();
  }
  {
    YamlMap section = root.get_map("radar");
    read_radar_options(section, c.radar);
    section.finish();
  }
  read_section(root, "grid", grid_table(), c.mapping.grid);
  read_section(root, "ego_motion", ego_table(), c.mapping.ego_motion);
  read_section(root, "radar_model", radar_table(), c.mapping.radar);
  read_section(root, "stereo_model", stereo_table(), c.mapping.stereo);
  read_section(root, "laser_model", laser_model_table(), c.mapping.laser);
  read_section(root, "limits", limits_table(), c.mapping.limits);
  read_section(root, "ground_plane", ground_plane_table(), c.mapping.ground_plane);
  {
    YamlMap section = root.get_map("extractor");
    c.extractor = read_extractor_options(section);
    section.finish();
  }
  root.finish();
  check(root, "v2v", [&] {
    c.v2v.interface_addresses =
        dds::resolve_interfaces(dds::split_list(c.v2v.interfaces), dds::host_interfaces());
  });
  check(root, "grid", [&] { c.mapping.validate(); });
  check(root, "cooperative", [&] {
    (void)pfs::CooperativeMapper(cooperative_options(c.cooperative), pfs::ExtractorOptions{});
  });
  check(root, "shared_frame", [&] {
    shared_frame_options(c.shared_frame).validate();
    (void)enu_frame(c.shared_frame);
  });
  check(root, "extractor", [&] { pfs::validate(c.extractor); });
  if (c.extractor.vehicle_radius_m < c.mapping.grid.resolution_m) {
    throw root.error("extractor", "vehicle_radius_m is smaller than one grid cell");
  }
  return c;
}

std::string config_reference_markdown() {
  std::ostringstream s;
  s << "# Configuration reference\n\n"
       "Generated from the option tables in `service/src/config/daemon_config.cpp` and "
       "`service/src/config/extractor_config.cpp` by `pfsd --print-config-reference`; a test fails "
       "when this file differs from the generated text. Every key is optional: an absent key "
       "keeps its default. An unknown key, a key given twice, a wrong type or a value out of "
       "range is an error naming file, line and key (exit status 2), and so is a file that is "
       "empty (write `{}` for all defaults), a directory or larger than 1 MiB. `pfsd "
       "--check-config FILE` checks a file, and the QoS profiles file it names, without "
       "starting. SIGHUP reloads the `extractor` section, "
       "`pipeline.cycle_budget_ms`, `v2v.fit_to_sample` and `v2v.min_control_points`; other "
       "sections need a restart.\n";
  append_table(s, "service", service_table().describe());
  append_table(s, "realtime", realtime_table().describe());
  append_table(s, "pipeline", pipeline_table().describe());
  append_table(s, "v2v", v2v_table().describe());
  append_table(s, "v2v.receive", receive_table().describe());
  append_table(s, "shared_frame", shared_frame_table().describe());
  append_table(s, "cooperative", cooperative_table().describe());
  append_table(s, "laser", laser_table().describe());
  append_table(s, "laser.mounting", mounting_table().describe());
  append_table(s, "radar", radar_input_table().describe());
  append_table(s, "radar.sensors[]", radar_sensor_table().describe());
  s << "\nEach entry also has a `mounting` (the keys of `laser.mounting`). A `sensors` list in "
       "the file replaces the default one, which lists the radars of pfs sim's scenes "
       "(`pfsd --print-default-config` shows them). A scan agrees with its sensor when its "
       "mounting is within the tolerances, its FOV at most the sensor's and its range limits "
       "within the sensor's; else it is rejected (geometry_mismatch).\n";
  append_table(s, "grid", grid_table().describe());
  append_table(s, "ego_motion", ego_table().describe());
  append_table(s, "radar_model", radar_table().describe());
  append_table(s, "stereo_model", stereo_table().describe());
  append_table(s, "laser_model", laser_model_table().describe());
  append_table(s, "limits", limits_table().describe());
  append_table(s, "ground_plane", ground_plane_table().describe());
  append_table(s, "extractor", extractor_option_descriptors());
  return s.str();
}

std::string default_config_yaml() {
  std::ostringstream s;
  s << "# pfsd configuration: the defaults (the paper's Table II for the extractor).\n"
       "# Generated by `pfsd --print-default-config`; docs/configuration.md describes each key.\n";
  append_yaml(s, "service", service_table().describe());
  append_yaml(s, "realtime", realtime_table().describe());
  append_yaml(s, "pipeline", pipeline_table().describe());
  append_yaml(s, "v2v", v2v_table().describe());
  append_yaml(s, "receive", receive_table().describe(), 1);
  append_yaml(s, "shared_frame", shared_frame_table().describe());
  append_yaml(s, "cooperative", cooperative_table().describe());
  append_yaml(s, "laser", laser_table().describe());
  append_yaml(s, "mounting", mounting_table().describe(), 1);
  append_yaml(s, "radar", radar_input_table().describe());
  s << radar_sensors_yaml(RadarInputOptions{}.sensors);
  append_yaml(s, "grid", grid_table().describe());
  append_yaml(s, "ego_motion", ego_table().describe());
  append_yaml(s, "radar_model", radar_table().describe());
  append_yaml(s, "stereo_model", stereo_table().describe());
  append_yaml(s, "laser_model", laser_model_table().describe());
  append_yaml(s, "limits", limits_table().describe());
  append_yaml(s, "ground_plane", ground_plane_table().describe());
  append_yaml(s, "extractor", extractor_option_descriptors());
  return s.str();
}

pfs::MapPipelineOptions pipeline_options(const DaemonConfig& c) {
  pfs::MapPipelineOptions o;
  o.mapping = c.mapping;
  o.extractor = c.extractor;
  o.max_ego_wait_s = c.pipeline.max_ego_wait_s;
  o.scan_timeout_s = c.pipeline.radar_timeout_s;
  // Every slot of every sensor may be waiting at once.
  o.max_pending = static_cast<std::size_t>(c.pipeline.input_queue_slots) * 4;
  o.max_map_rate_hz = c.pipeline.max_map_rate_hz;
  o.shared_frame = shared_frame_options(c.shared_frame);
  return o;
}

std::optional<pfs::geo::EnuFrame> enu_frame(const SharedFrameConfig& c) {
  if (!c.enabled) return std::nullopt;
  return pfs::geo::EnuFrame(pfs::geo::Wgs84{c.latitude_deg, c.longitude_deg, c.altitude_m});
}

pfs::CooperativeOptions cooperative_options(const CooperativeConfig& c) {
  pfs::CooperativeOptions o;
  o.free_log_odds = c.free_log_odds;
  o.obstacle_log_odds = c.obstacle_log_odds;
  o.age_time_constant_s = c.age_time_constant_s;
  o.max_age_s = c.max_age_s;
  o.sigma_reference_m = c.sigma_reference_m;
  o.max_sigma_m = c.max_sigma_m;
  o.margin_sigmas = c.margin_sigmas;
  o.ego_occupied_below = c.ego_occupied_below;
  o.ego_clearance_m = c.ego_clearance_m;
  o.max_maps = static_cast<std::size_t>(c.max_maps);
  return o;
}

pfs::SharedFrameOptions shared_frame_options(const SharedFrameConfig& c) {
  pfs::SharedFrameOptions o;
  o.window_s = c.window_s;
  o.max_pairs = static_cast<std::size_t>(c.max_pairs);
  o.max_sigma_m = c.max_sigma_m;
  o.max_age_s = c.max_age_s;
  o.gate_sigma = c.gate_sigma;
  o.gate_floor_m = c.gate_floor_m;
  o.restart_confirm_samples = static_cast<std::size_t>(c.restart_confirm_samples);
  o.drift_fraction = c.drift_fraction;
  o.yaw_drift_rad_per_m = c.yaw_drift_rad_per_m;
  return o;
}

std::uint32_t in_vehicle_socket_buffer_bytes(const DaemonConfig& c) {
  if (c.service.socket_buffer_bytes > 0)
    return static_cast<std::uint32_t>(c.service.socket_buffer_bytes);
  return dds::socket_buffer_for_images(c.mapping.limits.max_image_pixels);
}

pfs::PfsMapParameters map_parameters(const DaemonConfig& c) {
  return {c.extractor.attribution_ray_length_m, c.mapping.grid.resolution_m,
          c.extractor.vehicle_radius_m, c.extractor.free_threshold};
}

}  // namespace pfsd

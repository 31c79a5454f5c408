// The daemon's configuration: one YAML file (config/pfsd.yaml ships the defaults), one typed
// section per component. Every key is described by the same tables that read it, so the
// reference in docs/configuration.md is generated (`pfsd --print-config-reference`) and a test
// fails when it drifts.
#pragma once

#include "pfs/pipeline/map_pipeline.hpp"
#include "pfs/cooperative.hpp"
#include "pfs/geo.hpp"
#include "pfs/pfs_map.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "pfs/extract/extractor.hpp"
#include "pfs/mapping/grid_mapper.hpp"
#include "pfsd/config/extractor_config.hpp"
#include "pfsd/config/radar_config.hpp"
#include "pfsd/daemon/lifecycle.hpp"

namespace pfsd {

struct ServiceOptions {
  std::uint32_t vehicle_id = 1;       ///< this vehicle's id in V2V samples and Status
  int domain_id = 0;                  ///< DDS domain of the in-vehicle topics
  std::string world_frame_id = "odom";
  std::string qos_file = "";          ///< "" = the shipped config/qos/pfsd_qos.xml
  std::string transport = "default";  ///< default (UDP + shared memory) | udp | loopback
  double status_period_s = 1.0;
  bool debug_grid = false;            ///< publish rt/pfs/grid
  double debug_grid_period_s = 1.0;
  std::string log_level = "info";
  /// UDP receive/send socket buffers of the in-vehicle participant; 0 = room for two images of
  /// limits.max_image_pixels (in_vehicle_socket_buffer_bytes).
  std::int64_t socket_buffer_bytes = 0;
};

struct PipelineOptions {
  double cycle_budget_ms = 20.0;      ///< a cycle longer than this is counted as an overrun
  double max_ego_wait_s = 0.05;       ///< wait this long for ego-motion covering a measurement
  double radar_timeout_s = 0.5;       ///< silent longer: the radar is reported stale
  double stereo_timeout_s = 0.5;
  double ego_timeout_s = 0.2;
  bool stereo_required = false;       ///< when false, a missing stereo camera is not "stale"
  bool radar_required = true;         ///< when false, a missing radar is not "stale" (camera-only)
  /// Arrival rates the inputs are judged against (accepted samples per second over windows of
  /// rate_window_s); below min_rate_fraction of it the input is "degraded". 0 = not judged.
  double radar_expected_rate_hz = 0.0;
  double stereo_expected_rate_hz = 0.0;
  double ego_expected_rate_hz = 0.0;
  double min_rate_fraction = 0.9;
  double rate_window_s = 2.0;
  int input_queue_slots = 8;          ///< preallocated slots per sensor topic
  bool check_future_stamps = true;    ///< reject ego-motion stamped ahead of the wall clock
  double max_map_rate_hz = 100.0;     ///< MapPipelineOptions::max_map_rate_hz
};

/// What pfsd does with other vehicles' samples (v2v.receive): checked, placed in our odometry
/// frame through both vehicles' shared-frame poses and published on rt/pfs/v2v/received.
struct V2vReceiveOptions {
  bool publish = true;               ///< publish placed maps on rt/pfs/v2v/received
  int max_vehicles = 32;             ///< vehicles tracked at once; when full the stalest goes
  double max_age_s = 1.0;            ///< a sample older than this on the shared clock: too_old
  double max_future_s = 0.2;         ///< a sample stamped further ahead: stamp_in_future
  double max_distance_m = 500.0;     ///< a sender's map frame farther from the ego: too_far
  double max_sigma_position_m = 5.0; ///< a sender's position class above this: uncertain
  double max_sigma_yaw_rad = 0.1;    ///< a sender's heading class above this: uncertain
  int queue_slots = 16;              ///< decoded samples waiting for the pipeline thread
};

struct V2vOptions {
  bool enabled = true;
  /// Where the V2V participant lives: "in_process" (pfsd's own) or "separate" (the radio
  /// process pfsd-radio, which reads this same file; pfsd hands it its samples over the
  /// in-vehicle domain, so a crash on the radio side cannot stop the map).
  std::string radio = "in_process";
  int domain_id = 0;                        ///< DDS domain of the V2V network
  std::string participant_profile = "pfsd.v2v_participant";
  /// Network interfaces (names or IPv4 addresses) the V2V participant sends on and receives
  /// from, comma-separated; "" = every interface. Checked against this host at load.
  std::string interfaces = "";
  std::vector<std::string> interface_addresses;  ///< `interfaces` resolved (filled at load)
  int bandwidth_bytes_per_s = 10000;        ///< flow controller limit of the V2V writer
  int max_message_size = 1400;              ///< must be equal on every vehicle
  double position_step_m = 0.033;           ///< hexagonal lattice step of the codec (error step/sqrt 3)
  double max_rate_hz = 10.0;                ///< at most this many samples per second; 0 = every map
  bool subscribe = true;                    ///< count other vehicles' samples in Status
  /// Vehicles the V2V reader keeps apart (its DDS instances, one per vehicle id): sets its
  /// resource limits. Fast DDS's default of 10 let ten ids, forged or real, lock every other
  /// vehicle out for as long as their writers lived.
  int max_vehicles = 64;
  /// Rate control: while a V2V sample misses the codec's error target within its 188 bytes, the
  /// maps get fewer control points (4 per step, down to min_control_points), and get them back
  /// once the samples fit with room to spare (docs/pfsd.md, "V2V rate control"). The full map
  /// and the V2V sample stay one map.
  bool fit_to_sample = true;
  int min_control_points = 50;
  V2vReceiveOptions receive;
};

/// The shared frame (rt/vehicle/global_pose): a local ENU plane around a WGS84 origin every
/// vehicle is configured with. Without it (enabled false) pfsd has no shared frame: it does not
/// read global poses, its V2V samples say so and it places no received map.
struct SharedFrameConfig {
  bool enabled = false;
  double latitude_deg = 0.0;
  double longitude_deg = 0.0;
  double altitude_m = 0.0;
  std::string frame_id = "enu";  ///< the global poses' header.frame_id; another is rejected
  double timeout_s = 1.0;        ///< global pose silent longer: stale in Status
  int queue_slots = 32;          ///< preallocated slots of the input
  // The fit (pfs::SharedFrameOptions).
  double max_sigma_m = 10.0;
  double max_age_s = 2.0;
  double window_s = 60.0;
  int max_pairs = 256;
  double gate_sigma = 4.0;
  double gate_floor_m = 1.0;
  int restart_confirm_samples = 10;
  double drift_fraction = 0.05;
  double yaw_drift_rad_per_m = 1e-3;
};

/// The cooperative map (rt/pfs/map/cooperative): received maps fused into a copy of the ego grid
/// (pfs::CooperativeMapper, docs/v2v.md "Fusion"). Off by default; the ego map stays ego-only.
struct CooperativeConfig {
  bool enabled = false;
  // pfs::CooperativeOptions, with its defaults.
  double free_log_odds = pfs::CooperativeOptions{}.free_log_odds;
  double obstacle_log_odds = pfs::CooperativeOptions{}.obstacle_log_odds;
  double age_time_constant_s = pfs::CooperativeOptions{}.age_time_constant_s;
  double max_age_s = pfs::CooperativeOptions{}.max_age_s;
  double sigma_reference_m = pfs::CooperativeOptions{}.sigma_reference_m;
  double max_sigma_m = pfs::CooperativeOptions{}.max_sigma_m;
  double margin_sigmas = pfs::CooperativeOptions{}.margin_sigmas;
  double ego_occupied_below = pfs::CooperativeOptions{}.ego_occupied_below;
  double ego_clearance_m = pfs::CooperativeOptions{}.ego_clearance_m;
  int max_maps = static_cast<int>(pfs::CooperativeOptions{}.max_maps);
};

/// The laser input (rt/sensors/laser/scan, sensor_msgs/LaserScan). pfsd reads one laser; the
/// message names its frame but carries no pose, so the mounting is configured here.
struct LaserInputOptions {
  bool enabled = false;           ///< subscribe to rt/sensors/laser/scan
  pfs::MountingPose mounting;     ///< the laser's pose in the vehicle frame
  double timeout_s = 0.5;         ///< silent longer: the laser is reported stale
  bool required = false;          ///< when false, a vehicle without the laser is not degraded
};

struct DaemonConfig {
  std::string path;  ///< the file it was read from
  ServiceOptions service;
  RealtimeOptions realtime;
  PipelineOptions pipeline;
  V2vOptions v2v;
  SharedFrameConfig shared_frame;
  CooperativeConfig cooperative;
  LaserInputOptions laser;
  RadarInputOptions radar;  ///< the radars and the geometry their scans must agree with
  /// Sections grid, ego_motion, radar_model, stereo_model, laser_model (mapping.laser), limits.
  pfs::GridMapperOptions mapping;
  pfs::ExtractorOptions extractor;
};

/// The pipeline the configuration describes (pfsd and pfs replay --offline run the same one).
pfs::MapPipelineOptions pipeline_options(const DaemonConfig& config);
/// The shared frame's ENU plane (none when shared_frame.enabled is false). Throws
/// std::invalid_argument for an origin pfs::geo cannot use.
std::optional<pfs::geo::EnuFrame> enu_frame(const SharedFrameConfig& c);
/// The shared-frame fit the configuration describes.
pfs::SharedFrameOptions shared_frame_options(const SharedFrameConfig& c);
/// The cooperative fusion the configuration describes.
pfs::CooperativeOptions cooperative_options(const CooperativeConfig& c);
/// Bytes of the in-vehicle participant's socket buffers: service.socket_buffer_bytes, or room
/// for dds::kImagesPerSocketBuffer images of limits.max_image_pixels when it is 0.
std::uint32_t in_vehicle_socket_buffer_bytes(const DaemonConfig& config);
/// What a PfsMap sample says about how it was made.
pfs::PfsMapParameters map_parameters(const DaemonConfig& config);

/// Reads and checks the whole file: unknown keys, duplicate keys, wrong types, out-of-range
/// values and inconsistent options are ConfigErrors naming file, line and key. Absent keys and
/// sections keep their defaults; an empty file is an error (`{}` means all defaults). A file
/// that is a directory, unreadable or larger than kMaxConfigFileBytes is an error too.
DaemonConfig load_daemon_config(const std::string& path);
/// The same from text already read from `path` (read_config_text), e.g. on a thread that may
/// cancel the read.
DaemonConfig daemon_config_from_text(const std::string& text, const std::string& path);

/// The configuration reference (Markdown), generated from the tables the reader uses.
std::string config_reference_markdown();

/// The default configuration as YAML (what config/pfsd.yaml ships), generated likewise.
std::string default_config_yaml();

}  // namespace pfsd

// End to end over DDS on loopback: a shipped scene is simulated and published on the input
// topics, pfsd (the Daemon, on its own thread, with intra-process delivery off) maps and
// extracts, and a test subscriber scores the maps it receives against the simulator's ground
// truth and checks that the V2V samples decode to the same map. Then the faults: malformed
// samples counted while maps flow, a radar that goes silent is reported stale and recovers, a
// late joiner gets the latest map, SIGHUP with a broken file changes nothing.
//
// Domain ids of this file: 150..169.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <thread>

#include "pfs/pfs_map.hpp"
#include "pfs/sim/fidelity.hpp"
#include "pfs/sim/simulator.hpp"
#include "pfs/v2v_codec.hpp"
#include "pfs_msgs/msg/DisparityImagePubSubTypes.h"
#include "pfs_msgs/msg/EgoMotionPubSubTypes.h"
#include "pfs_msgs/msg/PfsMapPubSubTypes.h"
#include "pfs_msgs/msg/PfsMapV2VPubSubTypes.h"
#include "pfs_msgs/msg/RadarScanPubSubTypes.h"
#include "pfs_msgs/msg/StatusPubSubTypes.h"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/daemon/daemon.hpp"
#include "pfsd/dds/dds.hpp"
#include "pfsd/formats/scenario_loader.hpp"
#include "pfsd/dds/topics.hpp"
#include "support/daemon_thread.hpp"
#include "support/dds_peer.hpp"
#include "support/v2v_deviation.hpp"

namespace pfsd {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

/// `v2v_rate_hz` 0 (a V2V sample for every map) lets the scene test find the sample of any map.
std::string write_config(const std::string& name, int domain, const std::string& extra = "",
                         double v2v_rate_hz = 0.0) {
  const auto path = std::filesystem::temp_directory_path() / ("pfsd_e2e_" + name + ".yaml");
  std::ofstream(path) << "service:\n  domain_id: " << domain
                      << "\n  transport: loopback\n  vehicle_id: 5\n  status_period_s: 0.2\n"
                      << "  qos_file: " << PFS_SOURCE_DIR << "/config/qos/pfsd_qos.xml\n"
                      << "pipeline:\n  check_future_stamps: false\n  cycle_budget_ms: 1000\n"
                      << "v2v:\n  domain_id: " << domain << "\n  max_rate_hz: " << v2v_rate_hz
                      << "\n"
                      << extra;
  return path.string();
}

using pfs_test::DaemonThread;

/// The test's side of DDS: input writers, output readers.
class Peer {
 public:
  explicit Peer(int domain)
      : participant_(options(domain)),
        radar_(participant_, topics::kRadarScan, profiles::kSensorRadarWriter),
        disparity_(participant_, topics::kDisparity, profiles::kSensorDisparityWriter),
        ego_(participant_, topics::kEgoMotion, profiles::kEgoMotionWriter),
        map_reader_(participant_, topics::kPfsMap, profiles::kMapReader,
                    [this](const pfs_msgs::msg::PfsMap& m, const dds::fdds::SampleInfo&) {
                      std::lock_guard<std::mutex> lock(mutex_);
                      ++maps_;
                      last_map_ = m;
                    }),
        v2v_reader_(participant_, topics::kPfsV2v, profiles::kV2vReader,
                    [this](const pfs_msgs::msg::PfsMapV2V& m, const dds::fdds::SampleInfo&) {
                      std::lock_guard<std::mutex> lock(mutex_);
                      ++v2v_;
                      // The envelope is only the key: the stamp is inside the payload.
                      pfs::PfsMap decoded;
                      pfs::V2vHeader header;
                      if (pfs::decode_v2v(m.payload(), decoded, header).ok())
                        v2v_by_stamp_[header.stamp_ns] = m;
                    }),
        status_reader_(participant_, topics::kStatus, profiles::kStatusReader,
                       [this](const pfs_msgs::msg::Status& s, const dds::fdds::SampleInfo&) {
                         std::lock_guard<std::mutex> lock(mutex_);
                         last_status_ = s;
                       }) {}

  static dds::ParticipantOptions options(int domain) {
    return pfs_test::loopback_participant(domain, "e2e.peer");
  }

  /// `sim` names the radars, as pfs sim does: pfsd checks each scan against its radar's
  /// configured geometry by frame_id (radar.sensors).
  void publish(const pfs::sim::SimEvent& e, const pfs::sim::Simulator& sim) {
    switch (e.kind) {
      case pfs::sim::SimEventKind::kEgoMotion:
        to_msg(*e.ego_motion, "base_link", ego_msg_);
        ego_.write(ego_msg_);
        break;
      case pfs::sim::SimEventKind::kRadarScan:
        to_msg(*e.radar_scan, sim.scenario().radars[e.sensor_index].name, radar_msg_);
        radar_.write(radar_msg_);
        break;
      case pfs::sim::SimEventKind::kDisparityImage:
        to_msg(*e.disparity, "stereo", disparity_msg_);
        disparity_.write(disparity_msg_);
        break;
      case pfs::sim::SimEventKind::kGlobalPose:  // this test's scene has no GNSS
        break;
    }
  }

  bool wait_matched() {
    return radar_.wait_for_readers(1, 10s) && ego_.wait_for_readers(1, 10s) &&
           map_reader_.wait_for_writers(1, 10s) && status_reader_.wait_for_writers(1, 10s);
  }

  int maps() {
    std::lock_guard<std::mutex> lock(mutex_);
    return maps_;
  }
  /// Stamps of the decodable V2V samples received, in order.
  std::vector<pfs::StampNs> v2v_stamps() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<pfs::StampNs> out;
    for (const auto& [stamp, m] : v2v_by_stamp_) out.push_back(stamp);
    return out;
  }
  std::optional<pfs_msgs::msg::PfsMap> last_map() {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_map_;
  }
  std::optional<pfs_msgs::msg::PfsMapV2V> v2v_at(pfs::StampNs stamp) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = v2v_by_stamp_.find(stamp);
    if (it == v2v_by_stamp_.end()) return std::nullopt;
    return it->second;
  }
  std::optional<pfs_msgs::msg::Status> last_status() {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_status_;
  }

  dds::Participant participant_;
  dds::Writer<pfs_msgs::msg::RadarScan, pfs_msgs::msg::RadarScanPubSubType> radar_;
  dds::Writer<pfs_msgs::msg::DisparityImage, pfs_msgs::msg::DisparityImagePubSubType> disparity_;
  dds::Writer<pfs_msgs::msg::EgoMotion, pfs_msgs::msg::EgoMotionPubSubType> ego_;

 private:
  std::mutex mutex_;
  int maps_ = 0;
  int v2v_ = 0;
  std::optional<pfs_msgs::msg::PfsMap> last_map_;
  std::map<pfs::StampNs, pfs_msgs::msg::PfsMapV2V> v2v_by_stamp_;
  std::optional<pfs_msgs::msg::Status> last_status_;
  pfs_msgs::msg::RadarScan radar_msg_;
  pfs_msgs::msg::DisparityImage disparity_msg_;
  pfs_msgs::msg::EgoMotion ego_msg_;
  dds::Reader<pfs_msgs::msg::PfsMap, pfs_msgs::msg::PfsMapPubSubType> map_reader_;
  dds::Reader<pfs_msgs::msg::PfsMapV2V, pfs_msgs::msg::PfsMapV2VPubSubType> v2v_reader_;
  dds::Reader<pfs_msgs::msg::Status, pfs_msgs::msg::StatusPubSubType> status_reader_;
};

/// Publishes the simulator's events paced at `rate` times real time, for `duration_s` of
/// simulated time. Returns the number of radar scans published.
int play(pfs::sim::Simulator& sim, Peer& peer, double rate, double duration_s,
         const std::function<void(double)>& on_tick = {}) {
  pfs::sim::SimEvent e;
  const auto start = Clock::now();
  int scans = 0;
  while (sim.next(e)) {
    const double t_s = sim.time_s();
    if (t_s > duration_s) break;
    const auto due = start + std::chrono::duration_cast<Clock::duration>(
                                 std::chrono::duration<double>(t_s / rate));
    std::this_thread::sleep_until(due);
    if (on_tick) on_tick(t_s);
    peer.publish(e, sim);
    if (e.kind == pfs::sim::SimEventKind::kRadarScan) ++scans;
  }
  return scans;
}

void init_profiles() { pfs_test::load_shipped_profiles(); }

struct SceneScore {
  int scans = 0;
  int maps = 0;
  double iou = 0.0;
  double v2v_max_error_m = 0.0;  ///< decoded curve (dense) and primitive outlines vs the map
  double v2v_bound_m = 0.0;  ///< the encoder's own report of those errors (exact, not a bound)
  std::size_t v2v_bytes = 0;
  bool v2v_within_target = false;  ///< the encoder's report: curve and primitives <= 1.91 cm
  std::size_t control_points = 0;  ///< of the last map
  int control_points_now = 0;      ///< pfsd's DaemonStats at the end
  std::uint64_t v2v_published = 0, v2v_above_target = 0, control_point_changes = 0;
};

/// `v2v_extra`: more keys of the v2v section (indented by two spaces, one per line).
SceneScore run_scene(const std::string& scene, int domain, double duration_s, double rate,
                     const std::string& v2v_extra = "") {
  init_profiles();
  pfs::sim::Scenario scenario = load_scenario(resolve_scenario(scene));
  scenario.start_stamp_ns = wall_ns();
  pfs::sim::Simulator sim(scenario, pfs::sim::SimulatorOptions{});
  DaemonThread pfsd(write_config(scene + std::to_string(domain), domain, v2v_extra));
  Peer peer(domain);
  EXPECT_TRUE(peer.wait_matched());
  SceneScore score;
  score.scans = play(sim, peer, rate, std::min(duration_s, sim.duration_s()));
  std::this_thread::sleep_for(300ms);  // the last scans are processed and delivered
  score.maps = peer.maps();
  score.control_points_now = pfsd.stats().control_points;
  score.v2v_published = pfsd.stats().v2v_published;
  score.v2v_above_target = pfsd.stats().v2v_above_target;
  score.control_point_changes = pfsd.stats().control_point_changes;
  if (const auto st = peer.last_status()) {
    std::printf("[ status   ] %s\n", st->summary().c_str());
    for (const auto& in : st->inputs()) {
      for (const auto& rc : in.rejected()) {
        std::printf("[ rejected ] %s %s %llu\n", in.topic().c_str(), rc.reason().c_str(),
                    static_cast<unsigned long long>(rc.count()));
      }
    }
  }

  const auto msg = peer.last_map();
  if (!msg) return score;
  pfs::PfsMap map;
  EXPECT_FALSE(from_msg(*msg, map).has_value());
  score.control_points = map.control_points.size();
  // The map is expressed in the ego frame at its stamp; place it with the simulator's true ego
  // pose at that stamp (pfsd's odometry frame starts at the origin and drifts with the noise
  // of the simulated odometry, the simulator's world does not).
  const double t_map_s = static_cast<double>(map.stamp_ns - scenario.start_stamp_ns) * 1e-9;
  const pfs::Pose2 truth_pose = sim.trajectory().state_at(t_map_s).pose_in_world;
  pfs::sim::GridGeometry g;
  g.width = g.height = 500;
  g.resolution_m = 0.16;
  g.origin_m = truth_pose.position() - pfs::Vec2(40.0, 40.0);
  cv::Mat truth;
  sim.ground_truth(g, truth);
  cv::Mat pfs_free;
  pfs::PfsMap world;
  score.iou =
      pfs::sim::score_map(map, truth_pose, truth, g.origin_m, g.resolution_m, pfs_free, world).iou;

  // The V2V sample of the same cycle decodes to the same map within 2 cm.
  const auto v2v = peer.v2v_at(map.stamp_ns);
  EXPECT_TRUE(v2v.has_value()) << "no V2V sample for the last map";
  if (v2v) {
    score.v2v_bytes = v2v->payload().size();
    pfs::PfsMap decoded;
    pfs::V2vHeader header;
    std::vector<std::uint8_t> bytes(v2v->payload().begin(), v2v->payload().end());
    EXPECT_TRUE(pfs::decode_v2v(bytes, decoded, header).ok());
    EXPECT_EQ(header.vehicle_id, 5u);
    EXPECT_EQ(decoded.control_points.size(), map.control_points.size());
    EXPECT_EQ(decoded.attributes, map.attributes);
    // What a reader takes from the sample: the boundary curve (sampled densely, at equal
    // parameters) and the primitives' outlines (circle: |dc| + |dr|; rectangle: corners).
    // Re-encoding the map with pfsd's options gives the same bytes and the encoder's report.
    std::vector<std::uint8_t> again;
    pfs::V2vEncodeReport report;
    pfs::encode_v2v(map, 5, pfs::V2vEncodeOptions{}, again, &report);
    EXPECT_EQ(again, bytes);
    score.v2v_bound_m = std::max(report.max_curve_error_m, report.max_primitive_error_m) + 1e-6;
    score.v2v_within_target = report.error_within_target;
    EXPECT_EQ(decoded.primitives.size(), map.primitives.size());
    const pfs_test::V2vDeviation dev = pfs_test::measure_v2v(map, decoded, 32);
    score.v2v_max_error_m = std::max(dev.curve_m, dev.primitive_m);
    std::printf("[ v2v      ] %s: %zu B, step %.3f m, curve %.4f m, control points %.4f m, "
                "primitives %.4f m (step %.3f m)%s\n",
                scene.c_str(), score.v2v_bytes, header.position_step_m, dev.curve_m, dev.point_m,
                dev.primitive_m, header.primitive_step_m,
                report.error_within_target ? "" : ", above the 1.91 cm target");
  }
  return score;
}

struct SceneCase {
  const char* scene;
  int domain;
  /// IoU floor. The target of the daemon issue is 0.85 for every scene; the floors are set a
  /// margin (about 0.05) below what the pipeline reaches today (docs/pfsd.md, "Fidelity on the
  /// shipped scenes"; the offline run pfs::sim::evaluate_scene predicts these numbers to within
  /// 0.01), so a regression fails while the gap stays visible.
  double min_iou;
};

class Scenes : public ::testing::TestWithParam<SceneCase> {};

// The scenes play at twice real time to keep the test short. The sanitizer build runs pfsd
// several times slower, and with a V2V sample for every map (v2v rate 0 here; pfsd's default is
// 10 Hz) the construction site's coarsened V2V encodes, at 2x, overran the pipeline on a loaded
// CI machine (293 maps for 462 scans): there the scenes play at real time, as pfsd is meant to run.
#if defined(__SANITIZE_ADDRESS__)
constexpr double kScenePlayRate = 1.0;
#else
constexpr double kScenePlayRate = 2.0;
#endif

TEST_P(Scenes, MapsFlowAtTheRadarRateMatchTheGroundTruthAndTheV2vSampleDecodes) {
  const SceneCase c = GetParam();
  const SceneScore s = run_scene(c.scene, c.domain, 10.0, kScenePlayRate);
  std::printf("[ scene    ] %s: %d scans, %d maps, IoU %.3f, V2V %zu B, max error %.4f m, "
              "%zu control points (%llu changes), %llu of %llu V2V samples above the target\n",
              c.scene, s.scans, s.maps, s.iou, s.v2v_bytes, s.v2v_max_error_m, s.control_points,
              static_cast<unsigned long long>(s.control_point_changes),
              static_cast<unsigned long long>(s.v2v_above_target),
              static_cast<unsigned long long>(s.v2v_published));
  ASSERT_GT(s.scans, 10);
  // Every radar scan gives a map; under a loaded machine (sanitizers, parallel tests) a few
  // scans may be dropped by a full input queue, and that is counted, not hidden.
  EXPECT_GE(s.maps, s.scans * 7 / 10);
  EXPECT_GE(s.iou, c.min_iou);
  EXPECT_LE(s.v2v_bytes, 188u);  // payload bound: the whole CDR sample within 200 bytes
  // Decoded curve and primitives within 2 cm (measured densely against the published map) and
  // within the encoder's 1.91 cm target: where the map has too much detail for 188 bytes (the
  // construction site's posts), v2v.fit_to_sample gives the maps fewer control points.
  EXPECT_LE(s.v2v_max_error_m, 0.02);
  EXPECT_TRUE(s.v2v_within_target);
  EXPECT_GE(s.control_points, 50u);  // v2v.min_control_points
  EXPECT_LE(s.control_points, 70u);
}

// The construction site's posts cost its 70-point boundary more than 188 bytes at 2 cm. With the
// rate control off the maps keep 70 control points and their V2V samples are sent coarser,
// above the target (and say so); with it on (the default, the scene test above) the maps lose
// a few control points and their samples are within 2 cm.
TEST(V2v, WithoutFitToSampleTheMapKeepsItsPointsAndTheSampleIsCoarsened) {
  const SceneScore s =
      run_scene("construction_site", 164, 10.0, kScenePlayRate, "  fit_to_sample: false\n");
  std::printf("[ no fit   ] construction_site: %zu control points, V2V %zu B, max error %.4f m\n",
              s.control_points, s.v2v_bytes, s.v2v_max_error_m);
  EXPECT_EQ(s.control_points, 70u);
  EXPECT_EQ(s.control_points_now, 70);
  EXPECT_LE(s.v2v_bytes, 188u);
  EXPECT_FALSE(s.v2v_within_target);
  EXPECT_GT(s.v2v_max_error_m, 0.02);
  EXPECT_LE(s.v2v_max_error_m, s.v2v_bound_m);  // what the sample says it achieves
}

INSTANTIATE_TEST_SUITE_P(Shipped, Scenes,
                         ::testing::Values(SceneCase{"country_road", 150, 0.86},
                                           SceneCase{"construction_site", 151, 0.83},
                                           SceneCase{"inner_city", 152, 0.86},
                                           SceneCase{"inner_city_stereo", 153, 0.87},
                                           SceneCase{"left_turn", 154, 0.87},
                                           SceneCase{"roundabout", 155, 0.84}),
                         [](const auto& p) { return std::string(p.param.scene); });

TEST(Faults, MalformedSamplesAreCountedWhileMapsKeepFlowing) {
  init_profiles();
  const int domain = 160;
  pfs::sim::Scenario scenario = load_scenario(resolve_scenario("inner_city"));
  scenario.start_stamp_ns = wall_ns();
  pfs::sim::Simulator sim(scenario, pfs::sim::SimulatorOptions{});
  DaemonThread pfsd(write_config("faults", domain));
  Peer peer(domain);
  ASSERT_TRUE(peer.wait_matched());
  int sent_bad = 0;
  const int scans = play(sim, peer, 3.0, 6.0, [&](double) {
    if (sent_bad >= 40) return;
    // One of each kind of malformed sample, in turn.
    pfs_msgs::msg::RadarScan r;
    pfs_msgs::msg::EgoMotion e;
    switch (sent_bad % 4) {
      case 0:  // NaN range
        r.mounting_pose().orientation().w(1.0);
        r.fov_azimuth_rad(0.3f);
        r.range_max_m(100.0f);
        r.detections().resize(1);
        r.detections()[0].range_m(std::numeric_limits<float>::quiet_NaN());
        peer.radar_.write(r);
        break;
      case 1:  // non-unit quaternion
        r.mounting_pose().orientation().w(3.0);
        peer.radar_.write(r);
        break;
      case 2:  // malformed stamp
        e.header().stamp().nanosec(2'000'000'000u);
        peer.ego_.write(e);
        break;
      case 3: {  // disparity buffer that does not match width x height
        pfs_msgs::msg::DisparityImage d;
        d.width(64);
        d.height(48);
        d.data().resize(10);
        peer.disparity_.write(d);
        break;
      }
    }
    ++sent_bad;
  });
  std::this_thread::sleep_for(500ms);
  EXPECT_GE(peer.maps(), scans * 9 / 10) << "maps stopped flowing";
  const auto status = peer.last_status();
  ASSERT_TRUE(status.has_value());
  std::map<std::string, std::uint64_t> rejected;
  for (const auto& in : status->inputs()) {
    for (const auto& rc : in.rejected()) {
      rejected[std::string(in.topic().c_str()) + ":" + rc.reason().c_str()] += rc.count();
    }
  }
  EXPECT_GE(rejected["rt/sensors/radar/scan:non_finite"], 5u);
  EXPECT_GE(rejected["rt/sensors/radar/scan:bad_pose"], 5u);
  EXPECT_GE(rejected["rt/vehicle/ego_motion:bad_stamp"], 5u);
  EXPECT_GE(rejected["rt/sensors/stereo/disparity:size_mismatch"], 5u);
}

TEST(V2v, RateLimitThinsTheLinkWhileMapsFlowAtTheRadarRate) {
  init_profiles();
  const int domain = 163;
  pfs::sim::Scenario scenario = load_scenario(resolve_scenario("inner_city"));
  scenario.start_stamp_ns = wall_ns();
  pfs::sim::Simulator sim(scenario, pfs::sim::SimulatorOptions{});
  DaemonThread pfsd(write_config("v2v_rate", domain, "", 5.0));
  Peer peer(domain);
  ASSERT_TRUE(peer.wait_matched());
  const double duration_s = 4.0;
  const int scans = play(sim, peer, 2.0, duration_s);
  std::this_thread::sleep_for(300ms);
  const auto stamps = peer.v2v_stamps();
  std::printf("[ v2v rate ] %d scans, %d maps, %zu V2V samples\n", scans, peer.maps(),
              stamps.size());
  ASSERT_GT(scans, 40);  // two radars at about 15 Hz
  EXPECT_GE(peer.maps(), scans * 7 / 10);
  // 5 Hz over 4 s of stamps, on the rate rule's schedule (v2v_rate_rule.hpp): at most 21
  // samples, and the rate met, not undershot (the old minimum-interval rule gave ~3.9 Hz from
  // maps every ~33 ms: every seventh map).
  EXPECT_LE(stamps.size(), static_cast<std::size_t>(duration_s * 5.0) + 1);
  ASSERT_GE(stamps.size(), 10u);
  const double rate_hz = static_cast<double>(stamps.size() - 1) /
                         (static_cast<double>(stamps.back() - stamps.front()) * 1e-9);
  EXPECT_NEAR(rate_hz, 5.0, 0.25);
  // Never faster: any 1 s of stamps holds at most 6 samples, and no two come closer than one
  // slot less a map period (no burst).
  for (std::size_t i = 0, j = 0; i < stamps.size(); ++i) {
    while (stamps[i] - stamps[j] > 1'000'000'000) ++j;
    EXPECT_LE(i - j + 1, 6u) << "samples " << j << " to " << i;
  }
  for (std::size_t i = 1; i < stamps.size(); ++i) {
    EXPECT_GE(stamps[i] - stamps[i - 1], 100'000'000) << "samples " << i - 1 << " and " << i;
  }
}

TEST(Faults, SilentRadarIsStaleAndRecoversAndALateJoinerGetsTheLatestMap) {
  init_profiles();
  const int domain = 161;
  pfs::sim::Scenario scenario = load_scenario(resolve_scenario("country_road"));
  scenario.start_stamp_ns = wall_ns();
  pfs::sim::Simulator sim(scenario, pfs::sim::SimulatorOptions{});
  DaemonThread pfsd(write_config("stale", domain));
  Peer peer(domain);
  ASSERT_TRUE(peer.wait_matched());
  // Real time here: staleness is judged on the wall clock.
  pfs::sim::SimEvent e;
  const auto start = Clock::now();
  bool saw_stale = false;
  bool recovered = false;
  while (sim.next(e) && sim.time_s() < 5.0) {
    std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(
                                              std::chrono::duration<double>(sim.time_s())));
    const double t = sim.time_s();
    const bool radar_silent = t > 1.0 && t < 3.0;
    if (!(radar_silent && e.kind == pfs::sim::SimEventKind::kRadarScan)) peer.publish(e, sim);
    const auto st = peer.last_status();
    if (st && t > 2.0 && t < 3.0 && st->inputs().size() >= 1 && st->inputs()[0].stale() &&
        st->state() == 2) {
      saw_stale = true;
    }
    if (st && t > 4.5 && saw_stale && !st->inputs()[0].stale() && st->state() == 1) {
      recovered = true;
    }
  }
  EXPECT_TRUE(saw_stale) << "a radar silent for 2 s was not reported stale";
  EXPECT_TRUE(recovered) << "the radar did not recover after it came back";

  // A subscriber that joins now gets the latest map at once (transient local).
  dds::Participant late(Peer::options(domain));
  std::atomic<int> got{0};
  dds::Reader<pfs_msgs::msg::PfsMap, pfs_msgs::msg::PfsMapPubSubType> reader(
      late, topics::kPfsMap, profiles::kMapReader,
      [&](const pfs_msgs::msg::PfsMap& m, const dds::fdds::SampleInfo&) {
        if (!m.control_points().empty()) got.fetch_add(1);
      });
  const auto deadline = Clock::now() + 3s;
  while (got.load() == 0 && Clock::now() < deadline) std::this_thread::sleep_for(10ms);
  EXPECT_GE(got.load(), 1);
}

TEST(Faults, ReloadWithABrokenFileChangesNothing) {
  init_profiles();
  const int domain = 162;
  const std::string path = write_config("reload", domain);
  DaemonThread pfsd(path);
  std::this_thread::sleep_for(100ms);
  std::ofstream(path, std::ios::app) << "extractor:\n  control_points: many\n";
  pfsd.reload();
  const auto deadline = Clock::now() + 3s;
  while (pfsd.stats().reloads == 0 && Clock::now() < deadline) std::this_thread::sleep_for(10ms);
  EXPECT_EQ(pfsd.stats().reloads, 1u);
  EXPECT_EQ(pfsd.stats().reloads_rejected, 1u);
}

}  // namespace
}  // namespace pfsd

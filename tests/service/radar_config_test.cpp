// The radars pfsd reads, by header.frame_id (pfsd/config/radar_config.hpp): a scan's geometry
// must agree with its configured sensor's. The attack (issue #18, defect 7): empty scans
// claiming a 360 deg field of view and 1000 m from the front radar's mounting were accepted and
// erased the buildings around the vehicle. The defaults must still accept every radar of
// pfs sim's scenes, and config/replay/comma2k19.yaml the converter's.
#include "pfsd/config/radar_config.hpp"

#include <gtest/gtest.h>

#include <filesystem>

#include "pfs/sim/sensor_models.hpp"
#include "pfsd/config/daemon_config.hpp"
#include "pfsd/daemon/inputs.hpp"
#include "pfsd/formats/comma2k19.hpp"
#include "pfsd/formats/scenario_loader.hpp"
#include "test_files.hpp"

namespace pfsd {
namespace {

std::uint64_t count(const InputHealth& h, std::string_view reason) {
  for (std::size_t i = 0; i < RejectCatalogue::kSize; ++i)
    if (RejectCatalogue::name(i) == reason) return h.rejected_count(i);
  ADD_FAILURE() << "no reason " << reason;
  return 0;
}

/// The scan a radar of the simulator publishes (its header fields as RadarSim writes them).
pfs::RadarScan sim_scan(const pfs::sim::RadarSimOptions& o) {
  pfs::RadarScan s;
  s.stamp_ns = 1'000'000'000;
  s.mounting = o.mounting;
  s.fov_azimuth_rad = o.fov_azimuth_rad;
  s.fov_elevation_rad = o.fov_elevation_rad;
  s.range_min_m = o.range_min_m;
  s.range_max_m = o.range_max_m;
  s.range_accuracy_m = o.range_sigma_m;
  s.azimuth_accuracy_rad = o.azimuth_sigma_rad;
  return s;
}

/// Admits one message into pfsd's radar input; true when it was queued (the slot goes back).
bool admitted(Inputs& in, const pfs::RadarScan& scan, const std::string& frame_id) {
  pfs_msgs::msg::RadarScan msg;
  to_msg(scan, frame_id, msg);  // floats on the wire, as a writer sends them
  const std::uint64_t before = in.radar.health().rejected_total();
  in.radar.admit(msg, 0);
  if (auto* slot = in.radar.queue().take()) in.radar.queue().release(slot);
  return in.radar.health().rejected_total() == before;
}

TEST(RadarConfig, TheDefaultsAcceptEveryRadarOfTheSimulatorsScenes) {
  const DaemonConfig config = load_daemon_config(PFS_SOURCE_DIR "/config/pfsd.yaml");
  Inputs in(config);
  int radars = 0;
  for (const auto& e : std::filesystem::directory_iterator(PFS_SOURCE_DIR "/config/scenarios")) {
    const pfs::sim::Scenario sc = load_scenario(e.path().string());
    for (const auto& r : sc.radars) {
      EXPECT_TRUE(admitted(in, sim_scan(r), r.name)) << e.path() << ": " << r.name;
      ++radars;
    }
  }
  EXPECT_GE(radars, 10);
  EXPECT_TRUE(admitted(in, sim_scan(pfs::sim::RadarSimOptions{}), "radar"));  // pfs sim's default
}

TEST(RadarConfig, TheComma2k19ReplayConfigurationAcceptsTheConvertersRadar) {
  const DaemonConfig config = load_daemon_config(PFS_SOURCE_DIR "/config/replay/comma2k19.yaml");
  const comma2k19::Options o;
  pfs::RadarScan s;
  s.mounting = o.radar_mounting;
  s.fov_azimuth_rad = o.radar_fov_azimuth_rad;
  s.fov_elevation_rad = o.radar_fov_elevation_rad;
  s.range_min_m = o.radar_range_min_m;
  s.range_max_m = o.radar_range_max_m;
  EXPECT_EQ(RadarGeometryCheck(config.radar).check("radar", s), pfs::SampleError::kNone);
}

// Issue #18, defect 7: before, the scan was queued and cleared the whole grid.
TEST(RadarConfig, AnAllAroundScanFromTheFrontRadarIsRejectedAndCounted) {
  Inputs in(DaemonConfig{});
  pfs::RadarScan attack = sim_scan(pfs::sim::RadarSimOptions{});
  attack.fov_azimuth_rad = 2.0 * M_PI;
  attack.range_max_m = 1000.0;
  for (const char* frame : {"front_far", "radar", "front_left_corner"}) {
    EXPECT_FALSE(admitted(in, attack, frame)) << frame;
  }
  EXPECT_EQ(count(in.radar.health(), "geometry_mismatch"), 3u);
  EXPECT_FALSE(admitted(in, sim_scan(pfs::sim::RadarSimOptions{}), "ghost"));
  EXPECT_EQ(count(in.radar.health(), "unknown_sensor"), 1u);
  EXPECT_EQ(in.radar.queue().queued(), 0u);
}

TEST(RadarConfig, UnknownFramesAreAcceptedOnlyWhenConfiguredSo) {
  RadarInputOptions o;
  o.unknown_frame_ids = "accept";
  const RadarGeometryCheck check(o);
  const pfs::RadarScan s = sim_scan(pfs::sim::RadarSimOptions{});
  EXPECT_EQ(check.check("ghost", s), pfs::SampleError::kNone);
  pfs::RadarScan wrong = s;
  wrong.fov_azimuth_rad = 1.0;
  EXPECT_EQ(check.check("front_far", wrong), pfs::SampleError::kGeometryMismatch);
}

TEST(RadarConfig, ASensorsListReplacesTheDefaultsAndIsChecked) {
  testing::TempDir dir;
  const std::string ok = dir.write("ok.yaml", R"(radar:
  range_tolerance_m: 1.0
  sensors:
    - frame_id: bumper
      mounting: {x_m: 3.9, yaw_rad: 0.1}
      fov_azimuth_rad: 1.2
      fov_elevation_rad: 0.1
      range_min_m: 0.2
      range_max_m: 200
)");
  const DaemonConfig c = load_daemon_config(ok);
  ASSERT_EQ(c.radar.sensors.size(), 1u);
  EXPECT_EQ(c.radar.sensors[0].frame_id, "bumper");
  EXPECT_DOUBLE_EQ(c.radar.sensors[0].mounting.x_m, 3.9);
  EXPECT_DOUBLE_EQ(c.radar.sensors[0].mounting.yaw_rad, 0.1);
  EXPECT_DOUBLE_EQ(c.radar.range_tolerance_m, 1.0);
  const RadarGeometryCheck check(c.radar);
  pfs::RadarScan s;
  s.mounting = c.radar.sensors[0].mounting;
  s.fov_azimuth_rad = 1.2;
  s.range_min_m = 0.2;
  s.range_max_m = 200.5;
  EXPECT_EQ(check.check("bumper", s), pfs::SampleError::kNone);
  EXPECT_EQ(check.check("front_far", s), pfs::SampleError::kUnknownSensor);

  const auto fails = [&](const std::string& name, const std::string& text, const char* key) {
    try {
      load_daemon_config(dir.write(name, text));
      ADD_FAILURE() << name << " loaded";
    } catch (const ConfigError& e) {
      EXPECT_NE(e.key().find(key), std::string::npos) << e.what();
    }
  };
  fails("twice.yaml", R"(radar:
  sensors:
    - {frame_id: a, fov_azimuth_rad: 1, range_max_m: 10}
    - {frame_id: a, fov_azimuth_rad: 1, range_max_m: 10}
)",
        "frame_id");
  fails("nameless.yaml", "radar:\n  sensors:\n    - {fov_azimuth_rad: 1, range_max_m: 10}\n",
        "frame_id");
  fails("typo.yaml", "radar:\n  sensors:\n    - {frame_id: a, fov_az: 1, range_max_m: 10}\n",
        "fov_az");
  fails("wide.yaml",
        "radar:\n  sensors:\n    - {frame_id: a, fov_azimuth_rad: 7, range_max_m: 10}\n",
        "fov_azimuth_rad");
  fails("inverted.yaml",
        "radar:\n  sensors:\n    - {frame_id: a, fov_azimuth_rad: 1, range_min_m: 20, range_max_m: "
        "10}\n",
        "range_max_m");
  fails("policy.yaml", "radar:\n  unknown_frame_ids: maybe\n", "unknown_frame_ids");
}

}  // namespace
}  // namespace pfsd

// The daemon's configuration: shipped files load, docs are generated from the code, and every
// kind of bad file is an error naming file, line and key.
#include "pfsd/config/daemon_config.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace pfsd {
namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string write_temp(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("pfsd_cfg_" + name + ".yaml");
  std::ofstream(path) << text;
  return path.string();
}

TEST(DaemonConfig, ShippedFileIsTheGeneratedDefaults) {
  // config/pfsd.yaml is `pfsd --print-default-config`; regenerate it when options change.
  EXPECT_EQ(read_file(PFS_SOURCE_DIR "/config/pfsd.yaml"), default_config_yaml())
      << "config/pfsd.yaml is out of date: build/service/pfsd --print-default-config > "
         "config/pfsd.yaml";
  const DaemonConfig c = load_daemon_config(PFS_SOURCE_DIR "/config/pfsd.yaml");
  const DaemonConfig d;
  EXPECT_EQ(c.extractor.control_points, 70);
  EXPECT_EQ(c.extractor.degree, 2);
  EXPECT_DOUBLE_EQ(c.extractor.free_threshold, 0.7);
  EXPECT_DOUBLE_EQ(c.extractor.vehicle_radius_m, 1.1);
  EXPECT_DOUBLE_EQ(c.mapping.grid.resolution_m, 0.16);
  EXPECT_DOUBLE_EQ(c.mapping.grid.size_x_m, 80.0);
  EXPECT_EQ(c.service.vehicle_id, d.service.vehicle_id);
  EXPECT_EQ(c.v2v.bandwidth_bytes_per_s, d.v2v.bandwidth_bytes_per_s);
}

TEST(DaemonConfig, EveryShippedConfigurationLoads) {
  int n = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(PFS_SOURCE_DIR "/config")) {
    if (e.path().extension() != ".yaml") continue;
    if (e.path().string().find("/scenarios/") != std::string::npos) continue;  // other format
    if (e.path().string().find("/experiments/") != std::string::npos) continue;  // scripts/experiment's
    SCOPED_TRACE(e.path().string());
    EXPECT_NO_THROW(load_daemon_config(e.path().string()));
    ++n;
  }
  EXPECT_GE(n, 1);
}

TEST(DaemonConfig, ReferenceInDocsIsGeneratedFromTheCode) {
  EXPECT_EQ(read_file(PFS_SOURCE_DIR "/docs/configuration.md"), config_reference_markdown())
      << "docs/configuration.md is out of date: build/service/pfsd --print-config-reference > "
         "docs/configuration.md";
}

TEST(DaemonConfig, UnknownKeyNamesFileLineAndKey) {
  const auto path = write_temp("unknown", "service:\n  vehicle_id: 3\n  domian_id: 4\n");
  try {
    load_daemon_config(path);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.key(), "service.domian_id");
    EXPECT_NE(std::string(e.what()).find("unknown key"), std::string::npos) << e.what();
  }
}

TEST(DaemonConfig, UnknownSectionIsAnError) {
  const auto path = write_temp("section", "extractr:\n  control_points: 50\n");
  try {
    load_daemon_config(path);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "extractr");
    EXPECT_EQ(e.line(), 1);
  }
}

TEST(DaemonConfig, WrongTypeAndOutOfRangeValuesAreErrors) {
  struct Case {
    const char* text;
    const char* key;
    int line;
  };
  const Case cases[] = {
      {"v2v:\n  enabled: maybe\n", "v2v.enabled", 2},
      {"grid:\n  resolution_m: fine\n", "grid.resolution_m", 2},
      {"grid:\n  resolution_m: -0.1\n", "grid.resolution_m", 2},
      {"realtime:\n  fifo_priority: 120\n", "realtime.fifo_priority", 2},
      {"pipeline:\n\n  cycle_budget_ms: 0\n", "pipeline.cycle_budget_ms", 3},
      {"service:\n  transport: carrier-pigeon\n", "service.transport", 2},
      {"extractor:\n  control_points: [1, 2]\n", "extractor.control_points", 2},
      {"service: 5\n", "service", 1},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    const auto path = write_temp("bad", c.text);
    try {
      load_daemon_config(path);
      ADD_FAILURE() << "no error";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key(), c.key) << e.what();
      EXPECT_EQ(e.line(), c.line) << e.what();
    }
  }
}

TEST(DaemonConfig, LaserSectionReadsTheMountingAndTheModel) {
  const DaemonConfig d;
  EXPECT_FALSE(d.laser.enabled);
  EXPECT_FALSE(d.laser.required);
  EXPECT_FALSE(d.mapping.laser.free_beyond_range);
  const auto path = write_temp("laser",
                               "laser:\n"
                               "  enabled: true\n"
                               "  timeout_s: 0.3\n"
                               "  mounting:\n"
                               "    x_m: 3.7\n"
                               "    z_m: 0.45\n"
                               "    roll_rad: 3.141592653589793\n"
                               "    yaw_rad: -0.5\n"
                               "laser_model:\n"
                               "  max_range_m: 30\n"
                               "  free_beyond_range: true\n"
                               "limits:\n"
                               "  max_laser_beams: 2048\n");
  const DaemonConfig c = load_daemon_config(path);
  EXPECT_TRUE(c.laser.enabled);
  EXPECT_DOUBLE_EQ(c.laser.timeout_s, 0.3);
  EXPECT_DOUBLE_EQ(c.laser.mounting.x_m, 3.7);
  EXPECT_DOUBLE_EQ(c.laser.mounting.y_m, 0.0);
  EXPECT_DOUBLE_EQ(c.laser.mounting.z_m, 0.45);
  EXPECT_DOUBLE_EQ(c.laser.mounting.roll_rad, M_PI);
  EXPECT_DOUBLE_EQ(c.laser.mounting.yaw_rad, -0.5);
  EXPECT_DOUBLE_EQ(c.mapping.laser.max_range_m, 30.0);
  EXPECT_TRUE(c.mapping.laser.free_beyond_range);
  EXPECT_EQ(c.mapping.limits.max_laser_beams, 2048u);
}

TEST(DaemonConfig, LaserSectionErrorsNameTheKey) {
  struct Case {
    const char* text;
    const char* key;
    int line;
  };
  const Case cases[] = {
      {"laser:\n  mounting:\n    x: 1.0\n", "laser.mounting.x", 3},
      {"laser:\n  mounting:\n    yaw_rad: 7\n", "laser.mounting.yaw_rad", 3},
      {"laser:\n  mounting: 5\n", "laser.mounting", 2},
      {"laser:\n  timeout_s: 0\n", "laser.timeout_s", 2},
      {"laser_model:\n  hit_probability: 0.5\n", "laser_model.hit_probability", 2},
      {"laser_model:\n  max_range_m: 0\n", "laser_model.max_range_m", 2},
      {"limits:\n  max_laser_beams: 0\n", "limits.max_laser_beams", 2},
      {"limits:\n  max_laser_beams: 100000\n", "limits.max_laser_beams", 2},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    const auto path = write_temp("bad_laser", c.text);
    try {
      load_daemon_config(path);
      ADD_FAILURE() << "no error";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key(), c.key) << e.what();
      EXPECT_EQ(e.line(), c.line) << e.what();
    }
  }
}

TEST(DaemonConfig, MissingAndBrokenFilesAreErrors) {
  EXPECT_THROW(load_daemon_config("/nonexistent/pfsd.yaml"), ConfigError);
  const auto path = write_temp("broken", "service: [unclosed\n");
  EXPECT_THROW(load_daemon_config(path), ConfigError);
}

TEST(DaemonConfig, PfsdExitsWithStatusTwoOnABadFileBeforeTouchingDds) {
  const auto path = write_temp("exit", "service:\n  vehicle_idd: 1\n");
  const std::string cmd = std::string(PFS_BINARY_DIR) + "/service/pfsd --config " + path +
                          " > /dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 2);
  const std::string check = std::string(PFS_BINARY_DIR) + "/service/pfsd --check-config " +
                            PFS_SOURCE_DIR "/config/pfsd.yaml > /dev/null 2>&1";
  EXPECT_EQ(std::system(check.c_str()), 0);
}

}  // namespace
}  // namespace pfsd

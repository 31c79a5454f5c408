#include "pfsd/config/qos_check.hpp"

#include <string>
#include <vector>

#include "pfsd/config/yaml_reader.hpp"
#include "pfsd/dds/dds.hpp"
#include "pfsd/dds/topics.hpp"
#include "pfsd/formats/data_files.hpp"

namespace pfsd {

void resolve_and_check_qos(DaemonConfig& config, QosCheck how, const std::atomic<bool>* cancel) {
  const std::string& cfg = config.path;
  const char* key = "service.qos_file";
  std::string& qos = config.service.qos_file;
  if (qos.empty()) {
    const auto shipped = find_data_file("qos/pfsd_qos.xml");
    if (!shipped) {
      throw ConfigError(cfg, 0, key, "no qos_file given and the shipped one is not found");
    }
    qos = *shipped;
  } else {
    qos = resolve_relative_to(qos, cfg);
  }
  std::string text;
  try {
    text = read_config_text(qos, kMaxConfigFileBytes, cancel);
  } catch (const ConfigError& e) {
    throw ConfigError(cfg, 0, key, e.what());
  }
  // What Daemon's create_entities asks for under this configuration.
  dds::ProfileNames wanted;
  wanted.participants = {profiles::kParticipant};
  wanted.writers = {profiles::kMapWriter, profiles::kStatusWriter};
  wanted.readers = {profiles::kSensorRadarReader, profiles::kSensorDisparityReader,
                    profiles::kEgoMotionReader};
  if (config.service.debug_grid) wanted.writers.insert(profiles::kGridWriter);
  if (config.laser.enabled) wanted.readers.insert(profiles::kSensorLaserReader);
  dds::ProfileNames v2v_wanted;
  if (config.v2v.enabled) {
    wanted.writers.insert(profiles::kV2vWriter);
    if (config.v2v.subscribe) wanted.readers.insert(profiles::kV2vReader);
    if (config.v2v.radio == "separate") {  // pfsd and pfsd-radio, which read the same file
      wanted.writers.insert(profiles::kV2vOutboxWriter);
      wanted.readers.insert(profiles::kV2vOutboxReader);
      wanted.readers.insert(profiles::kStatusReader);
    }
    // "" = Fast DDS's defaults.
    if (!config.v2v.participant_profile.empty()) {
      v2v_wanted.participants = {config.v2v.participant_profile};
    }
  }
  try {
    if (how == QosCheck::kLoad) dds::load_profiles(qos);
    for (const auto& [names, k] : {std::pair{&v2v_wanted, "v2v.participant_profile"},
                                   std::pair{&wanted, key}}) {
      const std::vector<std::string> missing = dds::missing_profiles(qos, text, *names);
      if (!missing.empty()) throw ConfigError(cfg, 0, k, qos + " has no " + missing.front());
    }
  } catch (const dds::DdsError& e) {
    throw ConfigError(cfg, 0, key, e.what());
  }
}

}  // namespace pfsd

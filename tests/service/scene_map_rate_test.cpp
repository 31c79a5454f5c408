// pipeline.max_map_rate_hz (issue #18, defect 7: any writer set the map rate) must not cost
// pfs sim's scenes a single map: up to four radars staggered by 16 ms and a camera. Each scene's
// first 3 s through the scene evaluator (pfsd's MapPipeline) at the default limit make a map
// for every radar scan inserted, as with no limit.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "pfs/sim/fidelity.hpp"
#include "pfsd/formats/scenario_loader.hpp"

namespace pfsd {
namespace {

TEST(SceneMapRate, TheDefaultLimitKeepsEveryMapOfEveryScene) {
  int scenes = 0;
  for (const auto& e : std::filesystem::directory_iterator(PFS_SOURCE_DIR "/config/scenarios")) {
    const pfs::sim::Scenario sc = load_scenario(e.path().string());
    // The map rate depends on the sensors' timing only: these V2V scenes' egos carry copies of
    // left_turn's and country_road's sensor sections (scenario_multi_vehicle_test compares
    // left_turn_v2v's with left_turn's), so they would repeat those runs (~2.5 s under ASan).
    if (sc.name == "left_turn_v2v" || sc.name == "country_road_platoon") continue;
    pfs::sim::FidelityOptions o;  // max_map_rate_hz: the default, as pfsd's
    o.duration_s = 3.0;
    const pfs::sim::FidelityResult r = pfs::sim::evaluate_scene(sc, o);
    std::printf("%s: %d radar scans, %d maps in %.1f s (%.1f maps/s)\n", sc.name.c_str(),
                r.radar_scans, r.maps, o.duration_s, r.maps / o.duration_s);
    EXPECT_GT(r.radar_scans, 40) << sc.name;
    EXPECT_EQ(r.maps, r.radar_scans) << sc.name;
    ++scenes;
  }
  EXPECT_GE(scenes, 6);
}

}  // namespace
}  // namespace pfsd

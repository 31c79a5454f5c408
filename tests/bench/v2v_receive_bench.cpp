// The cost of one received V2V sample in pfsd: the DDS thread's part (CDR read, CRC/version
// check and decode, hand-over into a slot) and the pipeline thread's part (the checks, the
// placement in our odometry frame, the bounded table, the rt/pfs/v2v/received conversion), with
// one sender and with a flood of 1000 forged vehicle ids (which must cost the same: the table
// is bounded, memory flat).
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "../unit/v2v_test_maps.hpp"
#include "pfs/v2v_codec.hpp"
#include "pfsd/daemon/v2v_placer.hpp"
#include "pfsd/daemon/v2v_receiver.hpp"
#include "pfsd/dds/cdr.hpp"
#include "pfsd/dds/conversions.hpp"

namespace {

constexpr std::int64_t kS = 1'000'000'000;
constexpr std::int64_t kNow = 1'700'000'000 * kS;

pfs::SharedFrameEstimator ego_fit() {
  pfs::SharedFrameEstimator est{pfs::SharedFrameOptions{}};
  const pfs::Pose2 t{-250.0, 80.0, 0.4};
  for (int i = 0; i < 50; ++i) {
    const pfs::Pose2 odom{1.0 * i, 0.0, 0.0};
    pfs::GlobalPose g;
    g.stamp_ns = kNow - (49 - i) * kS / 10;
    g.pose_in_shared = t.compose(odom);
    g.var_x_m2 = g.var_y_m2 = 0.25;
    g.var_yaw_rad2 = 0.01;
    est.add(g, odom);
  }
  return est;
}

const pfs::geo::EnuFrame& enu() {
  static const pfs::geo::EnuFrame frame(pfs::geo::Wgs84{48.1351, 11.5820, 520.0});
  return frame;
}

/// Serialised PfsMapV2V samples of worst-case maps (70 control points, 5 primitives), under
/// `ids` vehicle ids.
std::vector<std::vector<std::uint8_t>> samples(std::uint32_t ids, bool one_id = false) {
  std::mt19937_64 rng(99);
  std::vector<std::vector<std::uint8_t>> out;
  pfs_msgs::msg::PfsMapV2V msg;
  std::vector<std::uint8_t> payload;
  for (std::uint32_t i = 0; i < ids; ++i) {
    pfs::PfsMap m = pfs::v2v_test::road_map(rng, pfs::v2v_test::Spacing::kCurvature, 0.02);
    m.stamp_ns = kNow;
    const std::uint32_t id = one_id ? 100 : 100 + i;
    pfs::encode_v2v(m, id, pfs::shared_pose_of(enu(), {-200.0, 100.0, 0.3}, 0.4, 0.005), {},
                    payload);
    pfsd::to_msg(id, payload, msg);
    out.emplace_back();
    pfsd::dds::serialize_reusing(msg, out.back());
  }
  return out;
}

void receive_loop(benchmark::State& state, std::uint32_t ids, bool one_id = false) {
  const auto bytes = samples(ids, one_id);
  pfsd::DaemonConfig config;
  config.v2v.receive.max_vehicles = 32;
  pfsd::V2vPlacer placer(config);
  pfsd::V2vReceiver receiver(1, 1.0);
  receiver.enable_handoff(16, placer.health());
  const pfs::SharedFrameEstimator ego = ego_fit();
  std::size_t i = 0;
  std::uint64_t placed = 0;
  for (auto _ : state) {
    receiver.admit(bytes[i++ % bytes.size()], false, kNow);
    pfsd::DecodedV2v* slot = receiver.handoff()->take();
    const pfs::PlacedMap* p =
        placer.place(slot->map, slot->header.vehicle_id, pfsd::sender_pose(slot->header, &enu()),
                     ego, {49.0, 0.0, 0.0}, kNow);
    if (p != nullptr) {
      benchmark::DoNotOptimize(&placer.to_message(*p));
      ++placed;
    }
    receiver.handoff()->release(slot);
  }
  state.counters["placed_fraction"] =
      static_cast<double>(placed) / static_cast<double>(state.iterations());
  state.counters["vehicles_held"] = static_cast<double>(placer.maps().size());
}

void BM_V2vReceiveOneSender(benchmark::State& state) { receive_loop(state, 1); }
BENCHMARK(BM_V2vReceiveOneSender)->Unit(benchmark::kMicrosecond);

void BM_V2vReceiveThousandForgedIds(benchmark::State& state) { receive_loop(state, 1000); }
BENCHMARK(BM_V2vReceiveThousandForgedIds)->Unit(benchmark::kMicrosecond);

// The same 1000 different samples under one vehicle id (no eviction): what the forged ids cost
// beyond the samples being different.
void BM_V2vReceiveThousandMapsOneId(benchmark::State& state) { receive_loop(state, 1000, true); }
BENCHMARK(BM_V2vReceiveThousandMapsOneId)->Unit(benchmark::kMicrosecond);

// The pipeline thread's part alone: checks + placement + table + message.
void BM_V2vPlaceAndConvert(benchmark::State& state) {
  const auto bytes = samples(1);
  pfsd::DaemonConfig config;
  pfsd::V2vPlacer placer(config);
  pfsd::V2vReceiver receiver(1, 1.0);
  receiver.enable_handoff(2, placer.health());
  receiver.admit(bytes[0], false, kNow);
  pfsd::DecodedV2v* slot = receiver.handoff()->take();
  const pfs::SharedFrameEstimator ego = ego_fit();
  for (auto _ : state) {
    const pfs::SenderSharedPose sender = pfsd::sender_pose(slot->header, &enu());
    const pfs::PlacedMap* p =
        placer.place(slot->map, slot->header.vehicle_id, sender, ego, {49.0, 0.0, 0.0}, kNow);
    benchmark::DoNotOptimize(&placer.to_message(*p));
  }
  receiver.handoff()->release(slot);
}
BENCHMARK(BM_V2vPlaceAndConvert)->Unit(benchmark::kMicrosecond);

}  // namespace

// ACC-style consumer over DDS: subscribes to rt/pfs/map with pfsd's shipped QoS profiles
// (pfsd::dds::MapSubscriber) and prints, for each map, its age and the free distance along the
// lane ahead and what limits it (examples/acc_consumer/lane_ahead.hpp).
//
//   acc_dds [--domain N] [--maps K] [--timeout S] [--publish-demo]
//
// Runs next to pfsd (same domain) until K maps arrived or S seconds passed. --publish-demo also
// publishes the demo road itself, on loopback, so the example runs with no pfsd (CI does).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <string>
#include <string_view>

#include "../acc_consumer/lane_ahead.hpp"
#include "pfsd/dds/conversions.hpp"
#include "pfsd/dds/map_subscriber.hpp"
#include "pfsd/formats/data_files.hpp"

int main(int argc, char** argv) {
  int domain = 0, maps = 3;
  double timeout_s = 30.0;
  bool publish_demo = false;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "--domain" && i + 1 < argc) domain = std::atoi(argv[++i]);
    else if (a == "--maps" && i + 1 < argc) maps = std::atoi(argv[++i]);
    else if (a == "--timeout" && i + 1 < argc) timeout_s = std::atof(argv[++i]);
    else if (a == "--publish-demo") publish_demo = true;
    else {
      std::fprintf(stderr, "usage: acc_dds [--domain N] [--maps K] [--timeout S] [--publish-demo]\n");
      return 2;
    }
  }
  try {
    const auto qos = pfsd::find_data_file("qos/pfsd_qos.xml");
    if (!qos) throw std::runtime_error("qos/pfsd_qos.xml not found");
    pfsd::dds::load_profiles(*qos);
    pfsd::dds::ParticipantOptions po;
    po.domain_id = domain;
    po.name = "acc_dds";
    if (publish_demo) po.transport = pfsd::dds::Transport::kLoopbackOnly;
    pfsd::dds::Participant participant(po);

    std::mutex print;
    int seen = 0;
    pfsd::dds::MapSubscriber subscriber(participant, {}, [&](const pfsd::dds::MapUpdate& u) {
      std::lock_guard<std::mutex> lock(print);
      ++seen;
      std::printf("map %d: stamp %lld ns, %.3f s old, frame %s, %zu control points, %zu primitives%s\n",
                  seen, static_cast<long long>(u.stamp_ns), u.age_s, u.frame_id.c_str(),
                  u.query->map().control_points.size(), u.query->map().primitives.size(),
                  u.inputs_stale ? " (inputs stale)" : "");
      acc::print_lane_ahead(*u.query, 0.0);
      std::fflush(stdout);
    });

    std::unique_ptr<pfsd::dds::Writer<pfs_msgs::msg::PfsMap, pfs_msgs::msg::PfsMapPubSubType>> writer;
    if (publish_demo) {
      writer = std::make_unique<pfsd::dds::Writer<pfs_msgs::msg::PfsMap, pfs_msgs::msg::PfsMapPubSubType>>(
          participant, pfsd::topics::kPfsMap, pfsd::profiles::kMapWriter);
    }
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < end) {
      {
        std::lock_guard<std::mutex> lock(print);
        if (seen >= maps) break;
      }
      if (writer) {
        pfs::PfsMap road = acc::demo_road();
        road.stamp_ns = static_cast<pfs::StampNs>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                                      std::chrono::system_clock::now().time_since_epoch())
                                                      .count());
        pfs_msgs::msg::PfsMap msg;
        pfsd::to_msg(road, pfs::PfsMapParameters{}, false, "odom", msg);
        writer->write(msg);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    std::printf("%d maps, %llu rejected\n", seen, static_cast<unsigned long long>(subscriber.rejected()));
    return seen >= maps ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "acc_dds: %s\n", e.what());
    return 1;
  }
}

#include "pfsd/daemon/v2v_link.hpp"

#include <algorithm>

#include "pfsd/daemon/tuning.hpp"
#include "pfsd/dds/msg_bounds.hpp"
#include "pfsd/dds/topic_table.hpp"
#include "pfsd/dds/topics.hpp"

namespace pfsd {

V2vLink make_v2v_link(const DaemonConfig& config, V2vHeard heard) {
  V2vLink link;
  const dds::Transport transport = dds::transport_from_name(config.service.transport);
  dds::ParticipantOptions vo;
  vo.domain_id = config.v2v.domain_id;
  vo.name = "pfsd.v2v." + std::to_string(config.service.vehicle_id);
  vo.profile = config.v2v.participant_profile;
  // The V2V participant is UDP only whatever the in-vehicle transport is; "loopback" (tests)
  // keeps it on 127.0.0.1 unless v2v.interfaces names the radio: then the vehicle's in-vehicle
  // network is its loopback and V2V goes on those interfaces only (scripts/experiment's
  // vehicles, each in a network namespace: sim and pfsd on lo, the radio a veth).
  vo.transport = transport == dds::Transport::kLoopbackOnly && config.v2v.interface_addresses.empty()
                     ? dds::Transport::kLoopbackOnly
                     : dds::Transport::kUdpOnly;
  vo.max_message_size = static_cast<std::uint32_t>(config.v2v.max_message_size);
  vo.interface_addresses = config.v2v.interface_addresses;  // the radio (v2v.interfaces)
  vo.strip_statistics_submessage = true;  // 60 bytes of every datagram no V2V receiver reads
  // The flow controller's period is 100 ms: bytes per period = bytes per second / 10.
  vo.flow_max_bytes_per_period = std::max(1, config.v2v.bandwidth_bytes_per_s / 10);
  vo.flow_period_ms = 100;
  link.participant = std::make_unique<dds::Participant>(vo);
  const topics::TopicInfo& v2v_topic = *topics::find(topics::kPfsV2v);
  dds::RawOptions wo;
  wo.profile = profiles::kV2vWriter;
  wo.max_bytes = tuning::kV2vMaxReceivedBytes;  // the type's one size, reader's and writer's
  // ... but this vehicle sends the IDL's sample at most: one datagram of at most 256 bytes.
  wo.max_write_bytes = static_cast<std::uint32_t>(bounds::kV2vSampleBytes);
  wo.writer = dds::WriterTweaks{true, true};
  link.writer = std::make_unique<dds::RawWriter>(*link.participant, v2v_topic, wo);
  if (config.v2v.subscribe) {
    dds::RawOptions ro;
    ro.profile = profiles::kV2vReader;
    ro.max_bytes = tuning::kV2vMaxReceivedBytes;
    ro.reader = dds::ReaderTweaks{config.v2v.max_vehicles};
    const eprosima::fastrtps::rtps::GUID_t own_writer = link.writer->get()->guid();
    link.reader = std::make_unique<dds::RawReader>(
        *link.participant, v2v_topic,
        [heard = std::move(heard), own_writer](const dds::RawSample& sample,
                                               const dds::fdds::SampleInfo& info) {
          heard(sample, info.sample_identity.writer_guid() == own_writer);
        },
        ro);
  }
  return link;
}

}  // namespace pfsd

#include "pfsd/dds/dds.hpp"

#include <fastdds/rtps/flowcontrol/FlowControllerDescriptor.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/attributes/LibrarySettingsAttributes.h>
#include <fastrtps/xmlparser/XMLParser.h>
#include <fastrtps/xmlparser/XMLTree.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "pfsd/dds/statistics_strip.hpp"

namespace pfsd::dds {

Transport transport_from_name(const std::string& name) {
  if (name == "default") return Transport::kProfile;
  if (name == "udp") return Transport::kUdpOnly;
  if (name == "loopback") return Transport::kLoopbackOnly;
  throw DdsError("unknown transport '" + name + "' (default, udp or loopback)");
}


void disable_intraprocess_delivery() {
  eprosima::fastrtps::LibrarySettingsAttributes settings;
  settings.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(settings);
}

namespace {

namespace xmlp = eprosima::fastrtps::xmlparser;

void collect_profile_names(xmlp::BaseNode& node, ProfileNames& out) {
  const auto name_of = [](auto* data_node) {
    const auto& a = data_node->getAttributes();
    const auto it = a.find(xmlp::PROFILE_NAME);
    return it == a.end() ? std::string() : it->second;
  };
  switch (node.getType()) {
    case xmlp::NodeType::PARTICIPANT:
      out.participants.insert(name_of(static_cast<xmlp::node_participant_t*>(&node)));
      break;
    case xmlp::NodeType::PUBLISHER:
    case xmlp::NodeType::DATA_WRITER:
      out.writers.insert(name_of(static_cast<xmlp::node_publisher_t*>(&node)));
      break;
    case xmlp::NodeType::SUBSCRIBER:
    case xmlp::NodeType::DATA_READER:
      out.readers.insert(name_of(static_cast<xmlp::node_subscriber_t*>(&node)));
      break;
    default:
      for (auto& child : node.getChildren()) collect_profile_names(*child, out);
  }
}

/// The files load_profiles loaded into the participant factory, with the text they had then
/// (the factory parses a file name once per process).
std::mutex g_loaded_mutex;
std::map<std::string, std::string> g_loaded;

std::string file_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

std::vector<std::string> missing_profiles(const std::string& path, const std::string& xml,
                                          const ProfileNames& wanted) {
  bool loaded = false;
  {
    std::lock_guard<std::mutex> lock(g_loaded_mutex);
    const auto it = g_loaded.find(path);
    loaded = it != g_loaded.end() && it->second == xml;
  }
  std::vector<std::string> missing;
  if (loaded) {
    // Parsing it again would register its transport descriptors a second time, which Fast DDS
    // logs as an error: look the names up where they already are.
    for (const auto& p : wanted.participants) {
      eprosima::fastrtps::ParticipantAttributes a;
      if (xmlp::XMLProfileManager::fillParticipantAttributes(p, a, false) != xmlp::XMLP_ret::XML_OK)
        missing.push_back("participant profile '" + p + "'");
    }
    for (const auto& p : wanted.writers) {
      eprosima::fastrtps::PublisherAttributes a;
      if (xmlp::XMLProfileManager::fillPublisherAttributes(p, a, false) != xmlp::XMLP_ret::XML_OK)
        missing.push_back("data_writer profile '" + p + "'");
    }
    for (const auto& p : wanted.readers) {
      eprosima::fastrtps::SubscriberAttributes a;
      if (xmlp::XMLProfileManager::fillSubscriberAttributes(p, a, false) != xmlp::XMLP_ret::XML_OK)
        missing.push_back("data_reader profile '" + p + "'");
    }
    return missing;
  }
  // XMLParser only builds a tree (transport descriptors aside, which it registers by id, first
  // wins); the factory's profiles stay as they are.
  xmlp::up_base_node_t root;
  if (xmlp::XMLParser::loadXML(xml.data(), xml.size(), root) != xmlp::XMLP_ret::XML_OK ||
      root == nullptr) {
    throw DdsError(path + " is not a Fast DDS XML profiles file (Fast DDS's XMLPARSER error says "
                          "where)");
  }
  ProfileNames have;
  collect_profile_names(*root, have);
  const auto check = [&](const std::set<std::string>& want, const std::set<std::string>& got,
                         const char* kind) {
    for (const auto& p : want) {
      if (got.count(p) == 0) missing.push_back(std::string(kind) + " profile '" + p + "'");
    }
  };
  check(wanted.participants, have.participants, "participant");
  check(wanted.writers, have.writers, "data_writer");
  check(wanted.readers, have.readers, "data_reader");
  return missing;
}

void load_profiles(const std::string& xml_path) {
  if (!std::ifstream(xml_path)) throw DdsError("cannot open QoS profiles file " + xml_path);
  if (fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(xml_path) !=
      ReturnCode_t::RETCODE_OK) {
    throw DdsError("cannot load QoS profiles file " + xml_path + " (invalid Fast DDS XML)");
  }
  {
    std::lock_guard<std::mutex> lock(g_loaded_mutex);
    g_loaded.emplace(xml_path, file_text(xml_path));  // the first load is the one that counts
  }
  // The profiles file may carry <library_settings>; pfsd's rule wins regardless.
  disable_intraprocess_delivery();
}

Participant::Participant(const ParticipantOptions& options) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos = fdds::PARTICIPANT_QOS_DEFAULT;
  if (!options.profile.empty() &&
      factory->get_participant_qos_from_profile(options.profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw DdsError("unknown participant profile '" + options.profile + "'");
  }
  qos.name(options.name);
  if (options.transport != Transport::kProfile) {
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    if (options.max_message_size > 0) {
      udp->maxMessageSize = options.max_message_size;
    }
    if (options.socket_buffer_bytes > 0) {
      udp->receiveBufferSize = options.socket_buffer_bytes;
      udp->sendBufferSize = options.socket_buffer_bytes;
    }
    if (options.transport == Transport::kLoopbackOnly) {
      udp->interfaceWhiteList.emplace_back("127.0.0.1");
    } else {
      udp->interfaceWhiteList = options.interface_addresses;
    }
    qos.transport().use_builtin_transports = false;
    qos.transport().user_transports.clear();
    if (options.strip_statistics_submessage) {
      qos.transport().user_transports.push_back(
          std::make_shared<StripStatisticsTransportDescriptor>(udp));
    } else {
      qos.transport().user_transports.push_back(udp);
    }
  } else if (options.socket_buffer_bytes > 0) {
    // Fast DDS hands these to its built-in UDP transport (a profile's own transport descriptors
    // keep the sizes they name).
    qos.transport().listen_socket_buffer_size = options.socket_buffer_bytes;
    qos.transport().send_socket_buffer_size = options.socket_buffer_bytes;
  }
  if (options.flow_max_bytes_per_period > 0) {
    auto fc = std::make_shared<eprosima::fastdds::rtps::FlowControllerDescriptor>();
    fc->name = kFlowControllerName;  // a string literal: outlives the participant
    fc->scheduler = eprosima::fastdds::rtps::FlowControllerSchedulerPolicy::FIFO;
    fc->max_bytes_per_period = options.flow_max_bytes_per_period;
    fc->period_ms = options.flow_period_ms;
    qos.flow_controllers().push_back(fc);
    has_flow_controller_ = true;
  }
  participant_ = factory->create_participant(options.domain_id, qos);
  if (participant_ == nullptr) {
    throw DdsError("cannot create a DDS participant on domain " +
                   std::to_string(options.domain_id));
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    throw DdsError("cannot create publisher/subscriber");
  }
}

Participant::~Participant() {
  if (participant_ == nullptr) return;
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

fdds::Topic* Participant::topic(const std::string& name, fdds::TypeSupport type) {
  auto it = topics_.find(name);
  if (it != topics_.end()) return it->second;
  if (participant_->find_type(type.get_type_name()).empty()) {
    if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
      throw DdsError("cannot register type " + type.get_type_name());
    }
  }
  fdds::Topic* t = participant_->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  if (t == nullptr) throw DdsError("cannot create topic " + name);
  topics_.emplace(name, t);
  return t;
}

fdds::DataWriterQos Participant::writer_qos(const std::string& profile) const {
  fdds::DataWriterQos qos = fdds::DATAWRITER_QOS_DEFAULT;
  if (!profile.empty() &&
      publisher_->get_datawriter_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw DdsError("unknown data writer profile '" + profile + "' (are the QoS profiles loaded?)");
  }
  return qos;
}

fdds::DataWriterQos apply_writer_tweaks(fdds::DataWriterQos qos, const WriterTweaks& tweaks,
                                        const Participant& participant, const std::string& topic) {
  if (tweaks.data_sharing_off) qos.data_sharing().off();
  if (tweaks.use_flow_controller) {
    if (!participant.has_flow_controller()) {
      throw DdsError("writer on " + topic + " needs a flow controller the participant lacks");
    }
    qos.publish_mode().kind = fdds::ASYNCHRONOUS_PUBLISH_MODE;
    qos.publish_mode().flow_controller_name = kFlowControllerName;
  }
  return qos;
}

fdds::DataReaderQos apply_reader_tweaks(fdds::DataReaderQos qos, const ReaderTweaks& tweaks) {
  if (tweaks.max_instances > 0) {
    // KEEP_ALL has no depth: one sample per instance is what a keep-last-1 reader holds.
    const int depth = qos.history().kind == fdds::KEEP_LAST_HISTORY_QOS
                          ? std::max(1, qos.history().depth)
                          : std::max(1, qos.resource_limits().max_samples_per_instance);
    fdds::ResourceLimitsQosPolicy& r = qos.resource_limits();
    r.max_instances = tweaks.max_instances;
    r.max_samples_per_instance = depth;
    r.max_samples = tweaks.max_instances * depth;
    // Preallocate no more than is allowed (Fast DDS refuses allocated > max).
    r.allocated_samples = std::min(r.allocated_samples, r.max_samples);
  }
  return qos;
}

fdds::DataReaderQos Participant::reader_qos(const std::string& profile) const {
  fdds::DataReaderQos qos = fdds::DATAREADER_QOS_DEFAULT;
  if (!profile.empty() &&
      subscriber_->get_datareader_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw DdsError("unknown data reader profile '" + profile + "' (are the QoS profiles loaded?)");
  }
  return qos;
}

}  // namespace pfsd::dds

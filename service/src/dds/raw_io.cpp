#include "pfsd/dds/raw_io.hpp"

namespace pfsd::dds {

RawReader::RawReader(Participant& participant, const topics::TopicInfo& topic, Callback callback)
    : participant_(participant), callback_(std::move(callback)) {
  fdds::Topic* t =
      participant.topic(topic.topic, fdds::TypeSupport(new RawType(topic.make_type())));
  reader_ = participant.subscriber()->create_datareader(
      t, participant.reader_qos(topic.reader_profile), this, fdds::StatusMask::all());
  if (reader_ == nullptr) throw DdsError(std::string("cannot create a reader on ") + topic.topic);
}

RawReader::~RawReader() {
  reader_->set_listener(nullptr);
  participant_.subscriber()->delete_datareader(reader_);
}

void RawReader::on_data_available(fdds::DataReader* reader) {
  fdds::SampleInfo info;
  while (reader->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK) {
    if (info.valid_data) callback_(sample_, info);
  }
}

RawWriter::RawWriter(Participant& participant, const topics::TopicInfo& topic)
    : participant_(participant) {
  fdds::Topic* t =
      participant.topic(topic.topic, fdds::TypeSupport(new RawType(topic.make_type())));
  writer_ = participant.publisher()->create_datawriter(
      t, participant.writer_qos(topic.writer_profile), &listener_, fdds::StatusMask::all());
  if (writer_ == nullptr) throw DdsError(std::string("cannot create a writer on ") + topic.topic);
}

RawWriter::~RawWriter() { participant_.publisher()->delete_datawriter(writer_); }

bool RawWriter::write(const RawSample& sample) {
  return writer_->write(const_cast<RawSample*>(&sample));
}

}  // namespace pfsd::dds

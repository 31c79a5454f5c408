#include "pfsd/dds/raw_io.hpp"

namespace pfsd::dds {

RawReader::RawReader(Participant& participant, const topics::TopicInfo& topic, Callback callback,
                     const RawOptions& options)
    : participant_(participant), callback_(std::move(callback)) {
  fdds::Topic* t = participant.topic(
      topic.topic, fdds::TypeSupport(new RawType(topic.make_type(), options.max_bytes)));
  const std::string& profile = options.profile.empty() ? topic.reader_profile : options.profile;
  reader_ = participant.subscriber()->create_datareader(
      t, apply_reader_tweaks(participant.reader_qos(profile), options.reader), this,
      fdds::StatusMask::all());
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

RawWriter::RawWriter(Participant& participant, const topics::TopicInfo& topic,
                     const RawOptions& options)
    : participant_(participant), max_write_bytes_(options.max_write_bytes) {
  fdds::Topic* t = participant.topic(
      topic.topic, fdds::TypeSupport(new RawType(topic.make_type(), options.max_bytes)));
  const std::string& profile = options.profile.empty() ? topic.writer_profile : options.profile;
  writer_ = participant.publisher()->create_datawriter(
      t, apply_writer_tweaks(participant.writer_qos(profile), options.writer, participant, topic.topic),
      &listener_, fdds::StatusMask::all());
  if (writer_ == nullptr) throw DdsError(std::string("cannot create a writer on ") + topic.topic);
}

RawWriter::~RawWriter() { participant_.publisher()->delete_datawriter(writer_); }

bool RawWriter::write(const RawSample& sample) {
  if (max_write_bytes_ > 0 && sample.bytes.size() > max_write_bytes_) {
    ++refused_;
    return false;
  }
  return writer_->write(const_cast<RawSample*>(&sample));
}

}  // namespace pfsd::dds

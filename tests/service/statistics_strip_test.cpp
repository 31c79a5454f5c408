// The V2V participant sends RTPS messages without the 60-byte statistics submessage Debian's
// Fast DDS appends to each (issue #25: at most 300 bytes per V2V datagram). Hand-made messages:
// header, INFO_TS, DATA with a payload, then the statistics submessage as Fast DDS 2.9 writes it.
#include "pfsd/dds/statistics_strip.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

namespace pfsd::dds {
namespace {

using Bytes = std::vector<std::uint8_t>;

/// RTPS header 20 + INFO_TS 12 + DATA (24-byte header + `payload`), little endian.
Bytes rtps_message(const Bytes& payload) {
  Bytes m = {'R', 'T', 'P', 'S', 2, 3, 1, 15};
  m.resize(20, 0x11);                     // GUID prefix
  m.insert(m.end(), {0x09, 0x01, 8, 0});  // INFO_TS, E
  m.resize(m.size() + 8, 0x22);           // timestamp
  const std::size_t length = 20 + payload.size();
  m.insert(m.end(), {0x15, 0x05, static_cast<std::uint8_t>(length & 0xff),
                     static_cast<std::uint8_t>(length >> 8)});  // DATA, E|D
  m.resize(m.size() + 20, 0x33);                                // extra flags, ids, sequence number
  m.insert(m.end(), payload.begin(), payload.end());
  return m;
}

/// `m` with a statistics submessage appended (zeroed body, as add_stats_submsg leaves it).
Bytes with_statistics(Bytes m, bool little_endian = true) {
  if (little_endian) {
    m.insert(m.end(), {kStatisticsSubmessageId, 0x01, 56, 0});
  } else {
    m.insert(m.end(), {kStatisticsSubmessageId, 0x00, 0, 56});
  }
  m.resize(m.size() + 56, 0);
  return m;
}

Bytes strip(const Bytes& m, Bytes& scratch) {
  const auto out = without_statistics_submessage(m, scratch);
  return Bytes(out.begin(), out.end());
}

/// What Fast DDS's UDP transport checks before filling in a statistics submessage.
bool transport_would_write(const Bytes& m) {
  return m.size() >= 80 && m[m.size() - 60] == kStatisticsSubmessageId;
}

TEST(StatisticsStrip, TheTrailingStatisticsSubmessageIsLeftOutWithoutACopy) {
  const Bytes message = rtps_message(Bytes(200, 0x5A));
  const Bytes sent = with_statistics(message);
  ASSERT_EQ(sent.size(), 316u);
  Bytes scratch;
  const auto out = without_statistics_submessage(sent, scratch);
  EXPECT_EQ(out.data(), sent.data());
  EXPECT_EQ(Bytes(out.begin(), out.end()), message);
  EXPECT_EQ(out.size(), 256u);
  EXPECT_TRUE(scratch.empty());
  // Big-endian submessage headers are read as such.
  EXPECT_EQ(strip(with_statistics(message, false), scratch), message);
}

TEST(StatisticsStrip, MessagesWithoutOneAreSentAsTheyAre) {
  Bytes scratch;
  const Bytes plain = rtps_message(Bytes(200, 0x5A));
  EXPECT_EQ(strip(plain, scratch), plain);
  // 0x80 sixty bytes before the end but not a 56-byte submessage there.
  Bytes payload(200, 0x5A);
  payload[200 - 60] = kStatisticsSubmessageId;
  payload[200 - 58] = 40;
  const Bytes lookalike = rtps_message(payload);
  EXPECT_EQ(strip(lookalike, scratch), lookalike);
  // Shorter than a header and a statistics submessage.
  const Bytes tiny(70, kStatisticsSubmessageId);
  EXPECT_EQ(strip(tiny, scratch), tiny);
}

TEST(StatisticsStrip, AMessageTheTransportWouldOverwriteGetsEmptyInfoTsUntilItWouldNot) {
  for (int runs = 1; runs <= 3; ++runs) {
    // 0x80 at the spot the transport looks at and at the next runs-1 spots, 4 bytes apart.
    Bytes payload(200, 0x5A);
    for (int k = 0; k < runs; ++k) payload[200 - 60 + 4 * k] = kStatisticsSubmessageId;
    const Bytes message = rtps_message(payload);
    ASSERT_TRUE(transport_would_write(message));
    Bytes scratch;
    const Bytes out = strip(with_statistics(message), scratch);
    ASSERT_EQ(out.size(), message.size() + 4 * runs) << runs;
    EXPECT_EQ(Bytes(out.begin(), out.begin() + message.size()), message);
    for (int k = 0; k < runs; ++k) {
      const auto at = out.begin() + message.size() + 4 * k;
      EXPECT_EQ(Bytes(at, at + 4),
                Bytes(std::begin(kInfoTsInvalidate), std::end(kInfoTsInvalidate)));
    }
    EXPECT_FALSE(transport_would_write(out)) << runs;
  }
}

TEST(StatisticsStrip, WhenTooManyWouldBeNeededTheMessageGoesAsFastDdsMadeIt) {
  // 0x80 at every spot: more than kMaxInfoTsAppended would be needed.
  const Bytes sent = with_statistics(rtps_message(Bytes(200, kStatisticsSubmessageId)));
  Bytes scratch;
  EXPECT_EQ(strip(sent, scratch), sent);
  // One fewer than the limit: within 300 bytes for a 200-byte sample.
  Bytes payload(200, 0x5A);
  for (std::size_t k = 0; k < kMaxInfoTsAppended; ++k) {
    payload[200 - 60 + 4 * k] = kStatisticsSubmessageId;
  }
  const Bytes out = strip(with_statistics(rtps_message(payload)), scratch);
  EXPECT_EQ(out.size(), 256 + 4 * kMaxInfoTsAppended);
  EXPECT_LE(out.size(), 300u);
  EXPECT_FALSE(transport_would_write(out));
}

TEST(StatisticsStrip, RandomPayloadsAreNeverLeftForTheTransportToOverwrite) {
  std::mt19937 rng(25);
  std::uniform_int_distribution<int> size(0, 200), byte(0, 255), spot(0, 3);
  int padded = 0;
  for (int i = 0; i < 20000; ++i) {
    Bytes payload(static_cast<std::size_t>(size(rng)));
    // Bytes mostly 0x80 at a quarter of the trials, so the padded path is taken often.
    const bool eighties = spot(rng) == 0;
    for (auto& b : payload) {
      b = eighties && spot(rng) != 0 ? kStatisticsSubmessageId
                                     : static_cast<std::uint8_t>(byte(rng));
    }
    const Bytes message = rtps_message(payload);
    const Bytes sent = with_statistics(message);
    Bytes scratch;
    const Bytes out = strip(sent, scratch);
    if (out == sent) {
      // Only when no room was left: the statistics submessage then is where the transport looks.
      EXPECT_TRUE(transport_would_write(sent));
      continue;
    }
    EXPECT_FALSE(transport_would_write(out));
    ASSERT_GE(out.size(), message.size());
    EXPECT_LE(out.size(), message.size() + 4 * kMaxInfoTsAppended);
    EXPECT_EQ(Bytes(out.begin(), out.begin() + message.size()), message);
    if (out.size() > message.size()) ++padded;
  }
  EXPECT_GT(padded, 100);
}

}  // namespace
}  // namespace pfsd::dds

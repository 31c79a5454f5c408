// The daemon's fixed numbers, each with its reason, in one place (configurable ones are in
// DaemonConfig).
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>

namespace pfsd::tuning {

/// A rejected sample is logged at most this often per input (the first one at once, then a
/// count of those suppressed): a flood must not flood the journal.
inline constexpr std::int64_t kRejectLogPeriodNs = 5'000'000'000;
/// Any other warning that outside input can cause (e.g. an extraction refused) likewise.
inline constexpr std::int64_t kWarningLogPeriodNs = 5'000'000'000;
/// Maps the Status percentiles are taken over: about 17 s at 30 maps a second.
inline constexpr std::size_t kPercentileWindow = 512;
/// Ego-motion slots per sensor slot: ego-motion comes at 100-200 Hz, scans at 10-30 Hz.
inline constexpr std::size_t kEgoSlotsPerSensorSlot = 16;
/// The pipeline loop runs at least this often without input: waiting measurements, Status, the
/// debug grid and the watchdog are served from it.
inline constexpr std::chrono::milliseconds kLoopPeriod{5};
/// The watchdog is fed this many times per systemd watchdog interval.
inline constexpr int kWatchdogFeedsPerInterval = 4;
/// A 10 Hz V2V limit must not skip a map stamped 99.99 ms after the last sample.
inline constexpr std::int64_t kV2vRateSlackNs = 1'000'000;
/// A DDS source timestamp is the writer's clock, and anyone may forge it (one stamped 57 years
/// back set Status' latency p99 to 1.8e12 ms). It is used for latency only when it is at most
/// this far ahead of the sample's arrival (clock offset between hosts: PTP keeps a vehicle's
/// within microseconds, NTP within about a millisecond) ...
inline constexpr std::int64_t kSourceClockMaxAheadNs = 1'000'000;
/// ... and at most this far behind it (no sample of a live sensor is 10 s old on arrival; an
/// older stamp is a wrong clock, not latency).
inline constexpr std::int64_t kSourceClockMaxAgeNs = 10'000'000'000;
/// Bytes reserved for one encoded V2V payload (the sample's bound is 200).
inline constexpr std::size_t kV2vPayloadReserve = 256;
/// The largest V2V sample the V2V reader keeps (so one above the IDL's 200-byte bound is seen
/// and counted, not dropped by Fast DDS unseen): one fragmented sample of a few datagrams. A
/// longer one still vanishes inside Fast DDS, which reports it nowhere.
inline constexpr std::uint32_t kV2vMaxReceivedBytes = 4096;
/// Rt/pfs/v2v's InputStatus says stale after this long without an accepted sample: another
/// vehicle in range sends every 0.1 s (v2v.max_rate_hz 10). Informational: V2V never makes
/// pfsd degraded.
inline constexpr double kV2vTimeoutS = 1.0;
/// v2v.radio: separate. The radio process is down after this many of its status periods
/// (service.status_period_s) without a Status, and never sooner than kRadioMinTimeoutS.
inline constexpr double kRadioTimeoutPeriods = 3.0;
inline constexpr double kRadioMinTimeoutS = 0.5;

}  // namespace pfsd::tuning

// libFuzzer target for the V2V decoder. CMake builds it with clang when clang++ and its fuzzer
// runtime are there (tests/fuzz/CMakeLists.txt; ctest runs it: fuzz.V2vDecoder). By hand:
//
//   clang++ -std=c++20 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
//     -I core/include -I /usr/include/eigen3 \
//     tests/fuzz/v2v_decode_fuzz.cpp core/src/v2v/*.cpp core/src/geo/geo.cpp -o /tmp/v2v_decode_fuzz
//   /tmp/v2v_decode_fuzz -max_len=512 -max_total_time=60
//
// Properties checked on every input: the decoder never crashes or reads out of bounds (ASan),
// has no undefined behaviour (UBSan), rejects with a reason, and whatever it accepts is a valid
// map that re-encodes (at its own step, unbounded size) to an identical map. The CRC makes
// random inputs fail early, so the target also decodes the input with its CRC repaired, which
// sends the fuzzer's mutations into the bit-stream parser.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "pfs/v2v_codec.hpp"

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

void fix_crc(std::vector<std::uint8_t>& b) {
  unsigned crc = 0xFFFF;
  for (std::size_t i = 0; i + 2 < b.size(); ++i) {
    crc ^= static_cast<unsigned>(b[i]) << 8;
    for (int k = 0; k < 8; ++k) crc = (crc & 0x8000u) ? ((crc << 1) ^ 0x1021u) & 0xFFFFu : (crc << 1) & 0xFFFFu;
  }
  b[b.size() - 2] = static_cast<std::uint8_t>(crc >> 8);
  b[b.size() - 1] = static_cast<std::uint8_t>(crc & 0xFF);
}

void decode_and_check(const std::vector<std::uint8_t>& bytes) {
  pfs::PfsMap map;
  pfs::V2vHeader header;
  const pfs::V2vDecodeResult r = pfs::decode_v2v(bytes, map, header);
  if (!r.ok()) {
    check(!r.message.empty() && map.empty() && map.primitives.empty());
    return;
  }
  check(map.degree >= 1 && map.degree <= 7);
  check(map.control_points.size() <= 255 && map.primitives.size() <= 255);
  check(map.attributes.size() == map.control_points.size());
  for (const auto& p : map.control_points) check(std::isfinite(p.x()) && std::isfinite(p.y()));
  // Steps are 8-bit codes (format 4 on): what the header says is exactly a code's step.
  check(header.position_step_m > 0.0 &&
        pfs::v2v_step_of_code(pfs::v2v_step_code_of(header.position_step_m)) == header.position_step_m);
  check(map.primitives.empty() ||
        pfs::v2v_step_of_code(pfs::v2v_step_code_of(header.primitive_step_m)) == header.primitive_step_m);
  pfs::V2vEncodeOptions opt;
  opt.position_step_m = header.position_step_m;
  opt.max_position_step_m = header.position_step_m;
  opt.max_bytes = 1 << 16;
  opt.allow_coarsening = false;
  opt.primitive_step_m = header.primitive_step_m;  // the primitives' own precision (step code)
  opt.yaw_bits = header.yaw_bits;
  opt.curve_search = pfs::V2vEncodeOptions::CurveSearch::kNever;
  std::vector<std::uint8_t> again;
  pfs::encode_v2v(map, header.vehicle_id, header.shared, opt, again);  // must not throw
  pfs::PfsMap map2;
  pfs::V2vHeader header2;
  check(pfs::decode_v2v(again, map2, header2).ok());
  check(map2.control_points == map.control_points && map2.attributes == map.attributes);
  check(map2.primitives.size() == map.primitives.size() && map2.stamp_ns == map.stamp_ns);
  check(header2.shared.valid == header.shared.valid &&
        header2.shared.latitude_deg == header.shared.latitude_deg &&
        header2.shared.longitude_deg == header.shared.longitude_deg &&
        header2.shared.heading_rad == header.shared.heading_rad &&
        header2.shared.sigma_position_m == header.shared.sigma_position_m &&
        header2.shared.sigma_heading_rad == header.shared.sigma_heading_rad);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::uint8_t> bytes(data, data + size);
  decode_and_check(bytes);
  if (bytes.size() >= pfs::kV2vMinBytes) {
    bytes[0] = pfs::kV2vFormatByte;
    fix_crc(bytes);
    decode_and_check(bytes);
  }
  return 0;
}

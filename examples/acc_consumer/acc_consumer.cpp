// ACC-style consumer: how far is the lane ahead free, and what ends it?
//
//   acc_consumer [SAMPLE.bin|- [CURVATURE_1PM]]
//
// SAMPLE.bin is one V2V sample as raw bytes (as it arrives over CAN or rt/pfs/v2v/received); it is
// decoded without DDS. With no file (or -), the demo road (lane_ahead.hpp) is encoded and
// decoded the same way. Prints the free distance along the lane of constant CURVATURE_1PM
// (default 0: straight) and what limits it.
#include <pfs/map_query.hpp>
#include <pfs/v2v_codec.hpp>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string_view>
#include <vector>

#include "lane_ahead.hpp"

int main(int argc, char** argv) {
  std::vector<std::uint8_t> bytes;
  if (argc > 1 && std::string_view(argv[1]) != "-") {
    std::ifstream in(argv[1], std::ios::binary);
    if (!in) {
      std::fprintf(stderr, "acc_consumer: cannot read %s\n", argv[1]);
      return 2;
    }
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  } else {
    pfs::encode_v2v(acc::demo_road(), 7, pfs::V2vEncodeOptions{}, bytes);
  }
  const double curvature = argc > 2 ? std::atof(argv[2]) : 0.0;

  // The receiver's side: decode (checks CRC, ranges) and build the query object once per map.
  pfs::PfsMap map;
  pfs::V2vHeader header;
  const pfs::V2vDecodeResult r = pfs::decode_v2v(bytes, map, header);
  if (!r) {
    std::fprintf(stderr, "acc_consumer: sample rejected: %.*s\n", static_cast<int>(r.message.size()),
                 r.message.data());
    return 1;
  }
  const pfs::MapQuery query(map);
  std::printf("map from vehicle %u: %zu control points, %zu primitives, %zu bytes\n",
              header.vehicle_id, map.control_points.size(), map.primitives.size(), bytes.size());

  acc::print_lane_ahead(query, curvature);
  return 0;
}

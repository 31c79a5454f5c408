// ACC-style consumer: how far is the lane ahead free, and what ends it?
//
//   acc_consumer [SAMPLE.bin|- [CURVATURE_1PM]]
//
// SAMPLE.bin is one V2V sample as raw bytes (as it arrives over CAN or rt/pfs/v2v/received); it is
// decoded without DDS. With no file (or -), a demo road is encoded and decoded the same way: a 7 m wide
// road 80 m ahead, kerbs ("obstacle"), sensor range ("unknown") at its end, a car 30 m ahead.
// The ego vehicle stands at the map frame's origin heading +x (pfsd's maps are in the ego frame),
// 1.8 m wide; the lane ahead is the path of constant CURVATURE_1PM (default 0: straight) swept
// by its left edge, centre and right edge. Prints the free distance and what limits it.
#include <pfs/map_query.hpp>
#include <pfs/v2v_codec.hpp>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string_view>
#include <vector>

namespace {

pfs::PfsMap demo_road() {
  pfs::PfsMap m;
  m.degree = 2;
  auto add = [&](double x, double y, pfs::BoundaryAttribute a) {
    m.control_points.emplace_back(x, y);
    m.attributes.push_back(a);
  };
  for (double x = -5.0; x <= 80.0; x += 5.0) add(x, -3.5, pfs::BoundaryAttribute::kObstacle);
  add(80.0, 0.0, pfs::BoundaryAttribute::kUnknown);
  for (double x = 80.0; x >= -5.0; x -= 5.0) add(x, 3.5, pfs::BoundaryAttribute::kObstacle);
  m.attributes[16] = m.attributes[17] = m.attributes[18] = pfs::BoundaryAttribute::kUnknown;
  m.primitives.push_back(pfs::Primitive::rectangle({32.25, 0.3}, 4.5, 1.8, 0.02));
  return m;
}

const char* describe(const pfs::Clearance& c) {
  if (!c.hit) return "nothing within range";
  switch (c.limit.source) {
    case pfs::BoundarySource::kObstacle: return "an obstacle (the free-space boundary)";
    case pfs::BoundarySource::kUnknown: return "unknown space (unobserved beyond)";
    case pfs::BoundarySource::kPrimitive: return "an object (primitive)";
  }
  return "?";
}

}  // namespace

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
    pfs::encode_v2v(demo_road(), 7, pfs::V2vEncodeOptions{}, bytes);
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

  constexpr double kHalfWidth_m = 0.9, kRange_m = 150.0;
  double free_m = kRange_m;
  pfs::Clearance limit;
  for (const double offset : {kHalfWidth_m, 0.0, -kHalfWidth_m}) {
    // The edge's path is concentric with the centre's: curvature k / (1 - k offset); its length
    // scales by the same factor back to the centre's path length.
    const double scale = 1.0 - curvature * offset;
    const pfs::Clearance c = query.arc_clearance({0.0, offset, 0.0}, curvature / scale, kRange_m * scale);
    const double along_centre_m = c.distance_m / scale;
    std::printf("  %-6s %7.2f m  %s\n", offset > 0 ? "left" : offset < 0 ? "right" : "centre",
                along_centre_m, describe(c));
    if (c.hit && along_centre_m < free_m) {
      free_m = along_centre_m;
      limit = c;
    }
  }
  std::printf("free distance along the lane ahead: %.2f m, limited by %s\n", free_m, describe(limit));
  return 0;
}

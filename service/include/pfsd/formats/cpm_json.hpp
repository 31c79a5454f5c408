// A PFS map's free region as an ETSI CPM perception region in JSON (field names as in ETSI TS
// 103 324's ASN.1; format: docs/consumers.md, "The map as a CPM perception region").
#pragma once

#include <string>

#include "pfs/cpm_region.hpp"
#include "pfs/pfs_map.hpp"

namespace pfsd {

/// One JSON object on one line:
///   {"stamp_ns": s, "referencePose": {"x_m": x, "y_m": y, "yaw_rad": a},
///    "perceptionRegion": {"perceptionRegionConfidence": c,
///      "perceptionRegionShape": {"polygonal": {"polygon": [{"xCoordinate": cm, "yCoordinate": cm}, ...]}},
///      "shadowingApplies": true|false},
///    "pfs": {"edgeAttributes": ["obstacle"|"unknown", ...], "maxErrorM": e}}
/// Coordinates are centimetres in the map frame, which referencePose places in the world frame.
std::string cpm_region_json(const pfs::CpmRegion& region, const pfs::PfsMap& map);

}  // namespace pfsd

// A PFS map as JSON, the output of `pfs extract --json` (format: docs/pfs-extract.md).
#pragma once

#include <ostream>
#include <string>

#include "pfs/extract/extractor.hpp"
#include "pfs/pfs_map.hpp"

namespace pfsd {

/// Writes `map` and `timing` as one JSON object:
///   {"boundary": {"degree": 2, "closed": true, "uniform": true,
///                 "control_points": [[x, y], ...], "attributes": ["obstacle" | "unknown", ...]},
///    "primitives": [{"kind": "circle", "center": [x, y], "radius": r} |
///                   {"kind": "rectangle", "center": [x, y], "length": l, "width": w, "yaw": a}],
///    "timing_us": {"total": t, "median": ..., ...}}
/// Numbers are written with the shortest text that reads back to the same double; a non-finite
/// number (never produced by a valid map) is written as null so the output stays valid JSON.
/// Throws std::invalid_argument when the map's attributes do not match its control points.
void write_map_json(std::ostream& out, const pfs::PfsMap& map,
                    const pfs::ExtractionTiming& timing);

std::string map_to_json(const pfs::PfsMap& map, const pfs::ExtractionTiming& timing);

/// The same map on one line, with stamp and pose instead of the timing (`pfs echo`):
///   {"stamp_ns": s, "map_pose_in_world": [x, y, yaw], "boundary": {...}, "primitives": [...]}
/// Throws like write_map_json.
void write_map_json_line(std::ostream& out, const pfs::PfsMap& map);
std::string map_to_json_line(const pfs::PfsMap& map);

}  // namespace pfsd

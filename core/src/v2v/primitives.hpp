// Primitives' quantisation and precision (private to core/src/v2v): circles and rectangles on a
// lattice of their own, finer than the control points' one, with the step and the rectangle
// yaw bits chosen for the error target.
#pragma once

#include "format.hpp"
#include "pfs/pfs_map.hpp"

namespace pfs::v2v_detail {

// Primitives on their own lattice (step pstep) with `yaw_bits` of rectangle yaw: every
// primitive gets the combination of centre (its kCand nearest lattice points), sizes (floor or
// ceiling in steps) and yaw code (the two around it) with the smallest outline error: circles
// |dc| + |dr| (the distance between the two circles), rectangles the largest corner
// displacement. Sets q.m and the primitives of q; returns the largest error.
double quantise_primitives(const PfsMap& map, double pstep_m, int yaw_bits, Quantised& q);

// Primitives' precision: the yaw bits that keep every rectangle's corners within a quarter of
// the target from the yaw's rounding alone, then the coarsest step (scanning down from twice
// the target) at which the searched primitives are within the target. A circle at step p is
// within 1.08 p and a rectangle within 0.93 p + the yaw part, so the scan ends by p = 0.75 x
// target for every input; only a rectangle longer than ~50 km could miss it, and then the
// finest step is kept and the report says so. Fixed values from the options are used as given.
// Sets q.pstep_code, q.yaw_bits and the primitives of q; returns their largest error.
double choose_primitive_precision(const PfsMap& map, const V2vEncodeOptions& o, Quantised& q);

}  // namespace pfs::v2v_detail

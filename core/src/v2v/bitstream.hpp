// The V2V bit stream's writers (private to core/src/v2v): header and body, written to a
// BitWriter or counted by a BitCounter with the very same code, so the size of a candidate is
// exact; and the choice of the coding parameters by that exact count. The readers are in
// decoder.cpp; both take the field widths from format.hpp's table.
#pragma once

#include <cstdint>

#include "bits.hpp"
#include "format.hpp"
#include "pfs/v2v_codec.hpp"

namespace pfs::v2v_detail {

// Writes (or counts) the header fields after the format byte.
template <class Sink>
void put_header(Sink& s, std::uint32_t vehicle_id, StampNs stamp_ns, const Pose2& pose,
                const V2vSharedPose& shared, std::int64_t step_code);

// Writes (or counts) the bit stream after the header: the one place that defines it.
template <class Sink>
void put_body(Sink& s, const Quantised& q, int degree, const Params& p);

// Instantiated in bitstream.cpp for the two sinks.
extern template void put_header(BitCounter&, std::uint32_t, StampNs, const Pose2&,
                                const V2vSharedPose&, std::int64_t);
extern template void put_header(BitWriter&, std::uint32_t, StampNs, const Pose2&,
                                const V2vSharedPose&, std::int64_t);
extern template void put_body(BitCounter&, const Quantised&, int, const Params&);
extern template void put_body(BitWriter&, const Quantised&, int, const Params&);

// Parameter search by exact bit cost. Each part is independent, so each is minimised alone.
// quick = a smaller search (the best predictor by the proxy only), for the coarsening trials:
// its size is never below the full search's, so a step that fits quickly also fits in full.
Params choose_params(const Quantised& q, bool quick);

}  // namespace pfs::v2v_detail

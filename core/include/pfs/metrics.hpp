// Fidelity of a PFS map against the grid it was extracted from (used by tests and evaluation).
#pragma once

#include <opencv2/core/mat.hpp>

#include "pfs/grid_view.hpp"
#include "pfs/pfs_map.hpp"

namespace pfs {

/// Rasterises the PFS free region — the interior of the closed boundary curve minus the
/// primitives — onto the cells of `grid` (its geometry only: size, resolution, origin; the map
/// is taken to be in the grid's frame). A cell is in the region when its centre is. The curve is
/// sampled with `samples_per_segment` points per segment and filled by the even-odd rule.
/// `out` becomes CV_8U, grid.height x grid.width, row 0 = grid row 0, 255 inside, 0 outside.
/// An empty map gives an empty region.
void rasterize_pfs_free(const PfsMap& map, const GridView& grid, cv::Mat& out,
                        int samples_per_segment = 16);

struct FidelityMetrics {
  double iou = 0.0;                  ///< |PFS ∩ relevant| / |PFS ∪ relevant| (cells); 1 if both empty
  double boundary_mean_m = 0.0;      ///< mean distance between the two boundaries (both ways)
  double boundary_p95_m = 0.0;       ///< 95th percentile of those distances
  double occupied_fraction = 0.0;    ///< occupied cells in the PFS region / PFS region cells
  long long pfs_cells = 0;
  long long relevant_cells = 0;
  long long intersection_cells = 0;
  long long occupied_cells = 0;      ///< PFS region cells with free probability <= threshold
};

/// Compares the map with the relevant free space `relevant_mask` (CV_8U, nonzero = relevant,
/// the grid's size; e.g. Extractor::relevant_free_mask()). Boundary distances pool, for every
/// point of the relevant region's boundary (its cell edges, sampled at res/4, holes included), the
/// distance to the PFS boundary, and for every point of the PFS boundary inside the grid (sampled
/// at res/8), the distance to the relevant boundary. The PFS boundary is the boundary of the PFS
/// free region: the curve where no primitive covers its inner side, and the primitive outlines
/// whose outer side is free (inside the curve and in no other primitive), so the shared side of
/// an object split into two primitives, or an outline beyond the curve, does not count. Occupied = free probability
/// <= occupied_threshold in the (unfiltered) grid. Throws std::invalid_argument on a size
/// mismatch or an invalid grid view.
FidelityMetrics evaluate_fidelity(const PfsMap& map, const GridView& grid,
                                  const cv::Mat& relevant_mask, double occupied_threshold = 0.3);

}  // namespace pfs

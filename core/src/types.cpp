// Anchors the core library; geometry helpers are header-only (pfs/types.hpp).
#include "pfs/types.hpp"

#!/usr/bin/env bash
# MCAP interoperability: files written by pfsd::mcap::Writer (mcap_sample_writer) are read by the
# reference TypeScript reader @mcap/core (check_mcap.mjs), versions pinned in package.json.
# npm installs into WORK_DIR (the build tree), never into the source tree. Exits 77 (ctest: skipped)
# when node or npm is missing or the npm registry cannot be reached and nothing is installed yet.
# mcap_recordings_test.sh does the same for the files pfs record and pfs replay write.
#
# Usage: mcap_interop_test.sh MCAP_SAMPLE_WRITER SOURCE_DIR WORK_DIR
set -euo pipefail
writer=$1
src=$2
work=$3

. "$src/reference_reader_setup.sh"
setup_reference_reader "$src" "$work" || exit $?

samples="$work/samples"
rm -rf "$samples"
mkdir -p "$samples"
"$writer" "$samples"
node "$work/check_mcap.mjs" "$samples"

/* A subscriber of pfsd's outputs built on Cyclone DDS, a second DDS implementation, from pfsd's
 * IDL (renamed to the wire type names by cmake/wire_idl.cmake): shows that a consumer that is
 * not Fast DDS reads rt/pfs/map, rt/pfs/v2v and rt/pfs/status.
 *
 *   cyclone_subscriber DOMAIN SECONDS MIN_MAPS MIN_V2V MIN_STATUS MAPS_JSONL
 *
 * Reads for SECONDS (or until every minimum is reached when SECONDS is negative: a late joiner
 * that stops at its first samples), checks every sample against what pfsd promises (70-ish
 * control points with one attribute each, degree 2, closed and uniform, V2V payload within 188
 * bytes starting with the format's magic nibble) and writes every map as one JSON line (stamp,
 * control points, attributes, primitives) to MAPS_JSONL for a field-by-field comparison with
 * what Fast DDS's `pfs echo` receives. Exit status: 0 when every minimum was reached and no
 * sample broke a check, 1 otherwise, 2 when DDS entities cannot be created. */
#include <stdio.h>
#include <stdlib.h>

#include "dds/dds.h"
#include "pfs_msgs/msg/PfsMap.h"
#include "pfs_msgs/msg/PfsMapV2V.h"
#include "pfs_msgs/msg/Status.h"

enum { kMaxV2vPayload = 188, kV2vMagic = 0xB };

static long bad = 0;

static void fail(const char* what, long n) {
  fprintf(stderr, "cyclone_subscriber: sample %ld: %s\n", n, what);
  ++bad;
}

static void check_map(const pfs_msgs_msg_dds__PfsMap_* m, long n, FILE* out) {
  const uint32_t cps = m->control_points._length;
  if (m->attributes._length != cps) fail("attributes and control points differ in count", n);
  if (cps != 0 && (m->degree != 2 || !m->closed || !m->uniform)) fail("not a closed uniform degree-2 curve", n);
  if (m->header.frame_id == NULL || m->header.frame_id[0] == '\0') fail("empty frame_id", n);
  for (uint32_t i = 0; i < m->attributes._length; ++i)
    if (m->attributes._buffer[i] > 1) fail("attribute neither obstacle (0) nor unknown (1)", n);
  fprintf(out, "{\"stamp_ns\": %lld, \"control_points\": [",
          (long long)m->header.stamp.sec * 1000000000LL + (long long)m->header.stamp.nanosec);
  for (uint32_t i = 0; i < cps; ++i)
    fprintf(out, "%s[%.17g, %.17g]", i ? ", " : "", m->control_points._buffer[i].x,
            m->control_points._buffer[i].y);
  fprintf(out, "], \"attributes\": [");
  for (uint32_t i = 0; i < m->attributes._length; ++i)
    fprintf(out, "%s%u", i ? ", " : "", (unsigned)m->attributes._buffer[i]);
  fprintf(out, "], \"primitives\": [");
  for (uint32_t i = 0; i < m->primitives._length; ++i) {
    const pfs_msgs_msg_dds__Primitive_* p = &m->primitives._buffer[i];
    fprintf(out, "%s[%u, %.17g, %.17g, %.17g, %.17g, %.17g, %.17g]", i ? ", " : "", (unsigned)p->kind,
            p->center.x, p->center.y, p->radius_m, p->length_m, p->width_m, p->yaw_rad);
  }
  fprintf(out, "]}\n");
}

int main(int argc, char** argv) {
  if (argc != 7) {
    fprintf(stderr, "usage: %s DOMAIN SECONDS MIN_MAPS MIN_V2V MIN_STATUS MAPS_JSONL\n", argv[0]);
    return 2;
  }
  const dds_domainid_t domain = (dds_domainid_t)atoi(argv[1]);
  const double seconds = atof(argv[2]);
  const long min_maps = atol(argv[3]), min_v2v = atol(argv[4]), min_status = atol(argv[5]);
  FILE* out = fopen(argv[6], "w");
  if (out == NULL) {
    perror(argv[6]);
    return 2;
  }
  const dds_entity_t pp = dds_create_participant(domain, NULL, NULL);
  if (pp < 0) {
    fprintf(stderr, "cyclone_subscriber: participant: %s\n", dds_strretcode(-pp));
    return 2;
  }
  /* The map reader asks for what pfsd's map writer offers (reliable, transient local), so a late
   * joiner gets the latest map at once; V2V and status readers take best effort. */
  dds_qos_t* map_qos = dds_create_qos();
  dds_qset_reliability(map_qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(map_qos, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(map_qos, DDS_HISTORY_KEEP_LAST, 1);
  dds_qos_t* be_qos = dds_create_qos();
  dds_qset_reliability(be_qos, DDS_RELIABILITY_BEST_EFFORT, 0);
  const dds_entity_t tm = dds_create_topic(pp, &pfs_msgs_msg_dds__PfsMap__desc, "rt/pfs/map", NULL, NULL);
  const dds_entity_t tv = dds_create_topic(pp, &pfs_msgs_msg_dds__PfsMapV2V__desc, "rt/pfs/v2v", NULL, NULL);
  const dds_entity_t ts = dds_create_topic(pp, &pfs_msgs_msg_dds__Status__desc, "rt/pfs/status", NULL, NULL);
  const dds_entity_t rm = dds_create_reader(pp, tm, map_qos, NULL);
  const dds_entity_t rv = dds_create_reader(pp, tv, be_qos, NULL);
  const dds_entity_t rs = dds_create_reader(pp, ts, be_qos, NULL);
  dds_delete_qos(map_qos);
  dds_delete_qos(be_qos);
  if (tm < 0 || tv < 0 || ts < 0 || rm < 0 || rv < 0 || rs < 0) {
    fprintf(stderr, "cyclone_subscriber: cannot create topics/readers\n");
    dds_delete(pp);
    return 2;
  }
  long maps = 0, v2v = 0, status = 0, max_payload = 0;
  const int late_joiner = seconds < 0.0;
  const dds_time_t end = dds_time() + (dds_duration_t)((late_joiner ? -seconds : seconds) * 1e9);
  while (dds_time() < end) {
    void* s[1] = {NULL};
    dds_sample_info_t info[1];
    int n;
    while ((n = dds_take(rm, s, info, 1, 1)) > 0) {
      if (info[0].valid_data) check_map(s[0], ++maps, out);
      dds_return_loan(rm, s, n);
      s[0] = NULL;
    }
    while ((n = dds_take(rv, s, info, 1, 1)) > 0) {
      if (info[0].valid_data) {
        const pfs_msgs_msg_dds__PfsMapV2V_* m = s[0];
        ++v2v;
        if (m->payload._length == 0 || m->payload._length > kMaxV2vPayload)
          fail("V2V payload empty or above 188 bytes", v2v);
        else if ((m->payload._buffer[0] >> 4) != kV2vMagic)
          fail("V2V payload without the format's magic nibble", v2v);
        if ((long)m->payload._length > max_payload) max_payload = (long)m->payload._length;
      }
      dds_return_loan(rv, s, n);
      s[0] = NULL;
    }
    while ((n = dds_take(rs, s, info, 1, 1)) > 0) {
      if (info[0].valid_data) {
        const pfs_msgs_msg_dds__Status_* m = s[0];
        if (++status == 1) printf("cyclone_subscriber: first status: '%s'\n", m->summary);
        if (m->summary[0] == '\0') fail("empty status summary", status);
      }
      dds_return_loan(rs, s, n);
      s[0] = NULL;
    }
    if (late_joiner && maps >= min_maps && v2v >= min_v2v && status >= min_status) break;
    dds_sleepfor(DDS_MSECS(5));
  }
  fclose(out);
  printf("cyclone_subscriber: %ld maps, %ld V2V samples (largest payload %ld B), %ld status, %ld bad\n",
         maps, v2v, max_payload, status, bad);
  dds_delete(pp);
  return (maps >= min_maps && v2v >= min_v2v && status >= min_status && bad == 0) ? 0 : 1;
}

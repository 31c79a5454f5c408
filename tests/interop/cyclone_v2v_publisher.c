/* A Cyclone DDS publisher of rt/pfs/v2v (issue #18, defect 6): pfsd's V2V reader announced its
 * multicast locator only, and a Cyclone peer configured as docs/topics.md says could read
 * pfsd's V2V but got 0 of 50 samples through to it.
 *
 *   cyclone_v2v_publisher DOMAIN SAMPLES
 *
 * Waits up to 10 s for a matching reader, then writes SAMPLES samples of vehicle 100, 20 ms
 * apart, best effort (as pfsd's V2V writer). The payload is 40 bytes that are not the V2V format:
 * pfsd counts each one as received and rejected (decode_failed), which is what the test reads
 * from pfsd's log. Exit status 0 when a reader matched, 1 when none did, 2 on a DDS error. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dds/dds.h"
#include "pfs_msgs/msg/PfsMapV2V.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    fprintf(stderr, "usage: %s DOMAIN SAMPLES\n", argv[0]);
    return 2;
  }
  const dds_domainid_t domain = (dds_domainid_t)atoi(argv[1]);
  const int samples = atoi(argv[2]);
  const dds_entity_t pp = dds_create_participant(domain, NULL, NULL);
  if (pp < 0) {
    fprintf(stderr, "cyclone_v2v_publisher: participant: %s\n", dds_strretcode(-pp));
    return 2;
  }
  const dds_entity_t topic =
      dds_create_topic(pp, &pfs_msgs_msg_dds__PfsMapV2V__desc, "rt/pfs/v2v", NULL, NULL);
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  const dds_entity_t writer = topic < 0 ? topic : dds_create_writer(pp, topic, qos, NULL);
  dds_delete_qos(qos);
  if (writer < 0) {
    fprintf(stderr, "cyclone_v2v_publisher: writer: %s\n", dds_strretcode(-writer));
    dds_delete(pp);
    return 2;
  }
  dds_publication_matched_status_t matched = {0};
  for (int i = 0; i < 200 && matched.current_count == 0; ++i) {
    dds_get_publication_matched_status(writer, &matched);
    if (matched.current_count == 0) dds_sleepfor(DDS_MSECS(50));
  }
  if (matched.current_count == 0) {
    fprintf(stderr, "cyclone_v2v_publisher: no reader matched in 10 s\n");
    dds_delete(pp);
    return 1;
  }
  dds_sleepfor(DDS_MSECS(500)); /* the reader's side of discovery too */
  unsigned char payload[40];
  memset(payload, 0x5a, sizeof payload);
  pfs_msgs_msg_dds__PfsMapV2V_ s;
  s.vehicle_id = 100;
  s.payload._length = s.payload._maximum = sizeof payload;
  s.payload._buffer = payload;
  s.payload._release = false;
  for (int i = 0; i < samples; ++i) {
    dds_write(writer, &s);
    dds_sleepfor(DDS_MSECS(20));
  }
  dds_sleepfor(DDS_MSECS(300));
  printf("cyclone_v2v_publisher: wrote %d samples to %u reader(s)\n", samples,
         (unsigned)matched.current_count);
  dds_delete(pp);
  return 0;
}

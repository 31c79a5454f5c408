/* A Cyclone DDS stereo camera (issue #24): full-size disparity images on
 * rt/sensors/stereo/disparity beside a stationary ego-motion stream on rt/vehicle/ego_motion, as
 * a camera driver built on another DDS implementation would publish them. Over UDP with the
 * operating system's default socket buffers pfsd lost 97 of 100 such images without a trace.
 *
 *   cyclone_disparity_publisher DOMAIN IMAGES WIDTH HEIGHT RATE_HZ
 *
 * Waits up to 10 s for a reader of each topic, then writes IMAGES images at RATE_HZ, best
 * effort, keep last 1, and ego-motion (speed 0) every 10 ms from 0.5 s before the first image
 * to 0.5 s after the last. The image is a flat road seen by a camera 1.65 m above it looking
 * level (KITTI's intrinsics), disparity in 1/16 px; rows above the horizon are invalid. Stamps
 * are the wall clock. Exit status 0 when both readers matched, 1 when one did not, 2 on a DDS
 * error. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "dds/dds.h"
#include "pfs_msgs/msg/DisparityImage.h"
#include "pfs_msgs/msg/EgoMotion.h"

static const double kFx = 721.5377, kCx = 609.5593, kCy = 172.854, kBaseline = 0.5372;
static const double kHeight = 1.65;
static const uint16_t kInvalid = 0;
static const double kScale = 1.0 / 16.0;

static void wall_stamp(builtin_interfaces_msg_dds__Time_* t) {
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  t->sec = (int32_t)ts.tv_sec;
  t->nanosec = (uint32_t)ts.tv_nsec;
}

static int wait_matched(dds_entity_t writer) {
  dds_publication_matched_status_t m = {0};
  for (int i = 0; i < 200; ++i) {
    dds_get_publication_matched_status(writer, &m);
    if (m.current_count > 0) return 1;
    dds_sleepfor(DDS_MSECS(50));
  }
  return 0;
}

static void write_ego(dds_entity_t writer, pfs_msgs_msg_dds__EgoMotion_* ego) {
  wall_stamp(&ego->header.stamp);
  dds_write(writer, ego);
}

int main(int argc, char** argv) {
  if (argc != 6) {
    fprintf(stderr, "usage: %s DOMAIN IMAGES WIDTH HEIGHT RATE_HZ\n", argv[0]);
    return 2;
  }
  const dds_domainid_t domain = (dds_domainid_t)atoi(argv[1]);
  const int images = atoi(argv[2]);
  const uint32_t width = (uint32_t)atoi(argv[3]), height = (uint32_t)atoi(argv[4]);
  const double rate_hz = atof(argv[5]);
  if (images <= 0 || width == 0 || height == 0 || rate_hz <= 0) {
    fprintf(stderr, "cyclone_disparity_publisher: bad arguments\n");
    return 2;
  }
  const dds_entity_t pp = dds_create_participant(domain, NULL, NULL);
  if (pp < 0) {
    fprintf(stderr, "cyclone_disparity_publisher: participant: %s\n", dds_strretcode(-pp));
    return 2;
  }
  const dds_entity_t image_topic = dds_create_topic(
      pp, &pfs_msgs_msg_dds__DisparityImage__desc, "rt/sensors/stereo/disparity", NULL, NULL);
  const dds_entity_t ego_topic =
      dds_create_topic(pp, &pfs_msgs_msg_dds__EgoMotion__desc, "rt/vehicle/ego_motion", NULL, NULL);
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  const dds_entity_t image_writer =
      image_topic < 0 ? image_topic : dds_create_writer(pp, image_topic, qos, NULL);
  const dds_entity_t ego_writer =
      ego_topic < 0 ? ego_topic : dds_create_writer(pp, ego_topic, qos, NULL);
  dds_delete_qos(qos);
  if (image_writer < 0 || ego_writer < 0) {
    fprintf(stderr, "cyclone_disparity_publisher: writers: %s\n",
            dds_strretcode(-(image_writer < 0 ? image_writer : ego_writer)));
    dds_delete(pp);
    return 2;
  }
  if (!wait_matched(image_writer) || !wait_matched(ego_writer)) {
    fprintf(stderr, "cyclone_disparity_publisher: no reader matched in 10 s\n");
    dds_delete(pp);
    return 1;
  }
  dds_sleepfor(DDS_MSECS(500)); /* the readers' side of discovery too */

  uint16_t* data = malloc((size_t)width * height * sizeof *data);
  if (data == NULL) return 2;
  for (uint32_t v = 0; v < height; ++v) {
    /* A level camera at height h sees the road at depth fy h / (v - cy): d = b (v - cy) / h. */
    const double d = (double)v - kCy > 1.0 ? kBaseline * ((double)v - kCy) / kHeight : 0.0;
    const uint16_t raw = d > 0.0 ? (uint16_t)(d / kScale + 0.5) : kInvalid;
    for (uint32_t u = 0; u < width; ++u) data[(size_t)v * width + u] = raw;
  }
  pfs_msgs_msg_dds__DisparityImage_ img;
  memset(&img, 0, sizeof img);
  img.header.frame_id = "stereo_left";
  img.width = width;
  img.height = height;
  img.disparity_scale = (float)kScale;
  img.invalid_value = kInvalid;
  img.fx = img.fy = (float)kFx;
  img.cx = (float)(kCx * width / 1241.0);
  img.cy = (float)kCy;
  img.baseline_m = (float)kBaseline;
  img.mounting_pose.position.x = 1.0;
  img.mounting_pose.position.z = kHeight;
  img.mounting_pose.orientation.w = 1.0;
  img.data._length = img.data._maximum = width * height;
  img.data._buffer = data;
  img.data._release = false;

  pfs_msgs_msg_dds__EgoMotion_ ego;
  memset(&ego, 0, sizeof ego);
  ego.header.frame_id = "base_link";

  const dds_duration_t period = (dds_duration_t)(1e9 / rate_hz);
  const dds_duration_t ego_period = DDS_MSECS(10);
  dds_time_t next_ego = dds_time();
  const dds_time_t first_image = next_ego + DDS_MSECS(500);
  const dds_time_t end = first_image + (dds_duration_t)images * period + DDS_MSECS(500);
  int written = 0;
  for (;;) {
    const dds_time_t next_image = first_image + (dds_duration_t)written * period;
    const dds_time_t now = dds_time();
    if (now >= end) break;
    if (written < images && now >= next_image) {
      write_ego(ego_writer, &ego); /* ego-motion covering the image's stamp */
      wall_stamp(&img.header.stamp);
      dds_write(image_writer, &img);
      ++written;
      continue;
    }
    if (now >= next_ego) {
      write_ego(ego_writer, &ego);
      next_ego += ego_period;
      continue;
    }
    dds_time_t wake = next_ego;
    if (written < images && next_image < wake) wake = next_image;
    if (wake > now) dds_sleepfor(wake - now);
  }
  printf("cyclone_disparity_publisher: wrote %d images of %ux%u\n", written, (unsigned)width,
         (unsigned)height);
  free(data);
  dds_delete(pp);
  return 0;
}

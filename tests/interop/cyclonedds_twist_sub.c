/* Cyclone DDS 0.10 in C (the version under ROS 2 Humble's rmw_cyclonedds_cpp): a subscriber of
   rt/cmd_vel under ROS 2's type name, the default QoS (reliable, volatile, keep last 10),
   for SECONDS or until SIGINT/SIGTERM; prints each Twist. Loopback via CYCLONEDDS_URI. */
#include "Twist.h"
#include "dds/dds.h"
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>

static volatile sig_atomic_t stop = 0;
static void on_signal(int s) { (void)s; stop = 1; }

int main(int argc, char **argv) {
  if (argc < 3) { fprintf(stderr, "usage: %s DOMAIN SECONDS\n", argv[0]); return 2; }
  signal(SIGINT, on_signal); signal(SIGTERM, on_signal);
  dds_entity_t dp = dds_create_participant(atoi(argv[1]), NULL, NULL);
  dds_entity_t tp = dds_create_topic(dp, &geometry_msgs_msg_dds__Twist__desc, "rt/cmd_vel", NULL, NULL);
  dds_qos_t *q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 10);
  dds_entity_t rd = dds_create_reader(dp, tp, q, NULL);
  dds_delete_qos(q);
  void *samples[16]; dds_sample_info_t infos[16];
  geometry_msgs_msg_dds__Twist_ buf[16];
  for (int i = 0; i < 16; i++) samples[i] = &buf[i];
  long n = 0;
  dds_time_t end = dds_time() + (dds_time_t)(atof(argv[2]) * 1e9);
  while (!stop && dds_time() < end) {
    int k = dds_take(rd, samples, infos, 16, 16);
    for (int i = 0; i < k; i++)
      if (infos[i].valid_data) { n++; printf("twist %.6f %.6f\n", buf[i].linear.x, buf[i].angular.z); }
    dds_sleepfor(DDS_MSECS(5));
  }
  fflush(stdout);
  fprintf(stderr, "cyclonedds-c sub: %ld Twist on rt/cmd_vel\n", n);
  dds_delete(dp);
  return 0;
}

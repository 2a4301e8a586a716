/* Another vendor's reader of updraft's detections: Eclipse Cyclone DDS (C API), its types
 * generated at build time by Cyclone's own idlc from idl/detections.idl; nothing of
 * updraft's code. Prints one line per detection, "aircraft t=TIME s VERDICT OUTPUT".
 * Usage: cyclone_detections_reader DOMAIN COUNT [--ros] [--timeout-s S]
 *   --ros: the topic and type under ROS 2's names, as a ROS 2 node on rmw_cyclonedds
 *          subscribes (rt/updraft/detections, updraft::msg::dds_::ThermalDetection_).
 * Exits 0 after COUNT detections, 1 when none came for S seconds (default 60). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dds/dds.h"
#include "detections.h"

int main(int argc, char** argv) {
  if (argc < 3) {
    fprintf(stderr, "usage: cyclone_detections_reader DOMAIN COUNT [--ros]\n");
    return 2;
  }
  const dds_domainid_t domain = (dds_domainid_t)atoi(argv[1]);
  const long count = atol(argv[2]);
  int ros = 0;
  int timeout_s = 60;
  for (int i = 3; i < argc; ++i) {
    if (strcmp(argv[i], "--ros") == 0) ros = 1;
    if (strcmp(argv[i], "--timeout-s") == 0 && i + 1 < argc) timeout_s = atoi(argv[++i]);
  }
  dds_topic_descriptor_t desc = updraft_msg_ThermalDetection_desc;
  if (ros) desc.m_typename = "updraft::msg::dds_::ThermalDetection_";
  const dds_entity_t participant = dds_create_participant(domain, NULL, NULL);
  if (participant < 0) {
    fprintf(stderr, "cyclone: cannot create a participant: %s\n", dds_strretcode(-participant));
    return 1;
  }
  const dds_entity_t topic =
      dds_create_topic(participant, &desc, ros ? "rt/updraft/detections" : "updraft/detections", NULL, NULL);
  dds_qos_t* qos = dds_create_qos();
  /* Transient-local like updraft's detections writer: what it wrote before this reader
   * matched (up to its last 1000) comes as history. */
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, 0);
  const dds_entity_t reader = dds_create_reader(participant, topic, qos, NULL);
  dds_delete_qos(qos);
  if (topic < 0 || reader < 0) {
    fprintf(stderr, "cyclone: cannot create the reader\n");
    return 1;
  }
  dds_set_status_mask(reader, DDS_SUBSCRIPTION_MATCHED_STATUS | DDS_DATA_AVAILABLE_STATUS);
  const dds_entity_t ws = dds_create_waitset(participant);
  dds_waitset_attach(ws, reader, reader);
  long got = 0;
  int announced = 0;
  void* samples[1] = {NULL};
  dds_sample_info_t infos[1];
  while (got < count) {
    if (dds_waitset_wait(ws, NULL, 0, DDS_SECS(timeout_s)) <= 0) {
      fprintf(stderr, "cyclone: no detection for %d s (%ld of %ld)\n", timeout_s, got, count);
      return 1;
    }
    dds_subscription_matched_status_t m;
    if (!announced && dds_get_subscription_matched_status(reader, &m) == 0 && m.current_count > 0) {
      fprintf(stderr, "cyclone: matched %d writer(s)\n", (int)m.current_count);
      announced = 1;
    }
    while (got < count && dds_take(reader, samples, infos, 1, 1) > 0) {
      if (!infos[0].valid_data) continue;
      const updraft_msg_ThermalDetection* d = (const updraft_msg_ThermalDetection*)samples[0];
      static const char* const kVerdicts[] = {"sinking", "uncertain", "rising"};
      printf("%s t=%.3f s %s %+.4f\n", d->aircraft_id, (double)d->time_us / 1e6,
             d->verdict < 3 ? kVerdicts[d->verdict] : "?", d->output);
      fflush(stdout);
      ++got;
    }
  }
  dds_return_loan(reader, samples, 1);
  dds_delete(participant);
  return 0;
}

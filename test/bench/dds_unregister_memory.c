// dds_unregister_memory: does a Cyclone DDS writer give back the memory of instances it has
// unregistered? cadre-reorgd's leader writes one cadre/goals and one cadre/assignments instance
// per goal (transient-local, keep-last 1, as profiles::owned_topic) and unregisters each once the
// goal is final and archived. Built and run by dds_unregister_memory.sh; prints VmRSS every 40,000
// instances written (at most 100 registered at a time).
//
//   dds_unregister_memory DURABILITY (tl|volatile) MODE (unregister|dispose|keep) [reader]
#include <dds/dds.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cadre/goals.h"

static long rss_kb(void) {
  FILE* f = fopen("/proc/self/status", "r");
  char line[256];
  long kb = 0;
  if (f == NULL) return -1;
  while (fgets(line, sizeof line, f) != NULL) {
    if (strncmp(line, "VmRSS:", 6) == 0) kb = atol(line + 6);
  }
  fclose(f);
  return kb;
}

int main(int argc, char** argv) {
  if (argc < 3) {
    fprintf(stderr, "usage: %s tl|volatile unregister|dispose|keep [reader]\n", argv[0]);
    return 2;
  }
  const int durable = strcmp(argv[1], "tl") == 0;
  const char* mode = argv[2];
  const int with_reader = argc > 3 && strcmp(argv[3], "reader") == 0;
  const dds_entity_t pp = dds_create_participant(DDS_DOMAIN_DEFAULT, NULL, NULL);
  if (pp < 0) {
    fprintf(stderr, "participant: %s\n", dds_strretcode(pp));
    return 1;
  }
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(q, durable ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_writer_data_lifecycle(q, false);
  const dds_entity_t tp = dds_create_topic(pp, &cadre_Assignment_desc, "cadre_bench/unregister_memory", q, NULL);
  const dds_entity_t w = dds_create_writer(pp, tp, q, NULL);
  const dds_entity_t r = with_reader ? dds_create_reader(pp, tp, q, NULL) : 0;
  dds_delete_qos(q);
  cadre_Assignment s;
  memset(&s, 0, sizeof s);
  s.agent_id = "agent-1";
  s.role_id = "patroller";
  s.goal_class = "PatrolArea";
  void* buf[64];
  dds_sample_info_t info[64];
  for (unsigned long i = 1; i <= 200000; ++i) {
    s.goal_id = i;
    dds_write(w, &s);
    if (i > 100 && strcmp(mode, "keep") != 0) {
      s.goal_id = i - 100;
      if (strcmp(mode, "dispose") == 0) dds_dispose(w, &s);
      dds_unregister_instance(w, &s);
    }
    if (r != 0) {
      memset(buf, 0, sizeof buf);
      const int n = dds_take(r, buf, info, 64, 64);
      if (n > 0) dds_return_loan(r, buf, n);
    }
    if (i % 40000 == 0) {
      printf("%s %s%s instances=%lu rss_kb=%ld\n", durable ? "transient-local" : "volatile", mode,
             with_reader ? " +reader" : "", i, rss_kb());
    }
  }
  dds_delete(pp);
  return 0;
}

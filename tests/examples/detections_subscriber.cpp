// A minimal subscriber to updraft's live detections, written as another team would: only
// the published IDL (idl/detections.idl, run through fastddsgen) and the bare Fast DDS API.
// Usage: detections_subscriber DOMAIN [--ros] [--count N]
//   --ros    ROS 2 names: topic "rt/updraft/detections", type
//            "updraft::msg::dds_::ThermalDetection_"
// Prints one line per detection; exits after N detections (default: runs until killed).
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "detections.h"
#include "detectionsPubSubTypes.h"

using namespace eprosima::fastdds::dds;

namespace {
volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_signal(int) { g_stop = 1; }
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: detections_subscriber DOMAIN [--ros] [--count N]\n");
    return 2;
  }
  // Leave cleanly on Ctrl-C or SIGTERM: deleting the participant removes its shared memory.
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const int domain = std::atoi(argv[1]);
  bool ros = false;
  long count = -1;
  for (int i = 2; i < argc; ++i) {
    if (std::strcmp(argv[i], "--ros") == 0) ros = true;
    if (std::strcmp(argv[i], "--count") == 0 && i + 1 < argc) count = std::atol(argv[++i]);
  }
  DomainParticipant* participant =
      DomainParticipantFactory::get_instance()->create_participant(domain, PARTICIPANT_QOS_DEFAULT);
  TypeSupport type(new updraft::msg::ThermalDetectionPubSubType());
  if (ros) type->setName("updraft::msg::dds_::ThermalDetection_");
  type.register_type(participant);
  Topic* topic = participant->create_topic(ros ? "rt/updraft/detections" : "updraft/detections",
                                           type.get_type_name(), TOPIC_QOS_DEFAULT);
  DataReaderQos qos = DATAREADER_QOS_DEFAULT;
  qos.reliability().kind = RELIABLE_RELIABILITY_QOS;
  qos.history().kind = KEEP_ALL_HISTORY_QOS;  // a burst of detections must not overwrite itself
  // Also what the detector wrote just before it learnt of this reader (it keeps the last
  // 1000): discovery is not symmetric, and a VOLATILE reader would miss those.
  qos.durability().kind = TRANSIENT_LOCAL_DURABILITY_QOS;
  DataReader* reader = participant->create_subscriber(SUBSCRIBER_QOS_DEFAULT)->create_datareader(topic, qos);

  static const char* const kVerdicts[] = {"sinking", "uncertain", "rising"};
  long received = 0;
  bool matched = false;
  while (!g_stop && (count < 0 || received < count)) {
    if (!matched) {
      SubscriptionMatchedStatus status;
      reader->get_subscription_matched_status(status);
      if (status.current_count > 0) {
        matched = true;
        std::fprintf(stderr, "matched a detections writer\n");
      }
    }
    // A pause, not a gate: take whatever is there even when the wait timed out (its
    // notification can be missed when samples arrive while the previous take runs).
    reader->wait_for_unread_message({0, 100'000'000});
    updraft::msg::ThermalDetection d;
    SampleInfo info;
    while (reader->take_next_sample(&d, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      std::printf("%s t=%.3f s %s output=%+.4f confidence=%.4f model=%s\n", d.aircraft_id().c_str(),
                  static_cast<double>(d.time_us()) / 1e6, d.verdict() < 3 ? kVerdicts[d.verdict()] : "?", d.output(),
                  d.confidence(), d.model_id().c_str());
      std::fflush(stdout);
      ++received;
    }
  }
  participant->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(participant);
  return 0;
}

// A foreign DDS program for the integration tests: it knows only the published IDL
// (generated types) and raw Fast DDS, none of updraft's code, and writes garbage onto
// updraft's topics: NaN, infinities, out-of-range values, another sweep's id, a late
// duplicate. Usage: foreign_writer DOMAIN SWEEP_ID GRID_POINTS
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <thread>

#include "updraft.h"
#include "updraftPubSubTypes.h"
#include "updraftTypeObject.h"

using namespace eprosima::fastdds::dds;

namespace {

template <class PubSubType>
DataWriter* make_writer(DomainParticipant* p, Publisher* pub, const char* topic_name) {
  TypeSupport type(new PubSubType());
  type.register_type(p);
  Topic* topic = p->create_topic(topic_name, type.get_type_name(), TOPIC_QOS_DEFAULT);
  DataWriterQos qos = DATAWRITER_QOS_DEFAULT;
  qos.reliability().kind = RELIABLE_RELIABILITY_QOS;
  qos.history().kind = KEEP_ALL_HISTORY_QOS;
  return pub->create_datawriter(topic, qos);
}

/// Polls the writer's matched readers (this stand-alone tool keeps to the bare API).
bool wait_matched(DataWriter* w, int readers, int seconds) {
  for (int i = 0; i < seconds * 50; ++i) {
    PublicationMatchedStatus s;
    w->get_publication_matched_status(s);
    if (s.current_count >= readers) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: foreign_writer DOMAIN SWEEP_ID GRID_POINTS\n");
    return 2;
  }
  const int domain = std::atoi(argv[1]);
  const std::string sweep = argv[2];
  const auto grid = static_cast<std::size_t>(std::atoi(argv[3]));
  // Register the generated type objects before discovery starts: Fast DDS 2.9 crashes
  // (TypeObjectFactory::get_sequence_identifier) building a discovered type whose
  // sequences it has not registered itself.
  registerupdraftTypes();
  const auto started = std::chrono::steady_clock::now();
  auto* factory = DomainParticipantFactory::get_instance();
  DomainParticipant* p = factory->create_participant(domain, PARTICIPANT_QOS_DEFAULT);
  Publisher* pub = p->create_publisher(PUBLISHER_QOS_DEFAULT);
  DataWriter* results = make_writer<updraft::msg::RunResultPubSubType>(p, pub, "updraft/run_results");
  DataWriter* requests = make_writer<updraft::msg::DatasetRequestPubSubType>(p, pub, "updraft/dataset_requests");
  DataWriter* air = make_writer<updraft::msg::AirBatchPubSubType>(p, pub, "updraft/air_samples");
  // Readers: the farm's results; the atmosphere's requests; the glider's and a worker's air.
  if (!wait_matched(results, 1, 20) || !wait_matched(requests, 1, 20) || !wait_matched(air, 2, 20)) {
    std::fprintf(stderr, "foreign_writer: no updraft readers matched\n");
    return 1;
  }
  std::printf("foreign_writer: matched after %.2f s\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  int written = 0;

  auto result = [&](const std::string& id, std::uint32_t a, std::uint32_t r, std::size_t n, double fill, double odd) {
    updraft::msg::RunResult s;
    s.sweep_id(id);
    s.worker_id("intruder");
    s.alpha_index(a);
    s.run_index(r);
    s.outputs(std::vector<double>(n, fill));
    if (n > 3) s.outputs()[3] = odd;
    written += results->write(&s) ? 1 : 0;
  };
  result(sweep, 1, 0, grid, 0.0, nan);        // NaN
  result(sweep, 1, 1, grid, 0.0, inf);        // infinity
  result(sweep, 1, 2, grid, 0.0, 2.0);        // tanh cannot give 2
  result(sweep, 999, 0, grid, 0.0, 0.0);      // no such alpha
  result(sweep, 1, 99999, grid, 0.0, 0.0);    // no such run
  result(sweep, 1, 3, grid - 1, 0.0, 0.0);    // wrong length
  result("s-0000000000000000", 1, 4, grid, 0.0, 0.0);  // another sweep
  // A plausible duplicate of run (0, 0), which is done by now: must be ignored.
  result(sweep, 0, 0, grid, 0.5, 0.5);

  updraft::msg::DatasetRequest q;
  q.sweep_id(sweep);
  q.requester("intruder");
  q.alpha_index(999);
  written += requests->write(&q) ? 1 : 0;

  updraft::msg::AirBatch b;
  b.sweep_id(sweep);
  b.requester("intruder");
  b.dataset(0);
  b.vertical_air_m_s({nan, inf});
  b.horizontal_air_m_s({0.0, 0.0});
  written += air->write(&b) ? 1 : 0;

  for (DataWriter* w : {results, requests, air}) w->wait_for_acknowledgments({5, 0});
  std::printf("foreign_writer: wrote %d samples\n", written);
  p->delete_contained_entities();
  factory->delete_participant(p);
  return written == 10 ? 0 : 1;
}

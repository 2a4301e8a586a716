// Writes the wire fuzzer's seed corpus: one valid sample of each type, serialized as a
// writer would, behind its type byte. Usage: wire_seeds DIR (tests/fuzz/corpus/wire)
// [PROGRESS_DIR] (tests/fuzz/corpus/progress: two progress frames as the farm's writer puts
// them in its pipe, behind the byte that sets the fuzzer's piece size).
#include <fastdds/rtps/common/SerializedPayload.h>
#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <string>

#include "dds/progress_pipe.h"
#include "dds/wire.h"
#include "pipeline/service.h"
#include "pipeline/wire.h"

namespace {

namespace wire = updraft::dds;
namespace pipeline = updraft::pipeline;

template <class T>
void write_seed(const std::string& dir, int kind, const char* name, T sample) {
  typename wire::Topic<T>::PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&sample)());
  if (!type.serialize(&sample, &payload)) {
    std::fprintf(stderr, "wire_seeds: %s does not serialize\n", name);
    std::exit(1);
  }
  std::ofstream out(dir + "/" + name, std::ios::binary);
  const char k = static_cast<char>(kind);
  out.write(&k, 1);
  out.write(reinterpret_cast<const char*>(payload.data), payload.length);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 && argc != 3) {
    std::fprintf(stderr, "usage: wire_seeds WIRE_DIR [PROGRESS_DIR]\n");
    return 2;
  }
  const std::string dir = argv[1];
  const auto plan = updraft::experiment::load_plan({UPDRAFT_SOURCE_DIR "/deploy/experiments/quick.textproto"});
  const std::string id = pipeline::sweep_id_of(plan);
  const std::string me = "0123456789abcdef01234567";
  updraft::sweep::OrderRoute route;
  route.farm(me);
  route.atmosphere(me);
  route.glider(me);
  route.worker(me);
  updraft::sweep::RunRef ref;
  ref.alpha_index(2);
  ref.run_index(3);

  updraft::sweep::WorkOrder order;
  order.sweep_id(id);
  order.route(route);
  order.order_id(7);
  order.runs({ref});
  order.control_alphas({2});
  write_seed(dir, 0, "work_order", order);

  updraft::sweep::AirBatch air;
  air.sweep_id(id);
  air.route(route);
  air.order_id(7);
  air.runs({ref});
  air.control_alphas({2});
  pipeline::fill_air(air, plan);
  write_seed(dir, 1, "air_batch", air);

  updraft::sweep::FlightStateBatch flight;
  flight.sweep_id(id);
  flight.route(route);
  flight.order_id(7);
  flight.runs({ref});
  flight.control_alphas({2});
  pipeline::fill_flight(flight, air, plan);
  write_seed(dir, 2, "flight_state_batch", flight);

  updraft::sweep::RunResults results;
  results.sweep_id(id);
  results.route(route);
  results.order_id(7);
  results.runs({ref});
  results.grid_points(static_cast<std::uint32_t>(plan.variant(0).w_eval_m_s.size()));
  results.outputs(std::vector<double>(results.grid_points(), 0.25));
  write_seed(dir, 3, "run_results", results);

  updraft::sweep::ServiceStatus status;
  status.role(updraft::sweep::ROLE_WORKER);
  status.name("w1");
  status.instance(me);
  status.host("h1");
  status.pid(42);
  status.sweep_id(id);
  status.lanes(8);
  write_seed(dir, 4, "service_status", status);

  updraft::physics::FlightMeasurement m{14.0, 13.9, 13.9, -0.6, 0.05, 22.0, 0.045, -0.045};
  write_seed(dir, 5, "live_flight_state", wire::live_state("g1", 1'000'000, 10.0, 20.0, 500.0, m));

  updraft::msg::ThermalDetection d;
  d.aircraft_id("g1");
  d.time_us(1'000'000);
  d.measured_time_us(1'000'000);
  d.verdict(updraft::msg::VERDICT_RISING);
  d.output(0.8);
  d.confidence(0.8);
  d.model_id("m-1");
  write_seed(dir, 6, "thermal_detection", d);

  updraft::msg::ThermalEstimate e;
  e.aircraft_id("g1");
  e.method("ekf");
  e.x_m(100.0);
  e.y_m(-50.0);
  e.strength_m_s(2.0);
  e.radius_m(80.0);
  std::array<double, 16> covariance;
  covariance.fill(0.1);
  e.covariance(covariance);
  write_seed(dir, 7, "thermal_estimate", e);

  updraft::msg::GliderPositionBatch p;
  p.fleet(me);
  p.aircraft_id({"g1", "g2"});
  p.x_m({1.0, 2.0});
  p.y_m({3.0, 4.0});
  p.z_m({500.0, 510.0});
  write_seed(dir, 8, "glider_positions", p);

  updraft::msg::LiveAirBatch a;
  a.fleet(me);
  a.aircraft_id({"g1"});
  a.vertical_m_s({1.5});
  write_seed(dir, 9, "live_air", a);

  updraft::msg::LiveThermalField f;
  f.x_m({800.0});
  f.y_m({0.0});
  f.radius_m({150.0});
  f.peak_m_s({3.0});
  write_seed(dir, 10, "thermal_field", f);
  std::printf("wire_seeds: 11 seeds in %s\n", dir.c_str());
  if (argc == 3) {
    int fds[2];
    if (pipe2(fds, O_CLOEXEC) != 0) return 1;
    {
      wire::ProgressPipeWriter writer(fds[1]);
      updraft::sweep::SweepProgress progress;
      progress.sweep_id(id);
      progress.runs_total(700);
      progress.workers_alive(2);
      progress.atmospheres_alive(1);
      progress.gliders_alive(1);
      progress.runs_done(128);
      progress.runs_per_s(2.5);
      writer.write(progress);
      progress.runs_done(700);
      progress.complete(true);
      writer.write(progress);
    }
    close(fds[1]);
    std::string frames(1, static_cast<char>(7));  // pieces of 8 bytes
    char buf[8192];
    for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;) frames.append(buf, static_cast<std::size_t>(n));
    close(fds[0]);
    std::ofstream(std::string(argv[2]) + "/two_frames", std::ios::binary) << frames;
    std::printf("wire_seeds: a seed of %zu bytes in %s\n", frames.size(), argv[2]);
  }
  return 0;
}

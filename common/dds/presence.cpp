#include "dds/presence.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <stdexcept>

#include "dds/wire.h"
#include "util/subprocess.h"

namespace updraft::dds {

namespace {

std::vector<std::string> partitions_of(const std::vector<farm::Role>& roles) {
  std::vector<std::string> out;
  for (farm::Role r : roles) out.push_back(presence_partition(r));
  return out;
}

}  // namespace

std::string presence_partition(farm::Role role) { return std::string("presence.") + farm::role_name(role); }

namespace {

/// What a PKI made before the role partitions grants: presence in the default partition only.
void warn_old_permissions(const char* what) {
  spdlog::warn("this identity's permissions grant no 'presence.*' partition (a PKI made before them): {} the default "
               "partition only; `updraft pki init` again for the cheaper presence of many secure processes",
               what);
}

}  // namespace

std::unique_ptr<Writer<sweep::ServiceStatus>> Presence::make_writer(Participant& participant, farm::Role role) {
  try {
    return std::make_unique<Writer<sweep::ServiceStatus>>(participant, std::vector<std::string>{"", presence_partition(role)});
  } catch (const std::runtime_error&) {
    if (!participant.secure()) throw;
    warn_old_permissions("announcing this process in");
    return std::make_unique<Writer<sweep::ServiceStatus>>(participant);
  }
}

Presence::Presence(Participant& participant, farm::Role role, const std::string& name, const std::string& sweep_id,
                   unsigned lanes)
    : self_{role, name, participant.instance(), host_name(), static_cast<std::uint32_t>(getpid()), lanes},
      writer_(make_writer(participant, role)),
      assert_every_(writer_->liveliness_period()) {
  sweep::ServiceStatus& s = status_;
  s.role(static_cast<std::uint8_t>(role));
  s.name(self_.name);
  s.instance(self_.instance);
  s.host(self_.host);
  s.pid(self_.pid);
  s.sweep_id(sweep_id);
  s.lanes(lanes);
  if (!writer_->write(s)) throw std::runtime_error("cannot announce this process on " + std::string(Topic<sweep::ServiceStatus>::kName));
  announced_ = std::chrono::steady_clock::now();
}

KeptAlive::KeptAlive(Participant& participant, farm::Role role, const std::string& name, const std::string& sweep_id,
                     unsigned lanes, std::chrono::milliseconds period)
    : presence_(participant, role, name, sweep_id, lanes) {
  thread_ = std::thread([this, period] {
    std::unique_lock lock(quit_mutex_);
    while (!quit_cv_.wait_for(lock, period, [this] { return quit_; })) {
      if (busy_.load()) assert_alive();
    }
  });
}

KeptAlive::~KeptAlive() {
  {
    std::lock_guard lock(quit_mutex_);
    quit_ = true;
  }
  quit_cv_.notify_all();  // not a sleep to wait out on the way to exit
  thread_.join();
}

void KeptAlive::assert_alive() {
  std::lock_guard lock(mutex_);
  presence_.assert_alive();
}

void Presence::assert_alive() {
  const auto now = std::chrono::steady_clock::now();
  if (now - asserted_ >= assert_every_) {
    writer_->assert_liveliness();
    asserted_ = now;
  }
  if (now - announced_ < std::chrono::seconds(5)) return;
  announced_ = now;
  writer_->write(status_);  // KEEP_LAST: the same sample again, never blocking for long
}

PresenceWatch::PresenceWatch(Participant& participant, std::string sweep_id, DropLog& drops,
                             std::function<void(const PresenceEvent&)> on_event, const std::vector<farm::Role>& roles)
    : sweep_id_(std::move(sweep_id)),
      drops_(drops),
      on_event_(std::move(on_event)) {
  try {
    reader_ = make_reader(participant, partitions_of(roles));
  } catch (const std::runtime_error&) {
    if (!participant.secure() || roles.empty()) throw;
    warn_old_permissions("reading presence of every role in");
    reader_ = make_reader(participant, {});
  }
}

std::unique_ptr<Reader<sweep::ServiceStatus>> PresenceWatch::make_reader(Participant& participant,
                                                                         const std::vector<std::string>& partitions) {
  return std::make_unique<Reader<sweep::ServiceStatus>>(
          participant,
          [this](const sweep::ServiceStatus& s, const eprosima::fastdds::dds::SampleInfo& info) {
            if (!drops_.admit(check(s, sender_instance(info)), info, "a service status")) return;
            if (s.sweep_id() != sweep_id_) return;  // another sweep's member: not ours to use
            PresenceEvent e;
            e.member = member_of(s);
            on_event_(e);
          },
          partitions,
          [this](const eprosima::fastdds::dds::LivelinessChangedStatus& status) {
            // alive_count falls when a live writer's lease runs out or the writer goes; it
            // rises when a writer (re)asserts. not_alive_count alone changes nothing.
            PresenceEvent e;
            e.member.instance = instance_of_handle(status.last_publication_handle);
            if (status.alive_count_change < 0) {
              e.kind = PresenceEvent::Kind::kLost;
            } else if (status.alive_count_change > 0) {
              e.kind = PresenceEvent::Kind::kAlive;
            } else {
              return;
            }
            on_event_(e);
          });
}

}  // namespace updraft::dds

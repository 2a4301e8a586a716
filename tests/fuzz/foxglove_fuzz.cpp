// libFuzzer: a Foxglove client's text messages, as the bridge parses them. Anything but a
// ProtocolError escaping the parser is a finding (the bridge would die, not drop the client).
// Property: a subscribe or unsubscribe it accepted, written again as the protocol spells it,
// parses to the same ids.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <variant>

#include <nlohmann/json.hpp>

#include "foxglove/protocol.h"

namespace {

namespace fox = updraft::foxglove;

[[noreturn]] void broken(const char* what) {
  std::fprintf(stderr, "foxglove_fuzz: property broken: %s\n", what);
  std::abort();
}

std::string spelled(const fox::Subscribe& s) {
  nlohmann::json subs = nlohmann::json::array();
  for (const auto& [id, channel] : s.subscriptions) subs.push_back({{"id", id}, {"channelId", channel}});
  return nlohmann::json{{"op", "subscribe"}, {"subscriptions", subs}}.dump();
}

std::string spelled(const fox::Unsubscribe& u) {
  return nlohmann::json{{"op", "unsubscribe"}, {"subscriptionIds", u.subscription_ids}}.dump();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  fox::ClientMessage m;
  try {
    m = fox::parse_client_message(text);
  } catch (const fox::ProtocolError&) {
    return 0;
  }
  if (const auto* s = std::get_if<fox::Subscribe>(&m)) {
    const auto again = fox::parse_client_message(spelled(*s));
    const auto* t = std::get_if<fox::Subscribe>(&again);
    if (!t || t->subscriptions != s->subscriptions) broken("a subscribe written again parses to other ids");
  } else if (const auto* u = std::get_if<fox::Unsubscribe>(&m)) {
    const auto again = fox::parse_client_message(spelled(*u));
    const auto* v = std::get_if<fox::Unsubscribe>(&again);
    if (!v || v->subscription_ids != u->subscription_ids) broken("an unsubscribe written again parses to other ids");
  }
  return 0;
}

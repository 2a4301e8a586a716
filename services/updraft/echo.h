#pragma once
/// `updraft echo TOPIC`: prints every sample of one of updraft's topics as a JSON line.

#include <optional>
#include <string>

namespace updraft::cli {

struct EchoOptions {
  std::string topic;
  std::optional<int> domain;
  std::string qos;
  long count = -1;  ///< stop after this many samples; -1 = until Ctrl-C
  bool ros_naming = false;
  /// Each line as {"sample": ..., "source_time_ns": ..., "reception_time_ns": ...}: when its
  /// writer stamped it and when it arrived here (for latency figures).
  bool times = false;
  /// Each line as {"sample": ..., "writer": GUID, "sequence": N}: which writer wrote it, and
  /// its sequence number there (a gap is a sample lost on the way; with --times, both).
  bool writer = false;
  std::string security;  ///< PKI folder: read (replay: write) under DDS-Security
};

/// The topic names `updraft echo` knows, for the help text.
std::string echo_topics();

int echo(const EchoOptions& options);

}  // namespace updraft::cli

#pragma once
/// A map that keeps only what was used recently: entries unused for `forget_after` go at
/// forget_idle(), and beyond `capacity` the least recently used one goes at once. For state
/// keyed by ids that strangers choose (a detector's aircraft, say), so that a writer that
/// makes up a new id per sample cannot grow it without end. The caller passes the time.

#include <chrono>
#include <cstddef>
#include <iterator>
#include <list>
#include <string>
#include <unordered_map>
#include <utility>

namespace updraft {

template <class Value>
class RecentMap {
 public:
  using Clock = std::chrono::steady_clock;

  RecentMap(std::size_t capacity, std::chrono::milliseconds forget_after)
      : capacity_(capacity < 1 ? 1 : capacity), forget_after_(forget_after) {}

  /// The entry of `key`, made (value-initialised) when absent, and marked used at `now`;
  /// `made` says which.
  Value& use(const std::string& key, Clock::time_point now, bool* made = nullptr) {
    auto it = index_.find(key);
    if (it != index_.end()) {
      order_.splice(order_.begin(), order_, it->second);
      it->second->used = now;
      if (made) *made = false;
      return it->second->value;
    }
    if (index_.size() >= capacity_) {
      index_.erase(order_.back().key);
      order_.pop_back();
      ++evicted_;
    }
    order_.push_front(Entry{key, Value{}, now});
    index_.emplace(key, order_.begin());
    if (made) *made = true;
    return order_.front().value;
  }

  /// Forgets the entries unused for longer than forget_after; returns how many.
  std::size_t forget_idle(Clock::time_point now) {
    std::size_t n = 0;
    while (!order_.empty() && now - order_.back().used > forget_after_) {
      index_.erase(order_.back().key);
      order_.pop_back();
      ++n;
    }
    return n;
  }

  std::size_t size() const { return index_.size(); }
  bool contains(const std::string& key) const { return index_.count(key) > 0; }
  /// Entries pushed out by the capacity so far.
  std::size_t evicted() const { return evicted_; }

 private:
  struct Entry {
    std::string key;
    Value value;
    Clock::time_point used;
  };
  std::size_t capacity_;
  std::chrono::milliseconds forget_after_;
  std::list<Entry> order_;  ///< most recently used first
  std::unordered_map<std::string, typename std::list<Entry>::iterator> index_;
  std::size_t evicted_ = 0;
};

}  // namespace updraft

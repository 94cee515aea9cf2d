// The stamp synchronizer of biped_core/sync.py (its reference, held to it by
// test_native_paths.py): the parts of one tick, sent on separate topics, collected by stamp
// and handed out as frames, every required stream at one stamp plus an optional partner
// matched by rule. LOCKSTEP: every complete stamp, oldest first; the partner is the one of
// the previous frame (the first frame: its own), waited for until a later one shows it
// will not come. REALTIME: the newest complete stamp (older ones dropped); the partner is
// the newest at or before it, waited for only until the first has come. A stream item not
// newer than the last frame is stale. ``Frame`` holds one item per stream (filled by the
// caller); frames are kept and reused, so their buffers keep their capacity.
#pragma once

#include <algorithm>
#include <cstdint>
#include <iterator>
#include <map>
#include <vector>

namespace biped {

inline constexpr std::size_t kMaxPendingStamps = 1000;   // sync.MAX_PENDING_STAMPS

template <class Frame, class Partner = int>
class StampSync {
 public:
  StampSync(bool lockstep, int streams, bool has_partner)
      : lockstep_(lockstep), all_(static_cast<unsigned>((1u << streams) - 1)),
        has_partner_(has_partner) {}

  // The frame of ``stamp`` to put stream ``stream``'s item into (fill it, then call
  // filled()), or nullptr when the item is stale (counted).
  Frame *slot(std::int64_t stamp) {
    if (has_last_ && stamp <= last_) {
      ++stale_;
      return nullptr;
    }
    auto it = std::lower_bound(pending_.begin(), pending_.end(), stamp,
                               [](const Entry &e, std::int64_t s) { return e.stamp < s; });
    if (it != pending_.end() && it->stamp == stamp) return &it->frame;
    Entry entry = spare();
    entry.stamp = stamp;
    entry.mask = 0;
    it = pending_.insert(it, std::move(entry));
    if (pending_.size() > kMaxPendingStamps) {     // a stream that stopped: drop the oldest
      const bool itself = pending_.front().stamp == stamp;
      recycle(pending_.begin());
      if (itself) return &dropped_;               // filled, and forgotten (as sync.py does)
    }
    return &find(stamp)->frame;
  }

  // Returns whether the stamp is now complete.
  bool filled(std::int64_t stamp, int stream) {
    auto it = find(stamp);
    if (it == pending_.end()) return false;
    it->mask |= 1u << stream;
    return it->mask == all_;
  }

  void put_partner(std::int64_t stamp, const Partner &item) { partners_[stamp] = item; }

  // The next frame to act on, consumed: its stamp, items and partner (nullptr: none).
  // False when there is none yet. The frame stays valid until the next call that changes
  // the synchronizer.
  bool next(std::int64_t *stamp, Frame **frame, const Partner **partner) {
    auto chosen = pending_.end();
    for (auto it = pending_.begin(); it != pending_.end(); ++it) {
      if (it->mask != all_) continue;
      chosen = it;
      if (lockstep_) break;                       // the oldest complete; else the newest
    }
    if (chosen == pending_.end()) return false;
    const std::int64_t s = chosen->stamp;
    const Partner *matched = nullptr;
    if (has_partner_ && !match_partner(s, &matched)) return false;
    std::swap(current_, chosen->frame);
    if (matched) {
      partner_ = *matched;
      matched = &partner_;
    }
    consume(s);
    *stamp = s;
    *frame = &current_;
    *partner = matched;
    return true;
  }

  // Forget everything stamped before ``stamp`` (the driver, whose tick has moved on).
  void discard_before(std::int64_t stamp) {
    const std::int64_t floor = stamp - 1;
    if (!has_last_ || floor > last_) consume(floor);
  }

  bool has_last() const { return has_last_; }
  std::int64_t last_stamp() const { return last_; }
  long stale() const { return stale_; }
  // What the oldest held stamp waits for: its stamp and the missing streams' bits
  // (0: the partner); false when nothing is held.
  bool waiting_for(std::int64_t *stamp, unsigned *missing) const {
    for (const auto &e : pending_) {
      if (e.mask == all_) {
        *stamp = e.stamp;
        *missing = 0;
        return true;
      }
    }
    if (pending_.empty()) return false;
    *stamp = pending_.front().stamp;
    *missing = all_ & ~pending_.front().mask;
    return true;
  }

 private:
  struct Entry {
    std::int64_t stamp = 0;
    unsigned mask = 0;
    Frame frame;
  };
  using Iter = typename std::vector<Entry>::iterator;

  Iter find(std::int64_t stamp) {
    auto it = std::lower_bound(pending_.begin(), pending_.end(), stamp,
                               [](const Entry &e, std::int64_t s) { return e.stamp < s; });
    return (it != pending_.end() && it->stamp == stamp) ? it : pending_.end();
  }

  Entry spare() {
    if (spares_.empty()) return Entry{};
    Entry e = std::move(spares_.back());
    spares_.pop_back();
    return e;
  }

  void recycle(Iter it) {
    spares_.push_back(std::move(*it));
    pending_.erase(it);
  }

  bool match_partner(std::int64_t stamp, const Partner **out) {
    if (lockstep_) {
      const std::int64_t wanted = has_last_ ? last_ : stamp;
      auto it = partners_.find(wanted);
      if (it != partners_.end()) {
        *out = &it->second;
        return true;
      }
      return partners_.upper_bound(wanted) != partners_.end();   // lost, or still to come
    }
    auto it = partners_.upper_bound(stamp);
    if (it != partners_.begin()) {
      *out = &std::prev(it)->second;
      return true;
    }
    return has_last_ || !partners_.empty();
  }

  // Forget every item up to ``stamp`` and every partner older than it but the newest.
  void consume(std::int64_t stamp) {
    last_ = stamp;
    has_last_ = true;
    while (!pending_.empty() && pending_.front().stamp <= stamp) recycle(pending_.begin());
    if (partners_.empty()) return;
    const std::int64_t newest = std::prev(partners_.end())->first;
    for (auto it = partners_.begin(); it != partners_.end() && it->first < stamp;) {
      it = it->first == newest ? std::next(it) : partners_.erase(it);
    }
  }

  bool lockstep_;
  unsigned all_;
  bool has_partner_;
  std::vector<Entry> pending_;                 // sorted by stamp
  std::vector<Entry> spares_;
  std::map<std::int64_t, Partner> partners_;
  Frame current_{};
  Frame dropped_{};
  Partner partner_{};
  bool has_last_ = false;
  std::int64_t last_ = 0;
  long stale_ = 0;
};

}  // namespace biped

#pragma once
// `guff load --event-latency`: command -> frame latency. While the load runs, a probe of its own
// (one more stream, at the load's fps and format, whose interest is a sphere far from everything
// else) spawns a character there, sends it an event ("detect": idle -> alert), damage (-> shot)
// and a forced state (-> idle), and despawns it, over and over. For each command it records the
// steady clock just before the call and the steady clock at which the first frame showing its
// effect was read (the new character in a frame; the target state in the character's frame):
// timestamps the load client controls, so the figure is an upper bound of the server's own
// command -> frame time (it includes the request's way to the server). The next command waits
// for the effect (or a 2 s guard: the command counts as missed).
//
// Thread-safety: start() and finish() from one thread; the probe runs its commands on a thread of
// its own and reads frames on its subscription's thread.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "guff/client/subscription.h"

namespace guff::cli {

class EventProbe {
 public:
  // What one kind of command measured, in milliseconds.
  struct Kind {
    std::vector<double> ms;
    uint64_t missed = 0;
  };
  struct Result {
    Kind spawn, event, damage, state;
    std::string error;  // why the probe could not run (empty: it ran)
  };

  explicit EventProbe(const client::Connection& c) : c_(c) {}
  ~EventProbe();
  EventProbe(const EventProbe&) = delete;
  EventProbe& operator=(const EventProbe&) = delete;

  // Opens the probe's stream and starts the commands; false (and result().error) when the
  // server has no soldier type or the stream does not open.
  bool start(double fps, guff::v1::PoseFormat format);
  // Stops the commands (the probe's character is despawned first) and closes its stream.
  void finish();
  Result& result() { return result_; }

 private:
  void run();
  // Arms the wait for character `id` in state `state` (-1: for the character to appear), calls
  // `send` and waits for the effect; the latency into `kind` (or a miss). False when `send` fails.
  template <class Send>
  bool measure(Kind& kind, uint32_t id, int state, Send send);
  void on_frame(const guff::v1::Frame& f, const client::FrameMeta& m);

  const client::Connection& c_;
  std::unique_ptr<client::Subscription> sub_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  int alert_ = -1, shot_ = -1, idle_ = -1;  // the soldier's state indices
  uint32_t type_index_ = 0;
  std::mutex mu_;
  std::condition_variable cv_;
  std::map<uint32_t, int64_t> first_seen_;  // id -> steady ns of its first frame (the probe's characters only)
  uint32_t armed_id_ = 0;
  int armed_state_ = -1;
  int64_t seen_ns_ = 0;
  Result result_;
};

}  // namespace guff::cli

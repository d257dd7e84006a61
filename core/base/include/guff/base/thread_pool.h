#pragma once
// A small persistent pool: threads - 1 workers plus the caller. run() hands out task indices
// through an atomic counter (dynamic balance; results must not depend on which thread ran which
// task) and returns when every task is done. No allocation per run: jobs are a function pointer
// and a context pointer.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

namespace guff {

class ThreadPool {
 public:
  using TaskFn = void (*)(void* context, int task, int thread);
  using EachFn = void (*)(int thread, void* context);

  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }
  // Runs fn(context, task, thread) for task in [0, tasks) over every thread; thread 0 is the caller.
  void run(int tasks, TaskFn fn, void* context);
  // Runs fn(thread, context) exactly once on each thread.
  void run_each(EachFn fn, void* context);

 private:
  void work(int thread);
  void execute(int thread);
  void dispatch();

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  uint64_t generation_ = 0;
  int pending_ = 0;
  bool stop_ = false;
  TaskFn task_fn_ = nullptr;
  EachFn each_fn_ = nullptr;
  void* context_ = nullptr;
  int tasks_ = 0;
  std::atomic<int> next_{0};
};

}  // namespace guff

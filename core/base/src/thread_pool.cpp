#include "guff/base/thread_pool.h"

#include <algorithm>

#include "guff/base/assert.h"

namespace guff {
namespace {

// The pool whose task (or run_each function) this thread is running, if any. run() and
// run_each() from inside one of its own tasks would wait for workers that are busy running the
// caller: a deadlock, or a second job overwriting the first's fields. That is a broken contract,
// caught here.
thread_local const ThreadPool* t_running = nullptr;

struct Running {
  explicit Running(const ThreadPool* p) : previous(t_running) { t_running = p; }
  ~Running() { t_running = previous; }
  Running(const Running&) = delete;
  Running& operator=(const Running&) = delete;
  const ThreadPool* previous;
};

}  // namespace

ThreadPool::ThreadPool(int threads) {
  const int workers = std::clamp(threads, 1, 64) - 1;
  workers_.reserve(size_t(workers));
  for (int i = 0; i < workers; ++i) workers_.emplace_back([this, i] { work(i + 1); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void ThreadPool::execute(int thread) {
  const Running running(this);
  if (each_fn_ != nullptr) {
    each_fn_(thread, context_);
    return;
  }
  for (int task = next_.fetch_add(1, std::memory_order_relaxed); task < tasks_;
       task = next_.fetch_add(1, std::memory_order_relaxed))
    task_fn_(context_, task, thread);
}

void ThreadPool::work(int thread) {
  uint64_t seen = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
    }
    execute(thread);
    std::lock_guard<std::mutex> lock(mutex_);
    if (--pending_ == 0) done_.notify_one();
  }
}

void ThreadPool::dispatch() {
  if (!workers_.empty()) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      pending_ = static_cast<int>(workers_.size());
      ++generation_;
    }
    wake_.notify_all();
  }
  execute(0);
  if (!workers_.empty()) {
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [&] { return pending_ == 0; });
  }
}

void ThreadPool::run(int tasks, TaskFn fn, void* context) {
  if (tasks <= 0) return;
  GUFF_ASSERT(fn != nullptr);
  GUFF_ASSERT(t_running != this);  // not from inside one of this pool's own tasks
  task_fn_ = fn;
  each_fn_ = nullptr;
  context_ = context;
  tasks_ = tasks;
  next_.store(0, std::memory_order_relaxed);
  // A single task needs no worker.
  if (tasks == 1) {
    const Running running(this);
    fn(context, 0, 0);
    return;
  }
  dispatch();
}

void ThreadPool::run_each(EachFn fn, void* context) {
  GUFF_ASSERT(fn != nullptr);
  GUFF_ASSERT(t_running != this);  // not from inside one of this pool's own tasks
  each_fn_ = fn;
  task_fn_ = nullptr;
  context_ = context;
  dispatch();
  each_fn_ = nullptr;
}

}  // namespace guff

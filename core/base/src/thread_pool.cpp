#include "guff/base/thread_pool.h"

#include <algorithm>

namespace guff {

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
  task_fn_ = fn;
  each_fn_ = nullptr;
  context_ = context;
  tasks_ = tasks;
  next_.store(0, std::memory_order_relaxed);
  // A single task needs no worker.
  if (tasks == 1) {
    fn(context, 0, 0);
    return;
  }
  dispatch();
}

void ThreadPool::run_each(EachFn fn, void* context) {
  each_fn_ = fn;
  task_fn_ = nullptr;
  context_ = context;
  dispatch();
  each_fn_ = nullptr;
}

}  // namespace guff

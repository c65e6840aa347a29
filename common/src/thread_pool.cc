#include "v4d/thread_pool.h"

#include <atomic>
#include <cstdlib>
#include <string>

namespace v4d {

struct ThreadPool::Job {
  size_t n = 0;
  const std::function<void(size_t)>* body = nullptr;
  std::atomic<size_t> next{0};
};

namespace {
// Set inside a pool's body (a nested parallel_for runs serially rather than deadlock) and under
// SerialOnThisThread.
thread_local bool t_inside_pool_body = false;
}  // namespace

SerialOnThisThread::SerialOnThisThread() : was_(t_inside_pool_body) { t_inside_pool_body = true; }
SerialOnThisThread::~SerialOnThisThread() { t_inside_pool_body = was_; }

ThreadPool::ThreadPool(unsigned threads) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  workers_.reserve(threads - 1);
  for (unsigned i = 1; i < threads; ++i) workers_.emplace_back([this] { worker_loop(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (auto& w : workers_) w.join();
}

void ThreadPool::run_items(Job& job) {
  const bool was_inside = t_inside_pool_body;
  t_inside_pool_body = true;
  for (size_t i = job.next.fetch_add(1); i < job.n; i = job.next.fetch_add(1)) (*job.body)(i);
  t_inside_pool_body = was_inside;
}

void ThreadPool::worker_loop() {
  size_t seen = 0;
  std::unique_lock lock(mutex_);
  while (true) {
    wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
    if (stop_) return;
    seen = generation_;
    Job* job = job_;
    if (job == nullptr) continue;  // woke after the caller finished the job alone
    ++busy_;
    lock.unlock();
    run_items(*job);
    lock.lock();
    if (--busy_ == 0) done_.notify_all();
  }
}

void ThreadPool::parallel_for(size_t n, const std::function<void(size_t)>& body) {
  if (n == 0) return;
  std::unique_lock run_lock(run_mutex_, std::defer_lock);
  if (workers_.empty() || n == 1 || t_inside_pool_body || !run_lock.try_lock()) {
    for (size_t i = 0; i < n; ++i) body(i);
    return;
  }
  Job job;
  job.n = n;
  job.body = &body;
  {
    std::lock_guard lock(mutex_);
    job_ = &job;
    ++generation_;
  }
  wake_.notify_all();
  run_items(job);
  // Wait for every worker that picked the job up (busy_ is raised under the lock). A worker that
  // wakes later finds job_ cleared and goes back to sleep, so none touches `job` after we return.
  std::unique_lock lock(mutex_);
  done_.wait(lock, [&] { return busy_ == 0; });
  job_ = nullptr;
}

ThreadPool& default_thread_pool() {
  static ThreadPool pool([] {
    const char* env = std::getenv("V4D_THREADS");
    if (env != nullptr) {
      const long v = std::strtol(env, nullptr, 10);
      if (v >= 1 && v <= 1024) return static_cast<unsigned>(v);
    }
    return 0u;
  }());
  return pool;
}

}  // namespace v4d

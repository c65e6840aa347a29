// A small fixed thread pool with one primitive: parallel_for over an index range.
//
// Determinism: the pool only decides *which thread* runs index i, never what index i computes.
// A body that writes only to outputs owned by its index gives identical results for every thread
// count; reductions must combine per-index partial results in index order afterwards.
#ifndef V4D_THREAD_POOL_H_
#define V4D_THREAD_POOL_H_

#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace v4d {

class ThreadPool {
 public:
  // threads = total threads that work, the caller included (0 = one per hardware thread).
  explicit ThreadPool(unsigned threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  unsigned thread_count() const { return static_cast<unsigned>(workers_.size()) + 1; }

  // Runs body(i) for every i in [0, n), on the workers and the calling thread, and returns when
  // all are done. Calls from inside a body (nested) or from several threads at once run serially
  // on the calling thread instead of deadlocking. `body` must not throw.
  void parallel_for(size_t n, const std::function<void(size_t)>& body);

 private:
  struct Job;
  void worker_loop();
  static void run_items(Job& job);

  std::vector<std::thread> workers_;
  std::mutex run_mutex_;  // one parallel_for at a time
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  Job* job_ = nullptr;
  size_t generation_ = 0;
  unsigned busy_ = 0;
  bool stop_ = false;
};

// While one lives, every parallel_for called on this thread (of any pool) runs serially on it.
// For work that runs beside another thread's parallel_for: 4D playback decodes the next step
// while the current one renders, and a decode that took the pool first would leave the render's
// parallel_for to run serially on one thread for as long as it lasts. Results are unchanged
// (the pool only decides which thread runs each index).
class SerialOnThisThread {
 public:
  SerialOnThisThread();
  ~SerialOnThisThread();
  SerialOnThisThread(const SerialOnThisThread&) = delete;
  SerialOnThisThread& operator=(const SerialOnThisThread&) = delete;

 private:
  bool was_;
};

// The process-wide pool used by library code that is not handed one. Its size is fixed at first
// use: V4D_THREADS from the environment if set (≥ 1), otherwise one per hardware thread.
ThreadPool& default_thread_pool();

}  // namespace v4d

#endif  // V4D_THREAD_POOL_H_

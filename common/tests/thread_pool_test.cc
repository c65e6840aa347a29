#include "v4d/thread_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <numeric>
#include <set>
#include <thread>

namespace v4d {
namespace {

TEST(ThreadPool, runs_every_index_exactly_once_for_every_thread_count) {
  for (unsigned threads : {1u, 2u, 3u, 8u}) {
    ThreadPool pool(threads);
    EXPECT_EQ(pool.thread_count(), threads);
    for (size_t n : {size_t{0}, size_t{1}, size_t{7}, size_t{1000}}) {
      std::vector<std::atomic<int>> hits(n);
      pool.parallel_for(n, [&](size_t i) { hits[i].fetch_add(1); });
      for (size_t i = 0; i < n; ++i) ASSERT_EQ(hits[i].load(), 1) << threads << " threads, n " << n;
    }
  }
}

TEST(ThreadPool, given_per_index_outputs_expect_identical_results_whatever_the_thread_count) {
  auto run = [](unsigned threads) {
    ThreadPool pool(threads);
    std::vector<double> out(513);
    pool.parallel_for(out.size(), [&](size_t i) {
      double acc = 0;
      for (size_t k = 0; k <= i; ++k) acc += 1.0 / (1.0 + k);
      out[i] = acc;
    });
    return out;
  };
  const auto one = run(1);
  EXPECT_EQ(run(2), one);
  EXPECT_EQ(run(5), one);
}

TEST(ThreadPool, given_nested_call_expect_it_runs_inline_without_deadlock) {
  ThreadPool pool(2);
  std::atomic<int> total{0};
  pool.parallel_for(4, [&](size_t) { pool.parallel_for(10, [&](size_t) { total.fetch_add(1); }); });
  EXPECT_EQ(total.load(), 40);
}

TEST(ThreadPool, given_callers_on_several_threads_expect_all_work_done) {
  ThreadPool pool(2);
  std::atomic<int> total{0};
  std::vector<std::thread> callers;
  for (int c = 0; c < 4; ++c) {
    callers.emplace_back([&] {
      for (int round = 0; round < 50; ++round) {
        pool.parallel_for(16, [&](size_t) { total.fetch_add(1); });
      }
    });
  }
  for (auto& t : callers) t.join();
  EXPECT_EQ(total.load(), 4 * 50 * 16);
}

// A thread working beside another's parallel_for must not take the pool: under
// SerialOnThisThread its calls run on itself, and once the guard is gone they use the pool again.
TEST(ThreadPool, given_serial_guard_expect_calls_on_this_thread_only_while_it_lives) {
  ThreadPool pool(4);
  auto threads_used = [&](size_t n) {
    std::mutex m;
    std::set<std::thread::id> ids;
    pool.parallel_for(n, [&](size_t) {
      std::this_thread::sleep_for(std::chrono::microseconds(500));
      std::lock_guard lock(m);
      ids.insert(std::this_thread::get_id());
    });
    return ids;
  };
  {
    SerialOnThisThread serial;
    {
      SerialOnThisThread nested;
    }
    const auto ids = threads_used(64);
    EXPECT_EQ(ids, std::set<std::thread::id>{std::this_thread::get_id()}) << "a nested guard's end keeps the outer one";
  }
  EXPECT_GT(threads_used(64).size(), 1u);
}

TEST(ThreadPool, default_pool_has_at_least_one_thread) {
  EXPECT_GE(default_thread_pool().thread_count(), 1u);
}

}  // namespace
}  // namespace v4d

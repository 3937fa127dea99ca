// The shared pool: every task runs once, worker ids stay below the threads asked for, a region
// inside a region runs inline on its caller, and two regions started at once both complete.
#include "damprig/common/thread_pool.hpp"

#include <atomic>
#include <set>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

using damprig::ThreadPool;

TEST_CASE("thread pool: each task once, worker ids within the threads asked for", "[pool]") {
  ThreadPool pool(3);
  REQUIRE(pool.size() == 3);
  for (std::size_t threads : {0u, 1u, 2u, 3u, 8u}) {
    INFO("threads " << threads);
    std::vector<int> hits(1000, 0);
    std::vector<std::size_t> worker_of(1000, 99);
    pool.run(hits.size(), threads, [&](std::size_t worker, std::size_t i) {
      ++hits[i];
      worker_of[i] = worker;
    });
    const std::size_t limit = threads == 0 ? 3 : std::min<std::size_t>(threads, 3);
    bool once = true, ids = true;
    for (std::size_t i = 0; i < hits.size(); ++i) {
      once &= hits[i] == 1;
      ids &= worker_of[i] < limit;
    }
    CHECK(once);
    CHECK(ids);
  }
  // Many short regions back to back (a DEM step each).
  std::atomic<long> sum{0};
  for (int r = 0; r < 2000; ++r) {
    pool.run(6, 0, [&](std::size_t, std::size_t i) { sum += static_cast<long>(i); });
  }
  CHECK(sum == 2000L * 15);
}

TEST_CASE("thread pool: nested regions run inline, concurrent ones both finish", "[pool]") {
  ThreadPool pool(2);
  std::vector<int> inner_worker(16, -1);
  std::atomic<int> nested_inline{0};
  pool.run(4, 0, [&](std::size_t, std::size_t i) {
    CHECK(ThreadPool::in_region());
    pool.run(4, 0, [&](std::size_t w, std::size_t j) {
      inner_worker[4 * i + j] = static_cast<int>(w);
      if (w == 0) ++nested_inline;
    });
  });
  CHECK(nested_inline == 16);  // every nested task on its caller's thread (worker 0)
  CHECK(!ThreadPool::in_region());

  std::atomic<int> done{0};
  auto region = [&] {
    for (int r = 0; r < 200; ++r) pool.run(10, 0, [&](std::size_t, std::size_t) { ++done; });
  };
  std::thread a(region), b(region);
  a.join();
  b.join();
  CHECK(done == 2 * 200 * 10);
}

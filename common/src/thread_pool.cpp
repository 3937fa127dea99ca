#include "damprig/common/thread_pool.hpp"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <memory>

namespace damprig {
namespace {

thread_local bool t_in_region = false;
thread_local double t_delegated_cpu_s = 0.0;

double thread_cpu_now() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::mutex g_shared_mutex;
std::unique_ptr<ThreadPool> g_shared;
std::size_t g_shared_threads = 0;

std::size_t resolve(std::size_t threads) {
  if (threads > 0) return threads;
  // Test drivers that run several processes at once (ctest -j) give each one thread.
  if (const char* e = std::getenv("DAMPRIG_THREADS"); e != nullptr && *e != '\0') {
    const long n = std::strtol(e, nullptr, 10);
    if (n > 0) return static_cast<std::size_t>(n);
  }
  return std::max(1u, std::thread::hardware_concurrency());
}

// Waits spin this long before sleeping: back-to-back regions (a DEM step every few hundred
// microseconds) then skip a condition variable's wake-up latency, and a core shared with
// another process is given up soon.
constexpr auto kSpin = std::chrono::microseconds(20);

inline void cpu_relax() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

// Spins until pred() or kSpin has passed; returns pred().
template <class Pred>
bool spin_until(Pred pred) noexcept {
  const auto until = std::chrono::steady_clock::now() + kSpin;
  while (!pred()) {
    for (int k = 0; k < 64; ++k) cpu_relax();
    if (std::chrono::steady_clock::now() > until) return pred();
  }
  return true;
}

}  // namespace

ThreadPool& ThreadPool::shared() {
  std::lock_guard lock(g_shared_mutex);
  if (!g_shared) g_shared = std::make_unique<ThreadPool>(resolve(g_shared_threads));
  return *g_shared;
}

void ThreadPool::set_threads(std::size_t threads) noexcept {
  std::lock_guard lock(g_shared_mutex);
  g_shared_threads = threads;
  if (!g_shared || g_shared->size() == resolve(threads)) return;
  std::unique_lock region(g_shared->region_mutex_, std::try_to_lock);
  if (!region.owns_lock()) return;  // a region is running: the count applies to a new pool later
  std::unique_ptr<ThreadPool> old = std::move(g_shared);
  try {
    g_shared = std::make_unique<ThreadPool>(resolve(threads));
  } catch (...) {
    g_shared = std::move(old);
    return;
  }
  region.unlock();
}

bool ThreadPool::in_region() noexcept { return t_in_region; }

double ThreadPool::delegated_cpu_seconds() noexcept { return t_delegated_cpu_s; }

ThreadPool::ThreadPool(std::size_t threads) {
  const std::size_t extra = threads > 1 ? threads - 1 : 0;
  for (std::size_t w = 1; w <= extra; ++w) {
    try {
      workers_.emplace_back([this, w] { worker_loop(w); });
    } catch (...) {
      break;  // fewer threads than asked: the regions still complete
    }
  }
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
    generation_.fetch_add(1);
  }
  wake_.notify_all();
  for (auto& t : workers_) t.join();
}

void ThreadPool::work(Region& r, std::size_t worker) noexcept {
  const bool outer = t_in_region;
  t_in_region = true;
  for (std::size_t i = r.next.fetch_add(1); i < r.n; i = r.next.fetch_add(1)) {
    r.call(r.ctx, worker, i);
    r.unfinished.fetch_sub(1);
  }
  t_in_region = outer;
}

void ThreadPool::worker_loop(std::size_t worker) noexcept {
  std::uint64_t seen = 0;
  while (true) {
    spin_until([&] { return generation_.load() != seen; });
    Region* r = nullptr;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || generation_.load() != seen; });
      if (stop_) return;
      seen = generation_.load();
      // Join only the region now published, and only if this worker is one it asked for.
      if (region_ != nullptr && worker <= region_->workers) {
        r = region_;
        ++inside_;
      }
    }
    if (r == nullptr) continue;
    const double c0 = thread_cpu_now();
    work(*r, worker);
    const double used = thread_cpu_now() - c0;
    std::lock_guard lock(mutex_);
    r->helper_cpu_s += used;
    if (--inside_ == 0) done_.notify_all();
  }
}

void ThreadPool::run_erased(std::size_t n, std::size_t max_threads, Call call, void* ctx) noexcept {
  const std::size_t threads = std::min({max_threads == 0 ? size() : max_threads, size(), n});
  std::unique_lock region(region_mutex_, std::defer_lock);
  if (threads <= 1 || t_in_region || !region.try_lock()) {
    const bool outer = t_in_region;
    t_in_region = true;
    for (std::size_t i = 0; i < n; ++i) call(ctx, 0, i);
    t_in_region = outer;
    return;
  }
  Region r;
  r.call = call;
  r.ctx = ctx;
  r.n = n;
  r.workers = threads - 1;
  r.unfinished.store(n);
  {
    std::lock_guard lock(mutex_);
    region_ = &r;
    generation_.fetch_add(1);
  }
  wake_.notify_all();
  work(r, 0);
  // The caller's share is done; the tasks still running elsewhere finish, then every worker
  // that joined leaves before the region (on this stack) goes.
  spin_until([&] { return r.unfinished.load() == 0; });
  std::unique_lock lock(mutex_);
  region_ = nullptr;
  done_.wait(lock, [&] { return inside_ == 0; });
  t_delegated_cpu_s += r.helper_cpu_s;
}

}  // namespace damprig

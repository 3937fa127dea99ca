#pragma once
// One process-wide pool of worker threads, shared by every parallel part of damprig (the
// DEM's holes, a calibration's model runs). A parallel region started from inside another
// (a calibration run whose DEM steps its holes) runs on the thread that started it, in task
// order, so nesting never puts more threads to work than the pool has. Results never depend
// on the thread count: each task writes only its own outputs, and callers combine them in
// task order.
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

namespace damprig {

class ThreadPool {
 public:
  /// The process-wide pool, created on first use with set_threads()'s count (default: the
  /// environment's DAMPRIG_THREADS if set, else all hardware threads).
  static ThreadPool& shared();
  /// Threads the shared pool uses, the calling one included; 0 = all hardware threads. Meant
  /// for a program's start (`--threads`): the pool is rebuilt if it exists and is idle, so no
  /// reference from shared() may be held across the call. Never throws; a count it cannot
  /// start threads for runs with fewer.
  static void set_threads(std::size_t threads) noexcept;

  explicit ThreadPool(std::size_t threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  /// Threads of this pool, the caller included (>= 1).
  std::size_t size() const noexcept { return workers_.size() + 1; }

  /// Runs task(worker, i) for every i in [0, n) on at most `max_threads` threads (0 = the
  /// pool's size), the calling one included, and returns when all have finished. `worker`
  /// is in [0, threads used) and no two tasks run on one worker at once (per-worker scratch
  /// is safe). Inside another region, with one thread, or while the pool is busy with a
  /// region of another thread, the tasks run here in order. A task must not throw (wrap it):
  /// kernels return statuses.
  template <class Task>
  void run(std::size_t n, std::size_t max_threads, Task&& task) noexcept {
    auto call = [](void* ctx, std::size_t worker, std::size_t i) noexcept {
      (*static_cast<Task*>(ctx))(worker, i);
    };
    run_erased(n, max_threads, call, &task);
  }

  /// True on a thread that is running a task of a region (nested regions run inline).
  static bool in_region() noexcept;

  /// CPU seconds the pool's workers have spent on regions started by the calling thread, so
  /// that a run's CPU cost (its thread's CPU time plus this) stays whole when its work is
  /// spread over the pool.
  static double delegated_cpu_seconds() noexcept;

 private:
  using Call = void (*)(void*, std::size_t, std::size_t) noexcept;
  // One region, on the stack of the thread that runs it; workers join it under mutex_ and
  // the caller returns only after every worker that joined has left.
  struct Region {
    Call call = nullptr;
    void* ctx = nullptr;
    std::size_t n = 0;
    std::size_t workers = 0;  // worker ids 1..workers take part
    std::atomic<std::size_t> next{0};
    std::atomic<std::size_t> unfinished{0};
    double helper_cpu_s = 0.0;  // workers' CPU time in this region, guarded by mutex_
  };
  void run_erased(std::size_t n, std::size_t max_threads, Call call, void* ctx) noexcept;
  void worker_loop(std::size_t worker) noexcept;
  static void work(Region& r, std::size_t worker) noexcept;

  std::vector<std::thread> workers_;
  std::mutex region_mutex_;  // one region at a time; others run inline
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  Region* region_ = nullptr;    // guarded by mutex_
  std::size_t inside_ = 0;      // workers in region_, guarded by mutex_
  std::atomic<std::uint64_t> generation_{0};
  bool stop_ = false;
};

}  // namespace damprig

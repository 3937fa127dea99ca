#include "damprig/calibration/evaluator.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"

namespace damprig::calibration {

EvaluationRecord run_task(const Simulator& sim, const std::vector<std::string>& names,
                          const EvaluationTask& task, const std::string& worker) {
  EvaluationRecord r;
  r.id = task.id;
  r.theta = task.theta;
  r.seed = task.seed;
  r.worker = worker;
  ParameterValues values;
  for (std::size_t k = 0; k < names.size(); ++k) values.emplace_back(names[k], task.theta[k]);
  const auto t0 = std::chrono::steady_clock::now();
  Evaluation e = sim.evaluate(values, task.seed);
  if (e.status.ok()) {
    r.features = std::move(e.features);
    for (double f : r.features) {
      if (!std::isfinite(f)) {
        r.ok = false;
        r.error = "non-finite feature";
      }
    }
  } else {
    r.ok = false;
    r.error = e.status.message();
  }
  r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

namespace {

class ThreadPoolEvaluator final : public BatchEvaluator {
 public:
  ThreadPoolEvaluator(const Simulator& sim, std::vector<std::string> names, int threads)
      : sim_(sim), names_(std::move(names)), threads_(std::max(1, threads)) {}

  void run(const std::vector<EvaluationTask>& tasks,
           const std::function<void(EvaluationRecord)>& on_done) override {
    std::atomic<std::size_t> next{0};
    std::mutex done_mutex;
    std::exception_ptr failure;
    auto work = [&](int index) {
      const std::string worker = fmt::format("thread {}", index);
      for (;;) {
        const std::size_t i = next.fetch_add(1);
        if (i >= tasks.size()) return;
        try {
          auto record = run_task(sim_, names_, tasks[i], worker);
          std::lock_guard lock(done_mutex);
          if (!failure) on_done(std::move(record));
        } catch (...) {
          std::lock_guard lock(done_mutex);
          if (!failure) failure = std::current_exception();
          next.store(tasks.size());
        }
      }
    };
    const int n =
        static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(threads_), tasks.size()));
    std::vector<std::thread> pool;
    for (int t = 1; t < n; ++t) pool.emplace_back(work, t);
    work(0);
    for (auto& t : pool) t.join();
    if (failure) std::rethrow_exception(failure);
  }
  int concurrency() const noexcept override { return threads_; }
  std::string describe() const override { return fmt::format("threads: {}", threads_); }

 private:
  const Simulator& sim_;
  std::vector<std::string> names_;
  int threads_;
};

}  // namespace

std::unique_ptr<BatchEvaluator> make_thread_pool_evaluator(const Simulator& sim,
                                                           std::vector<std::string> names,
                                                           int threads) {
  return std::make_unique<ThreadPoolEvaluator>(sim, std::move(names), threads);
}

}  // namespace damprig::calibration

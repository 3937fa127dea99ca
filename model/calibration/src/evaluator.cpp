#include "damprig/calibration/evaluator.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>

#include <fmt/format.h>

#include "damprig/common/thread_pool.hpp"

#include "damprig/common/errors.hpp"

namespace damprig::calibration {

EvaluationRecord run_task(const Simulator& sim, const std::vector<std::string>& names,
                          const EvaluationTask& task, const std::string& worker) {
  EvaluationRecord r;
  r.id = task.id;
  r.theta = task.theta;
  r.seed = task.seed;
  r.worker = worker;
  r.level = task.level;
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
  ThreadPoolEvaluator(std::vector<const Simulator*> levels, std::vector<std::string> names,
                      int threads)
      : levels_(std::move(levels)), names_(std::move(names)), threads_(std::max(1, threads)) {}

  void run(const std::vector<EvaluationTask>& tasks,
           const std::function<void(EvaluationRecord)>& on_done) override {
    // On the shared pool: a model run that steps its DEM holes in parallel runs them inline
    // here, so the evaluations and the holes never add up to more threads than the pool has.
    std::mutex done_mutex;
    std::exception_ptr failure;
    std::atomic<bool> failed{false};
    ThreadPool::shared().run(
        tasks.size(), static_cast<std::size_t>(threads_), [&](std::size_t worker, std::size_t i) {
          if (failed.load()) return;  // the batch is lost: start nothing more
          try {
            const auto& t = tasks[i];
            DAMPRIG_CHECK(t.level >= 0 && static_cast<std::size_t>(t.level) < levels_.size(),
                          "a task's level is one of the evaluator's");
            auto record = run_task(*levels_[static_cast<std::size_t>(t.level)], names_, t,
                                   fmt::format("thread {}", worker));
            std::lock_guard lock(done_mutex);
            if (!failure) on_done(std::move(record));
          } catch (...) {
            std::lock_guard lock(done_mutex);
            if (!failure) failure = std::current_exception();
            failed.store(true);
          }
        });
    if (failure) std::rethrow_exception(failure);
  }
  int concurrency() const noexcept override { return threads_; }
  std::string describe() const override { return fmt::format("threads: {}", threads_); }

 private:
  std::vector<const Simulator*> levels_;
  std::vector<std::string> names_;
  int threads_;
};

}  // namespace

std::unique_ptr<BatchEvaluator> make_thread_pool_evaluator(const Simulator& sim,
                                                           std::vector<std::string> names,
                                                           int threads) {
  return std::make_unique<ThreadPoolEvaluator>(std::vector<const Simulator*>{&sim},
                                               std::move(names), threads);
}

std::unique_ptr<BatchEvaluator> make_thread_pool_evaluator(std::vector<const Simulator*> levels,
                                                           std::vector<std::string> names,
                                                           int threads) {
  return std::make_unique<ThreadPoolEvaluator>(std::move(levels), std::move(names), threads);
}

}  // namespace damprig::calibration

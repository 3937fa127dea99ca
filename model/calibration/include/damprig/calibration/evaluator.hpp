#pragma once
// Where model runs happen. The search hands a batch of independent tasks to an evaluator and
// receives each record as soon as it finishes. Results never depend on where or in which
// order a task ran: each task carries its own seed and the search orders results by id.
// Two evaluators: a thread pool on one machine, and (when built with MPI) ranks of an
// `mpirun` job, rank 0 searching and the other ranks evaluating.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "damprig/calibration/evaluation_log.hpp"
#include "damprig/calibration/simulator.hpp"

namespace damprig::calibration {

/// One model run to do.
struct EvaluationTask {
  std::int64_t id = 0;
  std::vector<double> theta;  ///< physical values in the order of the parameter names
  std::uint64_t seed = 0;
  int level = 0;  ///< which of the evaluator's simulators runs it (0 cheap, 1 expensive)
};

/// Runs tasks. on_done is called once per task, never concurrently, from any thread.
class BatchEvaluator {
 public:
  virtual ~BatchEvaluator() = default;
  virtual void run(const std::vector<EvaluationTask>& tasks,
                   const std::function<void(EvaluationRecord)>& on_done) = 0;
  /// Number of runs that can proceed at once.
  virtual int concurrency() const noexcept = 0;
  /// "threads: 4", "mpi: 3 ranks"
  virtual std::string describe() const = 0;
};

/// Runs one task on `sim`: times it and turns a SimulationError (or non-finite output) into a
/// failed record. Other exceptions (ConfigError: a parameter the simulator cannot set)
/// propagate, since every other run would fail the same way.
EvaluationRecord run_task(const Simulator& sim, const std::vector<std::string>& names,
                          const EvaluationTask& task, const std::string& worker);

/// A pool of `threads` workers (>= 1) evaluating `sim`; the calling thread waits.
std::unique_ptr<BatchEvaluator> make_thread_pool_evaluator(const Simulator& sim,
                                                           std::vector<std::string> names,
                                                           int threads);
/// The same over the levels of a two-level calibration: task.level picks the simulator.
std::unique_ptr<BatchEvaluator> make_thread_pool_evaluator(std::vector<const Simulator*> levels,
                                                           std::vector<std::string> names,
                                                           int threads);

/// MPI session of the process. Everything below is a no-op (rank 0 of 1) unless damprig
/// was built with MPI and started under mpirun.
struct MpiSession {
  bool available = false;  ///< built with MPI and running under more than one rank
  int rank = 0;
  int size = 1;
};
/// Initialises MPI if it was built in and the process was started by an MPI launcher
/// (OMPI_COMM_WORLD_SIZE or PMI_SIZE in the environment); otherwise returns rank 0 of 1.
MpiSession mpi_init(int* argc, char*** argv);
/// Finalises MPI if mpi_init started it.
void mpi_finalize();
/// Rank 0's evaluator over ranks 1..size-1. Precondition: session.available, rank 0.
std::unique_ptr<BatchEvaluator> make_mpi_evaluator(const MpiSession& session);
/// Loop of ranks >= 1: receive tasks from rank 0, run them on `sim`, send the records,
/// until rank 0 says stop. Throws what run_task() propagates (after telling rank 0).
void mpi_worker_loop(const Simulator& sim, const std::vector<std::string>& names);
/// The same with one simulator per level (task.level picks it).
void mpi_worker_loop(const std::vector<const Simulator*>& levels,
                     const std::vector<std::string>& names);
/// Rank 0: tells every worker to leave mpi_worker_loop. Idempotent.
void mpi_stop_workers(const MpiSession& session);

/// Stops the workers and finalizes MPI when a command's scope ends, however it ends (an
/// exception included), so no rank is left waiting.
class MpiScope {
 public:
  explicit MpiScope(const MpiSession& session) : session_(session) {}
  ~MpiScope() {
    mpi_stop_workers(session_);
    mpi_finalize();
  }
  MpiScope(const MpiScope&) = delete;
  MpiScope& operator=(const MpiScope&) = delete;

 private:
  const MpiSession& session_;
};

}  // namespace damprig::calibration

// MPI transport: rank 0 runs the search and hands tasks to ranks 1..N-1 one at a time
// (dynamic scheduling, so slow runs do not hold up a static share). Messages are JSON text:
// small next to a model run, and the same encoding as the evaluation log.
#include <mpi.h>

#include <cstdlib>
#include <deque>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "damprig/calibration/evaluator.hpp"
#include "damprig/common/errors.hpp"

namespace damprig::calibration {
namespace {

constexpr int kTagTask = 1;
constexpr int kTagResult = 2;
constexpr int kTagStop = 3;
bool g_started = false;
bool g_stopped = false;

void send_text(const std::string& s, int dest, int tag) {
  MPI_Send(s.data(), static_cast<int>(s.size()), MPI_CHAR, dest, tag, MPI_COMM_WORLD);
}

std::string recv_text(int source, int tag, MPI_Status* status) {
  MPI_Status probe;
  MPI_Probe(source, tag, MPI_COMM_WORLD, &probe);
  int count = 0;
  MPI_Get_count(&probe, MPI_CHAR, &count);
  std::string s(static_cast<std::size_t>(count), '\0');
  MPI_Recv(s.data(), count, MPI_CHAR, probe.MPI_SOURCE, probe.MPI_TAG, MPI_COMM_WORLD, status);
  return s;
}

class MpiEvaluator final : public BatchEvaluator {
 public:
  explicit MpiEvaluator(int size) : workers_(size - 1) {}

  void run(const std::vector<EvaluationTask>& tasks,
           const std::function<void(EvaluationRecord)>& on_done) override {
    std::size_t next = 0;
    int busy = 0;
    auto dispatch = [&](int rank) {
      const auto& t = tasks[next++];
      send_text(nlohmann::json{{"id", t.id}, {"theta", t.theta}, {"seed", t.seed},
                               {"level", t.level}}
                    .dump(),
                rank, kTagTask);
      ++busy;
    };
    for (int rank = 1; rank <= workers_ && next < tasks.size(); ++rank) dispatch(rank);
    std::string fatal;
    while (busy > 0) {
      MPI_Status status;
      const std::string text = recv_text(MPI_ANY_SOURCE, kTagResult, &status);
      --busy;
      const auto j = nlohmann::json::parse(text);
      if (j.contains("fatal")) {
        fatal = j["fatal"].get<std::string>();
        next = tasks.size();  // drain: no new work, collect what is in flight
        continue;
      }
      if (fatal.empty()) on_done(record_from_json_line(text));
      if (next < tasks.size()) dispatch(status.MPI_SOURCE);
    }
    if (!fatal.empty()) throw ConfigError(fmt::format("a worker rank stopped: {}", fatal));
  }
  int concurrency() const noexcept override { return workers_; }
  std::string describe() const override { return fmt::format("mpi: {} worker ranks", workers_); }

 private:
  int workers_;
};

}  // namespace

MpiSession mpi_init(int* argc, char*** argv) {
  // Only start MPI under a launcher: a plain `damprig` run must not need an MPI runtime.
  if (!std::getenv("OMPI_COMM_WORLD_SIZE") && !std::getenv("PMI_SIZE")) return {};
  MPI_Init(argc, argv);
  g_started = true;
  MpiSession s;
  MPI_Comm_rank(MPI_COMM_WORLD, &s.rank);
  MPI_Comm_size(MPI_COMM_WORLD, &s.size);
  s.available = s.size > 1;
  return s;
}

void mpi_finalize() {
  if (g_started) {
    MPI_Finalize();
    g_started = false;
  }
}

std::unique_ptr<BatchEvaluator> make_mpi_evaluator(const MpiSession& session) {
  DAMPRIG_CHECK(session.available && session.rank == 0, "make_mpi_evaluator needs rank 0 of > 1");
  return std::make_unique<MpiEvaluator>(session.size);
}

void mpi_worker_loop(const Simulator& sim, const std::vector<std::string>& names) {
  mpi_worker_loop(std::vector<const Simulator*>{&sim}, names);
}

void mpi_worker_loop(const std::vector<const Simulator*>& levels,
                     const std::vector<std::string>& names) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  const std::string worker = fmt::format("rank {}", rank);
  for (;;) {
    MPI_Status probe;
    MPI_Probe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &probe);
    if (probe.MPI_TAG == kTagStop) {
      MPI_Recv(nullptr, 0, MPI_CHAR, 0, kTagStop, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      return;
    }
    MPI_Status status;
    const auto j = nlohmann::json::parse(recv_text(0, kTagTask, &status));
    EvaluationTask t{j.at("id").get<std::int64_t>(), j.at("theta").get<std::vector<double>>(),
                     j.at("seed").get<std::uint64_t>(), j.value("level", 0)};
    try {
      if (t.level < 0 || static_cast<std::size_t>(t.level) >= levels.size())
        throw ConfigError(fmt::format("task {} asks for level {} of {}", t.id, t.level,
                                      levels.size()));
      send_text(record_to_json_line(
                    run_task(*levels[static_cast<std::size_t>(t.level)], names, t, worker)),
                0, kTagResult);
    } catch (const std::exception& e) {
      send_text(nlohmann::json{{"fatal", e.what()}}.dump(), 0, kTagResult);
    }
  }
}

void mpi_stop_workers(const MpiSession& session) {
  if (!session.available || session.rank != 0 || g_stopped) return;
  for (int r = 1; r < session.size; ++r) {
    MPI_Send(nullptr, 0, MPI_CHAR, r, kTagStop, MPI_COMM_WORLD);
  }
  g_stopped = true;
}

}  // namespace damprig::calibration

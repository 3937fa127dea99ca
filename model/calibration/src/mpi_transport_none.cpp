// Built without MPI: a single process is rank 0 of 1 and never has workers.
#include "damprig/calibration/evaluator.hpp"
#include "damprig/common/errors.hpp"

namespace damprig::calibration {

MpiSession mpi_init(int*, char***) { return {}; }
void mpi_finalize() {}
std::unique_ptr<BatchEvaluator> make_mpi_evaluator(const MpiSession&) {
  DAMPRIG_CHECK(false, "make_mpi_evaluator called in a build without MPI");
  return nullptr;
}
void mpi_worker_loop(const Simulator&, const std::vector<std::string>&) {
  DAMPRIG_CHECK(false, "mpi_worker_loop called in a build without MPI");
}
void mpi_worker_loop(const std::vector<const Simulator*>&, const std::vector<std::string>&) {
  DAMPRIG_CHECK(false, "mpi_worker_loop called in a build without MPI");
}
void mpi_stop_workers(const MpiSession&) {}

}  // namespace damprig::calibration

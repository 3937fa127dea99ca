// The shared thread pool: the cost of one hand-off (a region of six empty tasks, as a DEM step
// of the Chung gear's six holes hands out), and the DEM's holes on 1 and 2 threads of it.
//
//   thread_bench <damper.toml> [--steps N] [--repeats R]
//
// Runs alternate between the thread counts, so a neighbour's load falls on both; prints one
// JSON object per run and one with the medians and their ratio.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "damprig/common/thread_pool.hpp"
#include "damprig/damper/dem_damper_model.hpp"
#include "damprig/damper/dem_simulation.hpp"

using namespace damprig;
using namespace damprig::damper;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Wall seconds per region of `tasks` empty tasks on `threads` threads.
double handoff_s(std::size_t threads, std::size_t tasks, int regions) {
  volatile std::size_t sink = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < regions; ++r) {
    ThreadPool::shared().run(tasks, threads, [&](std::size_t, std::size_t i) { sink = sink + i; });
  }
  return seconds_since(t0) / regions;
}

template <int D>
double dem_s(const DamperModel& m, const DemDriveSpec& drive, int steps, std::size_t threads) {
  DemState<D> s(m);
  dem_initialize(m, s, drive_motion(drive, 0.0), threads);
  const double h = m.dt();
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 1; k <= steps; ++k) dem_step(m, s, drive_motion(drive, k * h), h, threads);
  return seconds_since(t0);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: thread_bench <damper.toml> [--steps N] [--repeats R]\n");
    return 2;
  }
  int steps = 2000, repeats = 3;
  for (int i = 2; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--steps") == 0) steps = std::stoi(argv[i + 1]);
    if (std::strcmp(argv[i], "--repeats") == 0) repeats = std::stoi(argv[i + 1]);
  }
  ThreadPool::set_threads(2);
  for (std::size_t t : {1u, 2u}) {
    std::vector<double> v;
    for (int r = 0; r < repeats; ++r) v.push_back(handoff_s(t, 6, 20000));
    fmt::print("{{\"what\": \"handoff\", \"threads\": {}, \"tasks\": 6, \"median_us\": {:.3f}}}\n",
               t, 1e6 * median(v));
  }
  const auto scene = load_damper_scene(argv[1]);
  const DamperModel m = compile(scene.damper);
  std::vector<double> one, two;
  for (int r = 0; r < repeats; ++r) {
    for (std::size_t t : {1u, 2u}) {
      const double w = m.dimension() == 3 ? dem_s<3>(m, scene.drive, steps, t)
                                          : dem_s<2>(m, scene.drive, steps, t);
      (t == 1 ? one : two).push_back(w);
      fmt::print("{{\"what\": \"dem\", \"threads\": {}, \"holes\": {}, \"beads\": {}, "
                 "\"steps\": {}, \"wall_s\": {:.4f}, \"us_per_step\": {:.2f}}}\n",
                 t, m.cavities().size(), m.bead_count(), steps, w, 1e6 * w / steps);
    }
  }
  fmt::print("{{\"what\": \"dem_medians\", \"wall_1_s\": {:.4f}, \"wall_2_s\": {:.4f}, "
             "\"speedup\": {:.3f}}}\n",
             median(one), median(two), median(one) / median(two));
  return 0;
}

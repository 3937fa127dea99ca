#pragma once
// Space-filling designs on the unit hypercube and the seeded random numbers behind them.
// All randomness of a calibration comes from Rng streams (common/random.hpp) keyed by explicit
// seeds, so a run is reproducible on any machine and any thread count.
#include <cstdint>
#include <vector>

#include "damprig/common/random.hpp"

namespace damprig::calibration {

using damprig::derive_seed;
using damprig::Rng;

/// Maximin Latin hypercube: n points in [0, 1]^d, each coordinate stratified into n equal bins
/// (one point per bin, jittered inside it); of `candidates` random hypercubes the one with the
/// largest smallest pairwise distance is kept. Points are row-major: point i is
/// [i * d, (i + 1) * d). Precondition: n >= 1, d >= 1.
std::vector<double> latin_hypercube(int n, int d, std::uint64_t seed, int candidates = 32);

}  // namespace damprig::calibration

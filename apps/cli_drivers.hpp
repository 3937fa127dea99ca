#pragma once
#include "damprig/common/driver.hpp"

namespace damprig::cli {
/// Every driver this program has: the acquisition library's and the simulated rig.
const DriverRegistry& driver_registry();
}  // namespace damprig::cli

#include "cli_drivers.hpp"

#include "damprig/acquisition/drivers.hpp"
#include "damprig/simulated_rig/rig_driver.hpp"

namespace damprig::cli {

const DriverRegistry& driver_registry() {
  static const DriverRegistry registry = [] {
    DriverRegistry r;
    acquisition::register_acquisition_drivers(r);
    simulated_rig::register_rig_driver(r);
    return r;
  }();
  return registry;
}

}  // namespace damprig::cli

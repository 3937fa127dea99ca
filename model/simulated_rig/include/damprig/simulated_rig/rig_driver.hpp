#pragma once
// rig://SCENE.toml: the simulated test rig as an acquisition driver, so `damprig record` and
// its campaign protocol run against the model with no hardware. The driver streams the
// scene's housing acceleration block by block (the gear model and, for damper.kind =
// "particles", the coupled damper advance only as far as the recorder has read), in real
// time or as fast as the model runs, with the trial-to-trial scatter of a real bench.
//
// URI: rig://PATH/TO/SCENE.toml?key=value&...   (the path is relative to the working directory)
//   rpm=R           constant input speed, rev/min (replaces the scene's profile)
//   load_n_m=T      brake torque on the output shaft, N m (replaces power_w)
//   damper=K        damper.kind: none | equivalent_mass | particles
//   level=L         particle-damper level (none ... dem3d, or auto)
//   trial=N         trial number for the metadata (default 1)
//   seed=S          seeds sensor noise, bead packing and operating-point jitter (default trial)
//   jitter=J        relative standard deviation of the input speed between trials (0.002)
//   load_jitter=J   relative standard deviation of the load between trials (0.01)
//   duration_s=D    the stream ends after D recorded seconds (default: until stopped)
//   paced=1         deliver samples at the real rate (default 0: as fast as the model runs)
//   block=N         frames per read (default 512)
//   set=K=V;K=V     any other scene key, as with `damprig simulate --set`
#include <memory>

#include "damprig/common/driver.hpp"

namespace damprig::simulated_rig {

/// Opens the driver for a rig:// URI: loads, overrides and compiles the scene (the selector
/// runs here, before start()). Throws ConfigError naming the URI, the scene file and key.
std::unique_ptr<Driver> open_rig_driver(const Uri& uri);

/// Registers the "rig" scheme.
void register_rig_driver(DriverRegistry& registry);

}  // namespace damprig::simulated_rig

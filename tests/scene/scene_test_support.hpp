#pragma once
// Fixtures shared by the scene suites.
#include "damprig/gear/scene_spec.hpp"
#include "test_support.hpp"

namespace damprig::scene::test_support {

/// The Chung scene at `rpm`, short, with four 5 mm steel beads per driven-gear hole (the
/// sweep's damper file with a bead count instead of its fill) written to `dir`.
gear::SceneSpec light_scene(const damprig::test::TempDir& dir, double rpm = 600.0);

}  // namespace damprig::scene::test_support

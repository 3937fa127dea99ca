#pragma once
// Extension point for loads applied to a gear body by something the gear model does not
// own: the particle damper (DEM) in the cavities, or a reduced damper model. The gear model
// asks for the wrench at every derivative evaluation and tells the load when a step has
// been accepted, so a load with its own state (particles) can advance it on the same clock.
namespace damprig::gear {

/// Which gear body a load acts on.
enum class Body { kPinion, kGear };

/// Rigid-body motion of a gear body in the lab frame (X horizontal, Y vertical).
struct BodyKinematics {
  double angle = 0;       ///< rad, positive in the body's running sense
  double rate = 0;        ///< rad/s
  double x = 0, y = 0;    ///< centre displacement from its nominal position, m
  double vx = 0, vy = 0;  ///< m/s
  /// Accelerations (rad/s^2, m/s^2): filled for commit() from the accepted step's end;
  /// zero in wrench(), where they are not known before the forces are.
  double accel = 0, ax = 0, ay = 0;
};

/// Force through the body centre and torque about its axis, lab frame.
struct BodyWrench {
  double fx = 0, fy = 0;  ///< N
  double torque = 0;      ///< N m, positive in the body's running sense
};

/// A load on one gear body. Implementations must not allocate or throw in wrench() and
/// commit(): they run in the integrator's inner loop.
class ExternalLoad {
 public:
  virtual ~ExternalLoad() = default;
  /// The wrench at time t (s) for the body kinematics `k`. Must depend only on (t, k) and
  /// the state last committed, because multi-stage integrators call it at trial points.
  virtual BodyWrench wrench(double t, const BodyKinematics& k) const noexcept = 0;
  /// Called once per accepted step with the end-of-step time and kinematics.
  virtual void commit(double /*t*/, const BodyKinematics& /*k*/) noexcept {}
  /// Energy held in the load's own degrees of freedom (J), for the energy balance.
  virtual double stored_energy() const noexcept { return 0.0; }
};

/// The loads of one run, per body (either may be null; not owned). Beads in both gears give
/// both; a one-body damper gives one.
struct BodyLoads {
  ExternalLoad* pinion = nullptr;
  ExternalLoad* gear = nullptr;
  static BodyLoads on(ExternalLoad* load, Body body) noexcept {
    BodyLoads b;
    (body == Body::kPinion ? b.pinion : b.gear) = load;
    return b;
  }
  bool any() const noexcept { return pinion != nullptr || gear != nullptr; }
};

}  // namespace damprig::gear

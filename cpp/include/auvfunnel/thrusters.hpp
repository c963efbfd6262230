//! \file thrusters.hpp
//! \brief Thrusters: geometry, limits, force curve, dead band and dynamics of each thruster, the
//! allocation matrix B (columns [d_i; r_i x d_i]) and the actuator that turns thruster force
//! demands into the wrench tau_applied = B f the plant of Eq. (1)-(2) sees.
#pragma once

#include <string>
#include <vector>

#include "auvfunnel/common.hpp"

namespace auvfunnel {

//! Largest number of thrusters of one vehicle.
constexpr int kMaxThrusters = 16;
//! Largest order of a thruster's transfer function.
constexpr int kMaxThrusterOrder = 4;

//! One entry per thruster (fixed capacity kMaxThrusters, never allocates) [N or -].
using ThrusterVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxThrusters, 1>;
//! The 6 x n allocation matrix B: tau = B f [m, -].
using AllocationMatrix = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxThrusters>;
//! n x 6 (pseudo-inverse of B).
using AllocationInverse = Eigen::Matrix<double, Eigen::Dynamic, 6, 0, kMaxThrusters, 6>;
//! n x n (normal matrix B^T B + lambda I).
using ThrusterMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxThrusters, kMaxThrusters>;

//! The dynamics between a thruster's static force F(u) and the force it delivers.
enum class ThrusterDynamics {
  none,              //!< the static force at once
  first_order,       //!< T f_dot = F(u) - f
  transfer_function  //!< f = K(s) F(u), K a given rational function with K(0) = 1
};
[[deprecated("no caller; goes in the next release")]] const char* thruster_dynamics_name(
    ThrusterDynamics d);

//! One thruster. Frame: the body frame of Eq. (1)-(2) (x forward, y starboard, z down).
struct ThrusterParameters {
  //! Label used in messages and plots (empty: "thruster <index>").
  std::string name;
  //! r_i, where the thrust acts, body frame [m].
  Vector3 position = Vector3::Zero();
  //! d_i, unit direction of positive thrust, body frame (|d_i| = 1 within 1e-9) [-].
  Vector3 direction = vector3(1.0, 0.0, 0.0);
  //! Largest forward force, > 0 [N].
  double max_forward = 1.0;
  //! Largest reverse force, < 0 [N].
  double max_reverse = -1.0;
  //! Odd polynomial F(u) = c_1 u + c_3 u^3 + c_5 u^5 + ... of the normalised command u in
  //! [-1, 1]: the coefficients (c_1, c_3, c_5, ...) [N]. Empty: the command is the force itself.
  std::vector<double> force_curve;
  //! Dynamics from the static force F(u) to the delivered force.
  ThrusterDynamics dynamics = ThrusterDynamics::none;
  //! T of the first-order dynamics, > 0 [s].
  double time_constant = 0.0;
  //! Numerator of K(s), highest power first (transfer_function) [-].
  std::vector<double> numerator;
  //! Denominator of K(s), highest power first, degree 1..4 >= the numerator's, K(0) = 1 [-].
  std::vector<double> denominator;
  //! Dead band: commands with |u| below it give no force (in u where there is a force curve,
  //! else in N) [- or N].
  double dead_band = 0.0;

  //! Throws std::invalid_argument naming the thruster (index and name) and the field.
  void validate(int index) const;
  //! The label of messages: "thruster <index> (<name>)".
  std::string label(int index) const;
};

//! How the commanded tau is shared among the thrusters.
enum class AllocationMethod {
  pseudo_inverse_clipped,  //!< f = B^+ tau, each f_i clipped to its limits
  pseudo_inverse_scaled,   //!< f = B^+ tau / s, s >= 1 the smallest that keeps every f_i in limits
  constrained_least_squares  //!< min |B f - tau|^2 + lambda |f|^2 subject to the limits
};
[[deprecated("no caller; goes in the next release")]] const char* allocation_method_name(
    AllocationMethod m);

//! Settings of the control allocation (per scenario).
struct AllocationSettings {
  AllocationMethod method = AllocationMethod::constrained_least_squares;
  //! lambda >= 0, weight of |f|^2 in the constrained least squares (B in m and -) [1/m^0].
  double regularization = 1e-5;
  //! Most active-set iterations per allocation (>= 1) [-].
  int max_iterations = 64;
  //! Throws std::invalid_argument naming the field and its value.
  void validate() const;
};

//! B of Eq. "tau = B f": column i is [d_i; r_i x d_i]. Validates every thruster and refuses a
//! set whose B has rank < 6, naming the degrees of freedom it cannot actuate.
AllocationMatrix allocation_matrix(const std::vector<ThrusterParameters>& thrusters);

//! The allocation of tau to thruster forces, without allocation in allocate().
class ControlAllocator {
 public:
  ControlAllocator() = default;
  ControlAllocator(const std::vector<ThrusterParameters>& thrusters,
                   const AllocationSettings& settings = AllocationSettings{});

  int size() const { return n_; }
  const AllocationMatrix& matrix() const { return B_; }
  //! B^+ = B^T (B B^T)^{-1}.
  const AllocationInverse& pseudo_inverse() const { return pseudo_inverse_; }
  const ThrusterVector& lower() const { return lower_; }
  const ThrusterVector& upper() const { return upper_; }
  const AllocationSettings& settings() const { return settings_; }
  //! Thruster forces f for tau by the chosen method; returns the active-set iterations used
  //! (0 for the pseudo-inverse methods). The constrained method warm-starts from the last call.
  int allocate(const Vector6& tau, ThrusterVector& forces);
  //! Forgets the warm start.
  void reset();

 private:
  int solve_box_least_squares(const Vector6& tau, ThrusterVector& f);
  AllocationSettings settings_;
  int n_ = 0;
  AllocationMatrix B_;
  AllocationInverse pseudo_inverse_;
  ThrusterMatrix H_, factor_;
  ThrusterVector lower_, upper_, gradient_, rhs_, candidate_, warm_;
  Eigen::Matrix<int, Eigen::Dynamic, 1, 0, kMaxThrusters, 1> bound_, free_index_;  // -1/0/+1
  bool has_warm_ = false;
};

//! The thrusters of one run: allocation (or direct force demands), force curve, dead band and
//! dynamics, advanced once per RK4 step h with the command held over the step (ZOH at h; the
//! dynamics discretised exactly). The force delivered over [t_k, t_k + h) is y_k = C x_k + D u_k.
class ThrusterActuator {
 public:
  ThrusterActuator() = default;
  ThrusterActuator(const std::vector<ThrusterParameters>& thrusters,
                   const AllocationSettings& settings, double h);

  int size() const { return allocator_.size(); }
  bool active() const { return size() > 0; }
  const ControlAllocator& allocator() const { return allocator_; }
  //! The demanded forces for tau (allocation) into demand(), and their commands.
  void allocate(const Vector6& tau) {
    allocator_.allocate(tau, demand_);
    update_commands();
  }
  //! Demanded forces set directly (clipped to the limits); false when one is not finite.
  bool set_demand(const ThrusterVector& forces);
  //! Delivered force and tau_applied = B f for the step starting now (from the commands of the
  //! last demand), then advances the dynamics to the next step. Returns tau_applied.
  const Vector6& step();
  const ThrusterVector& demand() const { return demand_; }
  const ThrusterVector& command() const { return command_; }
  const ThrusterVector& force() const { return force_; }
  const Vector6& wrench() const { return wrench_; }
  //! Thrusters at rest, no warm start.
  void reset();
  //! The static force F(u) of thruster i (after the dead band) [N].
  double static_force(int i, double command) const;
  //! The command u with F(u) = force on the monotone branch through 0 (the force itself
  //! without a force curve).
  double command_for(int i, double force) const;

 private:
  struct Unit {
    int order = 0;  // states
    Eigen::Matrix<double, kMaxThrusterOrder, kMaxThrusterOrder> Ad;
    Eigen::Matrix<double, kMaxThrusterOrder, 1> Bd, C, x;
    double D = 1.0;
    double coefficients[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    int terms = 0;
    double peak_command = 1.0, peak_force = 0.0;
    double dead_band = 0.0;
  };
  //! command u and static force F(u) of every thruster for demand_ (once per new demand: the
  //! demand is held over the steps of a control period).
  void update_commands();
  ControlAllocator allocator_;
  std::vector<Unit> units_;
  ThrusterVector demand_, command_, static_force_, force_;
  Vector6 wrench_ = Vector6::Zero();
};

}  // namespace auvfunnel

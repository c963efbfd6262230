#include "auvfunnel/thrusters.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>

namespace auvfunnel {

const char* thruster_dynamics_name(ThrusterDynamics d) {
  switch (d) {
    case ThrusterDynamics::none:
      return "none";
    case ThrusterDynamics::first_order:
      return "first_order";
    case ThrusterDynamics::transfer_function:
      return "transfer_function";
  }
  return "unknown";
}

const char* allocation_method_name(AllocationMethod m) {
  switch (m) {
    case AllocationMethod::pseudo_inverse_clipped:
      return "pseudo_inverse_clipped";
    case AllocationMethod::pseudo_inverse_scaled:
      return "pseudo_inverse_scaled";
    case AllocationMethod::constrained_least_squares:
      return "constrained_least_squares";
  }
  return "unknown";
}

namespace {
const char* kDofNames[6] = {"surge", "sway", "heave", "roll", "pitch", "yaw"};

// F(u) = sum_k c_k u^(2k+1) and F'(u).
double curve_value(const double* c, int terms, double u) {
  const double u2 = u * u;
  double sum = 0.0, power = u;
  for (int k = 0; k < terms; ++k, power *= u2) sum += c[k] * power;
  return sum;
}
double curve_slope(const double* c, int terms, double u) {
  const double u2 = u * u;
  double sum = 0.0, power = 1.0;
  for (int k = 0; k < terms; ++k, power *= u2) sum += double(2 * k + 1) * c[k] * power;
  return sum;
}
// The first u in (0, 1] where F' changes sign (the peak of the monotone branch), or 1.
double curve_peak(const double* c, int terms) {
  constexpr int grid = 4000;
  double previous = curve_slope(c, terms, 0.0);
  for (int k = 1; k <= grid; ++k) {
    const double u = double(k) / grid, slope = curve_slope(c, terms, u);
    if (slope <= 0.0 && previous > 0.0) {
      double lo = double(k - 1) / grid, hi = u;  // bisection on F' = 0
      for (int it = 0; it < 100; ++it) {
        const double mid = 0.5 * (lo + hi);
        (curve_slope(c, terms, mid) > 0.0 ? lo : hi) = mid;
      }
      return lo;
    }
    previous = slope;
  }
  return 1.0;
}

// exp(A) by scaling and squaring with a Taylor series (small matrices, construction only).
Eigen::MatrixXd matrix_exponential(const Eigen::MatrixXd& a) {
  const double norm = a.cwiseAbs().rowwise().sum().maxCoeff();
  int squarings = 0;
  double scale = 1.0;
  while (norm * scale > 0.25) {
    scale *= 0.5;
    ++squarings;
  }
  const Eigen::MatrixXd x = a * scale;
  Eigen::MatrixXd term = Eigen::MatrixXd::Identity(a.rows(), a.cols());
  Eigen::MatrixXd sum = term;
  for (int k = 1; k <= 24; ++k) {
    term = term * x / double(k);
    sum += term;
  }
  for (int k = 0; k < squarings; ++k) sum = sum * sum;
  return sum;
}
}  // namespace

std::string ThrusterParameters::label(int index) const {
  return "thrusters[" + std::to_string(index) + "]" + (name.empty() ? "" : " (" + name + ")");
}

void ThrusterParameters::validate(int index) const {
  using namespace detail;
  const std::string who = label(index);
  auto field = [&](const std::string& f) { return who + "." + f; };
  require_finite(field("position"), position);
  require_finite(field("direction"), direction);
  if (std::abs(direction.norm() - 1.0) > 1e-9)
    fail(field("direction"), "must have unit length within 1e-9 (its length shown)",
         direction.norm());
  require_positive(field("max_forward"), max_forward);
  require_finite(field("max_reverse"), max_reverse);
  if (!(max_reverse < 0.0))
    fail(field("max_reverse"), "must be < 0 (the largest reverse force, a negative number)",
         max_reverse);
  if (force_curve.size() > 8)
    fail(field("force_curve"), "may have at most 8 coefficients (c_1 ... c_15; count shown)",
         double(force_curve.size()));
  for (std::size_t k = 0; k < force_curve.size(); ++k)
    require_finite(element(field("force_curve"), int(k)), force_curve[k]);
  if (!force_curve.empty()) {
    if (!(force_curve[0] > 0.0))
      fail(element(field("force_curve"), 0), "c_1 must be > 0 (the force rises with u at 0)",
           force_curve[0]);
    const int terms = int(force_curve.size());
    const double peak = curve_peak(force_curve.data(), terms);
    const double reach = curve_value(force_curve.data(), terms, peak);
    if (max_forward > reach * (1.0 + 1e-9))
      fail(field("max_forward"),
           "is more than the force curve delivers on u in [0, 1] (" + format_number(reach) + " N)",
           max_forward);
    if (-max_reverse > reach * (1.0 + 1e-9))
      fail(
          field("max_reverse"),
          "is more than the force curve delivers on u in [-1, 0] (" + format_number(-reach) + " N)",
          max_reverse);
  }
  require_nonnegative(field("dead_band"), dead_band);
  if (!force_curve.empty() && !(dead_band < 1.0))
    fail(field("dead_band"), "must be < 1 (a normalised command, with a force curve)", dead_band);
  switch (dynamics) {
    case ThrusterDynamics::none:
      break;
    case ThrusterDynamics::first_order:
      require_positive(field("time_constant"), time_constant);
      break;
    case ThrusterDynamics::transfer_function: {
      if (denominator.size() < 2 || denominator.size() > std::size_t(kMaxThrusterOrder + 1))
        fail(field("denominator"), "must have degree 1 to 4 (coefficients shown as a count)",
             double(denominator.size()));
      if (numerator.empty() || numerator.size() > denominator.size())
        fail(field("numerator"),
             "must have 1 to len(denominator) coefficients (a proper K(s); count shown)",
             double(numerator.size()));
      for (std::size_t k = 0; k < numerator.size(); ++k)
        require_finite(element(field("numerator"), int(k)), numerator[k]);
      for (std::size_t k = 0; k < denominator.size(); ++k)
        require_finite(element(field("denominator"), int(k)), denominator[k]);
      if (denominator.front() == 0.0)
        fail(element(field("denominator"), 0), "the leading coefficient must not be 0", 0.0);
      if (denominator.back() == 0.0)
        fail(element(field("denominator"), int(denominator.size()) - 1),
             "must not be 0 (K(0) = 1 needs a finite DC gain)", 0.0);
      const double dc = numerator.back() / denominator.back();
      if (std::abs(dc - 1.0) > 1e-9)
        fail(field("numerator"), "K(0) = numerator[-1] / denominator[-1] must be 1 (K(0) shown)",
             dc);
      // Stable iff every pole is in the open left half-plane: the Routh-Hurwitz test (the
      // first column of the Routh array all of one sign; degree <= 4, so no root finding).
      const double lead = denominator.front();
      double routh[kMaxThrusterOrder + 1][kMaxThrusterOrder + 2] = {};
      const int order = int(denominator.size()) - 1;
      for (int k = 0; k <= order; ++k) routh[k % 2][k / 2] = denominator[std::size_t(k)] / lead;
      for (int i = 2; i <= order; ++i)
        for (int j = 0; j + 1 < kMaxThrusterOrder + 2; ++j)
          routh[i][j] = routh[i - 1][0] == 0.0 ? 0.0
                                               : (routh[i - 1][0] * routh[i - 2][j + 1] -
                                                  routh[i - 2][0] * routh[i - 1][j + 1]) /
                                                     routh[i - 1][0];
      for (int i = 0; i <= order; ++i)
        if (!(routh[i][0] > 0.0))
          fail(field("denominator"),
               "K(s) must be stable: every pole in the open left half-plane (the first Routh "
               "array entry that is not positive shown, for a leading coefficient of 1)",
               routh[i][0]);
      break;
    }
  }
}

void AllocationSettings::validate() const {
  detail::require_nonnegative("allocation.regularization", regularization);
  if (max_iterations < 1)
    detail::fail("allocation.max_iterations", "must be >= 1", double(max_iterations));
}

AllocationMatrix allocation_matrix(const std::vector<ThrusterParameters>& thrusters) {
  const int n = int(thrusters.size());
  if (n < 1 || n > kMaxThrusters)
    detail::fail("thrusters", "must hold 1 to 16 thrusters (count shown)", double(n));
  AllocationMatrix b(6, n);
  for (int i = 0; i < n; ++i) {
    thrusters[std::size_t(i)].validate(i);
    const Vector3& d = thrusters[std::size_t(i)].direction;
    b.col(i).head<3>() = d;
    b.col(i).tail<3>() = thrusters[std::size_t(i)].position.cross(d);
  }
  // Rank 6: every direction of the wrench space is reachable; else name what is not. Full-pivot
  // LU of B^T: its rank (pivots above 1e-9 of the largest) and its kernel, the unreachable
  // wrench directions u with u^T B = 0.
  Eigen::FullPivLU<Eigen::Matrix<double, Eigen::Dynamic, 6, 0, kMaxThrusters, 6>> lu(b.transpose());
  lu.setThreshold(1e-9);
  const int rank = int(lu.rank());
  if (rank < 6) {
    std::string lost;
    const Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, 6> kernel = lu.kernel();
    for (int k = 0; k < int(kernel.cols()); ++k) {
      // the unreachable direction u_k, named by its largest entries
      const Vector6 u = kernel.col(k).normalized();
      std::string part;
      for (int j = 0; j < 6; ++j)
        if (std::abs(u(j)) > 0.3) part += (part.empty() ? "" : "+") + std::string(kDofNames[j]);
      lost += (lost.empty() ? "" : ", ") + part;
    }
    detail::fail("thrusters", "B has rank < 6: the set cannot actuate " + lost + " (rank shown)",
                 double(rank));
  }
  return b;
}

ControlAllocator::ControlAllocator(const std::vector<ThrusterParameters>& thrusters,
                                   const AllocationSettings& settings)
    : settings_(settings) {
  settings_.validate();
  B_ = allocation_matrix(thrusters);
  n_ = int(B_.cols());
  const Matrix6 normal = B_ * B_.transpose();
  pseudo_inverse_ = B_.transpose() * normal.inverse();
  H_ = B_.transpose() * B_;
  H_.diagonal().array() += settings_.regularization;
  factor_.resize(n_, n_);
  lower_.resize(n_);
  upper_.resize(n_);
  for (int i = 0; i < n_; ++i) {
    lower_(i) = thrusters[std::size_t(i)].max_reverse;
    upper_(i) = thrusters[std::size_t(i)].max_forward;
  }
  gradient_.setZero(n_);
  rhs_.setZero(n_);
  candidate_.setZero(n_);
  warm_.setZero(n_);
  bound_.setZero(n_);
  free_index_.setZero(n_);
}

void ControlAllocator::reset() {
  has_warm_ = false;
  warm_.setZero();
  bound_.setZero();
}

int ControlAllocator::allocate(const Vector6& tau, ThrusterVector& forces) {
  forces.resize(n_);
  switch (settings_.method) {
    case AllocationMethod::pseudo_inverse_clipped:
      forces.noalias() = pseudo_inverse_ * tau;
      forces = forces.cwiseMax(lower_).cwiseMin(upper_);
      return 0;
    case AllocationMethod::pseudo_inverse_scaled: {
      forces.noalias() = pseudo_inverse_ * tau;
      double scale = 1.0;
      for (int i = 0; i < n_; ++i)
        scale = std::max(scale, forces(i) >= 0.0 ? forces(i) / upper_(i) : forces(i) / lower_(i));
      if (scale > 1.0) forces /= scale;
      return 0;
    }
    case AllocationMethod::constrained_least_squares:
      return solve_box_least_squares(tau, forces);
  }
  return 0;
}

// Primal active-set method for min 1/2 f^T H f - g^T f, lower <= f <= upper, H = B^T B +
// lambda I (positive definite for rank-6 B with lambda > 0, or n = 6), g = B^T tau. Each
// iteration solves the free variables' equations by a Cholesky factorisation of H_FF in fixed
// storage; warm-started from the last solution and its active bounds.
int ControlAllocator::solve_box_least_squares(const Vector6& tau, ThrusterVector& f) {
  const int n = n_;
  rhs_.noalias() = B_.transpose() * tau;  // g
  if (has_warm_) {
    f = warm_;
  } else {
    f.setZero(n);
    bound_.setZero();
  }
  for (int i = 0; i < n; ++i) {
    if (bound_(i) < 0) f(i) = lower_(i);
    if (bound_(i) > 0) f(i) = upper_(i);
  }
  int iterations = 0;
  const double scale = std::max(1.0, rhs_.cwiseAbs().maxCoeff());
  while (iterations < settings_.max_iterations) {
    ++iterations;
    // Equality-constrained minimum over the free variables.
    int m = 0;
    for (int i = 0; i < n; ++i)
      if (bound_(i) == 0) free_index_(m++) = i;
    bool progressed = false;
    if (m > 0) {
      for (int a = 0; a < m; ++a) {
        const int i = free_index_(a);
        double r = rhs_(i);
        for (int j = 0; j < n; ++j)
          if (bound_(j) != 0) r -= H_(i, j) * f(j);
        candidate_(a) = r;
        for (int b = 0; b <= a; ++b) factor_(a, b) = H_(i, free_index_(b));
      }
      // Cholesky H_FF = L L^T (lower triangle of factor_), then two triangular solves.
      for (int j = 0; j < m; ++j) {
        double d = factor_(j, j);
        for (int k = 0; k < j; ++k) d -= factor_(j, k) * factor_(j, k);
        d = std::sqrt(std::max(d, 1e-300));
        factor_(j, j) = d;
        for (int i = j + 1; i < m; ++i) {
          double s = factor_(i, j);
          for (int k = 0; k < j; ++k) s -= factor_(i, k) * factor_(j, k);
          factor_(i, j) = s / d;
        }
      }
      for (int i = 0; i < m; ++i) {
        double s = candidate_(i);
        for (int k = 0; k < i; ++k) s -= factor_(i, k) * candidate_(k);
        candidate_(i) = s / factor_(i, i);
      }
      for (int i = m - 1; i >= 0; --i) {
        double s = candidate_(i);
        for (int k = i + 1; k < m; ++k) s -= factor_(k, i) * candidate_(k);
        candidate_(i) = s / factor_(i, i);
      }
      // Step towards the candidate as far as the bounds allow.
      double step = 1.0;
      int blocking = -1, blocking_side = 0;
      for (int a = 0; a < m; ++a) {
        const int i = free_index_(a);
        const double target = candidate_(a), now = f(i);
        if (target > upper_(i)) {
          const double s = (upper_(i) - now) / (target - now);
          if (s < step) step = s, blocking = i, blocking_side = 1;
        } else if (target < lower_(i)) {
          const double s = (lower_(i) - now) / (target - now);
          if (s < step) step = s, blocking = i, blocking_side = -1;
        }
      }
      step = std::max(step, 0.0);
      for (int a = 0; a < m; ++a) {
        const int i = free_index_(a);
        f(i) += step * (candidate_(a) - f(i));
      }
      if (blocking >= 0) {
        bound_(blocking) = blocking_side;
        f(blocking) = blocking_side > 0 ? upper_(blocking) : lower_(blocking);
        progressed = true;
      }
    }
    if (progressed) continue;
    // At the subproblem's minimum: release the bound whose multiplier has the wrong sign.
    gradient_.noalias() = H_ * f;
    gradient_ -= rhs_;
    int release = -1;
    double worst = 1e-13 * scale;
    for (int i = 0; i < n; ++i) {
      const double wrong = bound_(i) < 0 ? -gradient_(i) : bound_(i) > 0 ? gradient_(i) : 0.0;
      if (wrong > worst) worst = wrong, release = i;
    }
    if (release < 0) break;
    bound_(release) = 0;
  }
  warm_ = f;
  has_warm_ = true;
  return iterations;
}

ThrusterActuator::ThrusterActuator(const std::vector<ThrusterParameters>& thrusters,
                                   const AllocationSettings& settings, double h)
    : allocator_(thrusters, settings) {
  const int n = allocator_.size();
  units_.resize(std::size_t(n));
  for (int i = 0; i < n; ++i) {
    const ThrusterParameters& p = thrusters[std::size_t(i)];
    Unit& u = units_[std::size_t(i)];
    u.terms = int(p.force_curve.size());
    for (int k = 0; k < u.terms; ++k) u.coefficients[k] = p.force_curve[std::size_t(k)];
    if (u.terms > 0) {
      u.peak_command = curve_peak(u.coefficients, u.terms);
      u.peak_force = curve_value(u.coefficients, u.terms, u.peak_command);
    }
    u.dead_band = p.dead_band;
    // State space (A, B, C, D) of the dynamics, discretised exactly under ZOH at h.
    Eigen::MatrixXd a, b, c;
    double d = 1.0;
    if (p.dynamics == ThrusterDynamics::first_order) {
      a = Eigen::MatrixXd::Constant(1, 1, -1.0 / p.time_constant);
      b = Eigen::MatrixXd::Constant(1, 1, 1.0 / p.time_constant);
      c = Eigen::MatrixXd::Constant(1, 1, 1.0);
      d = 0.0;
    } else if (p.dynamics == ThrusterDynamics::transfer_function) {
      const int order = int(p.denominator.size()) - 1;
      const double lead = p.denominator[0];
      // controllable canonical form of N(s)/D(s) with D monic
      std::vector<double> den(std::size_t(order + 1)), num(std::size_t(order + 1), 0.0);
      for (int k = 0; k <= order; ++k) den[std::size_t(k)] = p.denominator[std::size_t(k)] / lead;
      const std::size_t shift = std::size_t(order + 1) - p.numerator.size();
      for (std::size_t k = 0; k < p.numerator.size(); ++k) num[shift + k] = p.numerator[k] / lead;
      a = Eigen::MatrixXd::Zero(order, order);
      for (int j = 0; j < order; ++j) a(0, j) = -den[std::size_t(j + 1)];
      for (int k = 1; k < order; ++k) a(k, k - 1) = 1.0;
      b = Eigen::MatrixXd::Zero(order, 1);
      b(0, 0) = 1.0;
      d = num[0];
      c = Eigen::MatrixXd::Zero(1, order);
      for (int j = 0; j < order; ++j)
        c(0, j) = num[std::size_t(j + 1)] - d * den[std::size_t(j + 1)];
    }
    u.order = int(a.rows());
    u.Ad.setZero();
    u.Bd.setZero();
    u.C.setZero();
    u.x.setZero();
    u.D = d;
    if (u.order > 0) {
      const int m = u.order;
      Eigen::MatrixXd augmented = Eigen::MatrixXd::Zero(m + 1, m + 1);
      augmented.topLeftCorner(m, m) = a * h;
      augmented.topRightCorner(m, 1) = b * h;
      const Eigen::MatrixXd e = matrix_exponential(augmented);
      u.Ad.topLeftCorner(m, m) = e.topLeftCorner(m, m);
      u.Bd.head(m) = e.topRightCorner(m, 1);
      u.C.head(m) = c.row(0).transpose();
    }
  }
  demand_.setZero(n);
  command_.setZero(n);
  static_force_.setZero(n);
  force_.setZero(n);
}

void ThrusterActuator::reset() {
  allocator_.reset();
  for (Unit& u : units_) u.x.setZero();
  demand_.setZero();
  command_.setZero();
  static_force_.setZero();
  force_.setZero();
  wrench_.setZero();
}

bool ThrusterActuator::set_demand(const ThrusterVector& forces) {
  if (forces.size() != size() || !forces.allFinite()) return false;
  demand_ = forces.cwiseMax(allocator_.lower()).cwiseMin(allocator_.upper());
  update_commands();
  return true;
}

void ThrusterActuator::update_commands() {
  for (int i = 0; i < size(); ++i) {
    command_(i) = command_for(i, demand_(i));
    static_force_(i) = static_force(i, command_(i));
  }
}

double ThrusterActuator::static_force(int i, double command) const {
  const Unit& u = units_[std::size_t(i)];
  if (std::abs(command) < u.dead_band) return 0.0;
  return u.terms > 0 ? curve_value(u.coefficients, u.terms, command) : command;
}

double ThrusterActuator::command_for(int i, double force) const {
  const Unit& u = units_[std::size_t(i)];
  if (u.terms == 0) return force;
  // F is odd and increasing on [0, peak]: safeguarded Newton on |force|.
  const double target = std::min(std::abs(force), u.peak_force);
  double lo = 0.0, hi = u.peak_command;
  double x = u.peak_command * target / u.peak_force;
  for (int it = 0; it < 60; ++it) {
    const double value = curve_value(u.coefficients, u.terms, x) - target;
    if (value > 0.0)
      hi = x;
    else
      lo = x;
    if (std::abs(value) <= 1e-13 * std::max(1.0, u.peak_force)) break;
    const double slope = curve_slope(u.coefficients, u.terms, x);
    double next = slope > 0.0 ? x - value / slope : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    x = next;
  }
  return force < 0.0 ? -x : x;
}

const Vector6& ThrusterActuator::step() {
  const int n = size();
  for (int i = 0; i < n; ++i) {
    Unit& u = units_[std::size_t(i)];
    const double produced = static_force_(i);
    if (u.order == 0) {
      force_(i) = produced;
    } else {
      const int m = u.order;
      force_(i) = u.C.head(m).dot(u.x.head(m)) + u.D * produced;
      const Eigen::Matrix<double, kMaxThrusterOrder, 1> next =
          u.Ad * u.x + u.Bd * produced;  // (fixed size: Ad's unused block is zero)
      u.x = next;
    }
  }
  wrench_.noalias() = allocator_.matrix() * force_;
  return wrench_;
}

}  // namespace auvfunnel

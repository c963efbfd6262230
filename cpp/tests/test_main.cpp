// C++ unit tests of the core, mirroring the Python tests in tests/.
#include <Eigen/LU>

#include "auvfunnel/closed_loop.hpp"
#include "check.hpp"

using namespace auvfunnel;

TEST_CASE(rotation_is_orthonormal) {
  for (double a = -3.0; a < 3.0; a += 0.37) {
    const Vector6 q = vector6(0, 0, 0, a, 0.5 * a, -a);
    const Matrix3 r = rotation_matrix(q);
    CHECK((r.transpose() * r - Matrix3::Identity()).norm() < 1e-14);
    CHECK(std::abs(r.determinant() - 1.0) < 1e-14);
  }
}

TEST_CASE(coriolis_is_skew_symmetric) {
  const VehicleParameters p;
  const Matrix6 c = coriolis_matrix(p.inertia, vector6(1, -2, 0.5, 0.3, -0.1, 0.7));
  CHECK((c + c.transpose()).norm() < 1e-12);
  const Vehicle v(p);
  const Vector6 nu = vector6(1, -2, 0.5, 0.3, -0.1, 0.7);
  CHECK((c * nu - v.coriolis_times(nu)).norm() < 1e-12);
  CHECK(std::abs(nu.dot(v.coriolis_times(nu))) < 1e-12);
}

TEST_CASE(saturation_matches_eq_3) {
  const Vehicle v;
  const Vector6 tau = vector6(500, -500, 10, 150, -99, 100);
  const Vector6 s = v.saturate(tau);
  CHECK(s(0) == 300 && s(1) == -300 && s(2) == 10 && s(3) == 100 && s(4) == -99 && s(5) == 100);
  CHECK((v.saturation_nonlinearity(tau) - (s - tau)).norm() == 0.0);
}

TEST_CASE(kinematics_inverse_is_exact) {
  Attitude a;
  a.set(vector6(0, 0, 0, 0.4, -0.7, 2.0));
  Kinematics k;
  CHECK(k.set(a));
  const Matrix6 j = k.matrix();
  const Vector6 y = vector6(1, 2, 3, 4, 5, 6);
  CHECK((j * k.apply_inverse(y) - y).norm() < 1e-13);
  CHECK((k.apply_transpose(y) - j.transpose() * y).norm() < 1e-13);
  a.set(vector6(0, 0, 0, 0, kPi / 2, 0));
  CHECK(!k.set(a));
}

TEST_CASE(transform_inverts_eq_7) {
  const Funnel f;
  FunnelState fs;
  f.evaluate(2.0, fs);
  const Vector6 e = 0.3 * fs.upper + 0.5 * fs.lower;
  TransformState tr;
  CHECK(ErrorTransform::evaluate(e, fs, tr) == -1);
  CHECK((ErrorTransform::inverse(tr.epsilon, fs) - e).norm() < 1e-12);
  CHECK((tr.T.array() > 0).all());
  Vector6 outside = e;
  outside(2) = fs.upper(2) * 1.01;
  CHECK(ErrorTransform::evaluate(outside, fs, tr) == 2);
}

TEST_CASE(firing_strengths_sum_to_one) {
  const CriticNetwork critic;
  NetworkInput x = NetworkInput::Constant(1e3);
  x(0) = 1.0;
  FiringVector f;
  critic.firing_strengths(x, f);
  CHECK(f.allFinite());
  CHECK(std::abs(f.head<6>().sum() - 1.0) < 1e-14 && std::abs(f.tail<6>().sum() - 1.0) < 1e-14);
}

TEST_CASE(scenario1_short_run_stays_in_funnel) {
  Scenario s = paper_scenario(1);
  s.duration = 10.0;
  ClosedLoop loop(s, ControllerKind::nfrlc);
  CHECK(loop.run() == Status::finished);
  CHECK((loop.min_margin().array() > 0.0).all());
  CHECK(loop.state().allFinite());
  CHECK(loop.recorder().rows() == 1001);  // steps 0, 10, ..., 9990 and the final sample
}

TEST_CASE(breach_ends_the_run_with_a_status) {
  Scenario s = paper_scenario(1);
  s.duration = 10.0;
  s.gains.funnel.a(5) = 5.0;
  ClosedLoop loop(s, ControllerKind::nfrlc);
  CHECK(loop.run() == Status::funnel_breach);
  CHECK(loop.status().axis >= 0 && loop.status().time < 10.0);
  CHECK(loop.state().allFinite());
}

TEST_CASE(invalid_initial_error_is_refused) {
  Scenario s = paper_scenario(1);
  s.q0(0) = 100.0;
  bool thrown = false;
  try {
    ClosedLoop loop(s, ControllerKind::nfrlc);
  } catch (const std::invalid_argument& e) {
    thrown = std::string(e.what()).find("axis 0") != std::string::npos;
  }
  CHECK(thrown);
}

TEST_CASE(parameters_name_the_bad_field) {
  VehicleParameters v;
  v.tau_max(3) = -1.0;
  bool named = false;
  try {
    v.validate();
  } catch (const std::invalid_argument& e) {
    named = std::string(e.what()).find("tau_max[3]") != std::string::npos;
  }
  CHECK(named);
}

int main() { return check::run_all(); }

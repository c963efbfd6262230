// C++ unit tests of the core, mirroring the Python tests in tests/.
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cstring>
#include <random>

#include "auvfunnel/closed_loop.hpp"
#include "auvfunnel/internal/fields.hpp"
#include "auvfunnel/plugin.hpp"
#include "check.hpp"
#include "numerics/input_layer.hpp"
#include "numerics/vector_math.hpp"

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

// Mirrors tests/slow/test_cpp_package.py (which builds a real plugin against the installed
// package): what cannot be a plugin is refused with a message naming the library and why.
TEST_CASE(plugin_loading_refuses_what_it_cannot_run) {
  auto message = [](const std::string& path) {
    try {
      PluginController c(path);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string missing = message("/nonexistent/libnothing.so");
  CHECK(missing.find("controller plugin /nonexistent/libnothing.so: cannot be loaded") == 0);
  const std::string not_plugin = message("libm.so.6");  // a library without the four symbols
  CHECK(not_plugin.find("is not an auvfunnel controller plugin (no symbol auvfunnel_plugin_abi") !=
        std::string::npos);
  CHECK(message("").find("the path is empty") != std::string::npos);
  const PluginAbi abi = plugin_abi();
  CHECK(abi.interface_version == 1 && abi.scenario_size == sizeof(Scenario));
  CHECK(abi.measurement_size == sizeof(Measurement) && abi.eigen_alignment > 0);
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

namespace {
// |a - b| in units of the spacing of doubles at b.
double ulps(double a, double b) {
  if (a == b) return 0.0;
  const double spacing = std::nextafter(std::fabs(b), INFINITY) - std::fabs(b);
  return std::fabs(a - b) / spacing;
}
}  // namespace

TEST_CASE(vector_math_agrees_with_libm) {
  std::mt19937_64 generator(7);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  double worst_exp = 0, worst_expm1 = 0, worst_tanh = 0, worst_logistic = 0, worst_tan = 0,
         worst_sin = 0, worst_cos = 0;
  for (int k = 0; k < 200000; ++k) {
    const double sign = uniform(generator) < 0.5 ? -1.0 : 1.0;
    const double x = -std::exp(-40.0 + uniform(generator) * (40.0 + std::log(707.0)));
    worst_exp = std::max(worst_exp, ulps(vmath::exp_nonpositive(x), std::exp(x)));
    worst_expm1 = std::max(worst_expm1, ulps(vmath::expm1_nonpositive(x), std::expm1(x)));
    const double y = sign * std::exp(-40.0 + 46.0 * uniform(generator));
    worst_tanh = std::max(worst_tanh, ulps(vmath::tanh(y), std::tanh(y)));
    const double xi = sign * std::exp(-40.0 + 46.5 * uniform(generator));
    const double logistic =
        xi >= 0 ? 1.0 / (1.0 + std::exp(-xi)) : std::exp(xi) / (1.0 + std::exp(xi));
    worst_logistic = std::max(worst_logistic, ulps(vmath::logistic(xi), logistic));
    // tan near 0, anywhere, and near the funnel bounds +-pi/2
    const double u = uniform(generator);
    const double z = k % 3 == 0   ? sign * std::exp(-40.0 + 40.0 * u)
                     : k % 3 == 1 ? sign * 1.5707963267948966 * u
                                  : sign * (1.5707963267948966 - std::exp(-36.0 + 36.0 * u));
    if (std::fabs(z) < 1.5707963267948966)
      worst_tan = std::max(worst_tan, ulps(vmath::tan_half_period(z), std::tan(z)));
    const double a = k % 2 ? sign * 1000.0 * u : sign * std::exp(-30.0 + 48.0 * u);
    double s, c;
    vmath::sin_cos_reduced(a, s, c);
    // relative where the value is not tiny, else absolute in units of 2^-53
    worst_sin = std::max(worst_sin, std::fabs(std::sin(a)) > 1e-3 || std::fabs(a) < 1
                                        ? ulps(s, std::sin(a))
                                        : std::fabs(s - std::sin(a)) / 1.1102230246251565e-16);
    worst_cos = std::max(worst_cos, std::fabs(std::cos(a)) > 1e-3
                                        ? ulps(c, std::cos(a))
                                        : std::fabs(c - std::cos(a)) / 1.1102230246251565e-16);
  }
  std::printf("  max ulp: exp %.1f expm1 %.1f tanh %.1f logistic %.1f tan %.1f sin %.1f cos %.1f\n",
              worst_exp, worst_expm1, worst_tanh, worst_logistic, worst_tan, worst_sin, worst_cos);
  CHECK(worst_exp <= 2 && worst_expm1 <= 2 && worst_tanh <= 3 && worst_logistic <= 3);
  CHECK(worst_tan <= 3 && worst_sin <= 3 && worst_cos <= 3);  // the promise: within 3 ulp
  // edges: underflow to 0, saturation, signed zeros, NaN propagation
  CHECK(vmath::exp_nonpositive(-800.0) == 0.0 && vmath::exp_nonpositive(-INFINITY) == 0.0);
  CHECK(vmath::expm1_nonpositive(-800.0) == -1.0 && vmath::tanh(1e6) == 1.0);
  CHECK(vmath::tanh(-INFINITY) == -1.0 && vmath::logistic(-INFINITY) == 0.0);
  CHECK(vmath::logistic(INFINITY) == 1.0 && vmath::logistic(0.0) == 0.5);
  CHECK(std::isnan(vmath::exp_nonpositive(NAN)) && std::isnan(vmath::tanh(NAN)));
  CHECK(std::isnan(vmath::tan_half_period(NAN)) && std::signbit(vmath::tanh(-0.0)));
  // the array forms (vectorised loops) give the scalar functions' bits
  double in[12], out[12];
  for (int i = 0; i < 12; ++i) in[i] = -3.7 * i - 0.01;
  vmath::map<vmath::Function::exp_nonpositive, 12>(in, out);
  for (int i = 0; i < 12; ++i) CHECK(out[i] == vmath::exp_nonpositive(in[i]));
  vmath::map<vmath::Function::tanh, 6>(in, out);
  for (int i = 0; i < 6; ++i) CHECK(out[i] == vmath::tanh(in[i]));
  vmath::map<vmath::Function::logistic, 6>(in, out);
  for (int i = 0; i < 6; ++i) CHECK(out[i] == vmath::logistic(in[i]));
  for (int i = 0; i < 6; ++i) in[i] = 0.26 * i - 0.7;
  vmath::map<vmath::Function::tan_half_period, 6>(in, out);
  for (int i = 0; i < 6; ++i) CHECK(out[i] == vmath::tan_half_period(in[i]));
  double sines[6], cosines[6];
  vmath::sin_cos<6>(in, sines, cosines);
  for (int i = 0; i < 6; ++i) {
    double s, c;
    vmath::sin_cos_reduced(in[i], s, c);
    CHECK(sines[i] == s && cosines[i] == c);
  }
  const double huge[3] = {1e9, -2e10, 0.5};  // beyond the reduction's range: libm's values
  vmath::sin_cos<3>(huge, sines, cosines);
  CHECK(sines[0] == std::sin(1e9) && cosines[1] == std::cos(-2e10) && sines[2] == std::sin(0.5));
}

TEST_CASE(input_layer_kernels_agree_across_targets_and_with_plain_sums) {
  std::printf("  input-layer kernels here: %s (avx2 available: %d)\n", input_layer::simd_target(),
              int(input_layer::avx2_available()));
  std::mt19937_64 generator(11);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<double> V(kInputs * kHidden), x(kInputs), xs[4], g[3], c[4];
  for (double& v : V) v = normal(generator);
  for (double& v : x) v = normal(generator) * 10.0;
  for (auto& v : xs) {
    v.resize(kInputs);
    for (double& e : v) e = normal(generator);
  }
  for (auto& v : g) {
    v.resize(kHidden);
    for (double& e : v) e = normal(generator);
  }
  for (auto& v : c) {
    v.resize(kHidden);
    for (double& e : v) e = normal(generator);
  }
  const double* x_terms[4] = {xs[0].data(), xs[1].data(), xs[2].data(), xs[3].data()};
  const double* g_terms[3] = {g[0].data(), g[1].data(), g[2].data()};
  const double* c_terms[4] = {c[0].data(), c[1].data(), c[2].data(), c[3].data()};
  for (int terms = 0; terms <= 3; ++terms) {
    double xi_portable[kHidden], xi_avx2[kHidden], m_portable[2], m_avx2[2];
    input_layer::stage_product_portable(V.data(), 0.9, terms, x_terms, g_terms, x.data(),
                                        xi_portable, m_portable);
    input_layer::stage_product_avx2(V.data(), 0.9, terms, x_terms, g_terms, x.data(), xi_avx2,
                                    m_avx2);
    CHECK(std::memcmp(xi_portable, xi_avx2, sizeof xi_portable) == 0);
    CHECK(std::memcmp(m_portable, m_avx2, sizeof m_portable) == 0);
    double sum = 0, square_sum = 0;
    for (double v : x) {
      sum += v;
      square_sum += v * v;
    }
    CHECK(std::fabs(m_portable[0] - sum) < 1e-12 * square_sum);
    CHECK(std::fabs(m_portable[1] - square_sum) < 1e-13 * square_sum);
    for (int j = 0; j < kHidden; ++j) {
      double plain = 0.0;
      for (int i = 0; i < kInputs; ++i) plain += V[j * kInputs + i] * x[i];
      plain *= 0.9;
      for (int k = 0; k < terms; ++k) {
        double d = 0.0;
        for (int i = 0; i < kInputs; ++i) d += xs[k][i] * x[i];
        plain += d * g[k][j];
      }
      CHECK(std::fabs(xi_portable[j] - plain) < 1e-12 * (1.0 + std::fabs(plain)) * 100.0);
    }
  }
  std::vector<double> V_portable = V, V_avx2 = V;
  const double n_portable =
      input_layer::rank4_update_portable(V_portable.data(), 0.99, x_terms, c_terms);
  const double n_avx2 = input_layer::rank4_update_avx2(V_avx2.data(), 0.99, x_terms, c_terms);
  CHECK(std::memcmp(V_portable.data(), V_avx2.data(), V.size() * sizeof(double)) == 0);
  CHECK(n_portable == n_avx2);
  double norm2 = 0.0, worst = 0.0;
  for (int j = 0; j < kHidden; ++j)
    for (int i = 0; i < kInputs; ++i) {
      const double plain = 0.99 * V[j * kInputs + i] + c[0][j] * xs[0][i] + c[1][j] * xs[1][i] +
                           c[2][j] * xs[2][i] + c[3][j] * xs[3][i];
      worst = std::max(worst, std::fabs(V_portable[j * kInputs + i] - plain));
      norm2 += plain * plain;
    }
  CHECK(worst < 1e-14 && std::fabs(n_portable - norm2) < 1e-12 * norm2);
}

int main() { return check::run_all(); }

// ---------------------------------------------------------------------------------------------
// The field lists of internal/fields.hpp cover their structs: every byte of the double form is
// a visited field or alignment padding (a gap before a member shorter than its alignment that
// ends on it, or the tail before sizeof). A member added to a struct and not to its list fails.

namespace {

struct Coverage {
  const char* base;
  std::vector<std::array<std::size_t, 3>> fields;  // offset, end, alignment
  template <typename T>
  void operator()(const char*, const T& field) {
    const std::size_t offset = std::size_t(reinterpret_cast<const char*>(&field) - base);
    fields.push_back({offset, offset + sizeof(T), alignof(T)});
  }
};

//! "" when the visit covers S, else what it misses.
template <typename S, typename Visit>
std::string uncovered(Visit&& visit) {
  S s{};
  Coverage c{reinterpret_cast<const char*>(&s), {}};
  visit(c, s);
  std::sort(c.fields.begin(), c.fields.end());
  std::size_t at = 0;
  for (const auto& [offset, end, alignment] : c.fields) {
    if (offset < at) return "two fields overlap at byte " + std::to_string(offset);
    // padding: fewer bytes than the field's alignment, up to an aligned offset
    if (offset - at >= alignment || offset % alignment != 0)
      return "bytes " + std::to_string(at) + ".." + std::to_string(offset) + " not visited";
    at = end;
  }
  if (sizeof(S) - at >= alignof(S))
    return "bytes " + std::to_string(at) + ".." + std::to_string(sizeof(S)) + " not visited";
  return "";
}

}  // namespace

TEST_CASE(field_lists_cover_their_structs) {
  using namespace auvfunnel::internal;
  auto law = [](auto& c, auto& s) { visit_law_constants(c, s); };
  auto plant = [](auto& c, auto& s) { visit_plant_constants(c, s); };
  auto funnel = [](auto& c, auto& s) { visit_funnel_parameters(c, s); };
  auto funnel_state = [](auto& c, auto& s) { visit_funnel_state(c, s); };
  auto transform = [](auto& c, auto& s) { visit_transform_state(c, s); };
  auto desired = [](auto& c, auto& s) { visit_desired_state(c, s); };
  auto actor = [](auto& c, auto& s) { visit_actor_state(c, s); };
  auto critic = [](auto& c, auto& s) { visit_critic_state(c, s); };
  CHECK(uncovered<auvfunnel::internal::LawConstantsT<double>>(law).empty());
  CHECK(uncovered<auvfunnel::PlantConstantsT<double>>(plant).empty());
  CHECK(uncovered<auvfunnel::FunnelParameters>(funnel).empty());
  CHECK(uncovered<auvfunnel::FunnelStateT<double>>(funnel_state).empty());
  CHECK(uncovered<auvfunnel::TransformStateT<double>>(transform).empty());
  CHECK(uncovered<auvfunnel::DesiredStateT<double>>(desired).empty());
  CHECK(uncovered<auvfunnel::ActorStateT<double>>(actor).empty());
  CHECK(uncovered<auvfunnel::CriticStateT<double>>(critic).empty());
  // StageSignalsT: every field but breach_axis (an int, kept by the lanes themselves)
  auto stage = [](auto& c, auto& s) {
    visit_stage_signals(c, s);
    c("breach_axis", s.breach_axis);
  };
  const std::string stage_gap = uncovered<auvfunnel::internal::StageSignalsT<double>>(stage);
  CHECK(stage_gap.empty());
  if (!stage_gap.empty()) std::printf("    StageSignalsT: %s\n", stage_gap.c_str());
  // and the check itself finds a missing member: PlantConstantsT without its last two fields
  auto short_plant = [](auto& c, auto& s) {
    c("inertia", s.inertia), c("inertia_inverse", s.inertia_inverse);
    c("linear_damping", s.linear_damping), c("quadratic_drag", s.quadratic_drag);
    c("tau_max", s.tau_max), c("moment_gravity", s.moment_gravity);
  };
  CHECK(!uncovered<auvfunnel::PlantConstantsT<double>>(short_plant).empty());
  auto middle_missing = [](auto& c, auto& s) {
    c("k_o", s.k_o), c("lambda_1", s.lambda_1);  // inverse_k_o between them is missing
  };
  struct Three {
    double k_o = 1.0, inverse_k_o = 1.0, lambda_1 = 1.0;
  };
  CHECK(!uncovered<Three>(middle_missing).empty());
}

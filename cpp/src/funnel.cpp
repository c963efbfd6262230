#include "auvfunnel/funnel.hpp"

#include "vector_math.hpp"

namespace auvfunnel {

void FunnelParameters::validate() const {
  using namespace detail;
  require_positive("eta_inf", eta_inf);
  require_finite("eta_0", eta_0);
  for (int i = 0; i < 6; ++i)
    if (!(eta_0(i) > eta_inf(i)))
      fail(element("eta_0", i),
           "must be > eta_inf[" + std::to_string(i) + "] = " + format_number(eta_inf(i)), eta_0(i));
  require_positive("a", a);
  require_positive("alpha", alpha);
  require_positive("beta", beta);
  // The bounds and their derivatives must stay finite (no overflow of huge products).
  for (int i = 0; i < 6; ++i) {
    const double decay = eta_0(i) - eta_inf(i);
    if (!std::isfinite(alpha(i) * eta_0(i)) || !std::isfinite(alpha(i) * a(i) * a(i) * decay))
      fail(element("alpha", i), "makes alpha*eta_0 or its derivatives overflow", alpha(i));
    if (!std::isfinite(beta(i) * eta_0(i)) || !std::isfinite(beta(i) * a(i) * a(i) * decay))
      fail(element("beta", i), "makes beta*eta_0 or its derivatives overflow", beta(i));
    if (!std::isfinite((alpha(i) + beta(i)) * eta_0(i)))
      fail(element("eta_0", i), "makes the funnel width (alpha + beta) eta_0 overflow", eta_0(i));
  }
}

Funnel::Funnel(const FunnelParameters& parameters) : parameters_(parameters) {
  parameters_.validate();
}

void Funnel::evaluate(double t, FunnelState& out) const {
  const auto& p = parameters_;
  double argument[6], exponential[6];
  for (int i = 0; i < 6; ++i) argument[i] = -p.a(i) * t;
  if (t >= 0.0)
    vmath::map<vmath::Function::exp_nonpositive, 6>(argument, exponential);
  else
    for (int i = 0; i < 6; ++i) exponential[i] = std::exp(argument[i]);
  for (int i = 0; i < 6; ++i) {
    const double decay = (p.eta_0(i) - p.eta_inf(i)) * exponential[i];
    out.eta(i) = decay + p.eta_inf(i);
    out.eta_dot(i) = -p.a(i) * decay;
    out.eta_ddot(i) = p.a(i) * p.a(i) * decay;
  }
  out.lower = -p.alpha.cwiseProduct(out.eta);
  out.lower_dot = -p.alpha.cwiseProduct(out.eta_dot);
  out.lower_ddot = -p.alpha.cwiseProduct(out.eta_ddot);
  out.upper = p.beta.cwiseProduct(out.eta);
  out.upper_dot = p.beta.cwiseProduct(out.eta_dot);
  out.upper_ddot = p.beta.cwiseProduct(out.eta_ddot);
}

int ErrorTransform::evaluate(const Vector6& e, const FunnelState& f, TransformState& out) {
  // All six axes as lanes (the loops vectorise); an axis outside the funnel (|z| >= pi/2, where
  // tan would wrap) keeps its previous transform values and only its z is written.
  double inverse_width[6], epsilon[6], T[6], d_upper[6], d_lower[6], Psi[6];
  for (int i = 0; i < 6; ++i) {
    // z by division: e on a funnel bound gives |z| = pi/2 exactly (a breach)
    const double width = f.upper(i) - f.lower(i);
    inverse_width[i] = 1.0 / width;
    out.z(i) = 0.5 * kPi * (2.0 * e(i) - f.upper(i) - f.lower(i)) / width;
  }
  vmath::map<vmath::Function::tan_half_period, 6>(out.z.data(), epsilon);
  for (int i = 0; i < 6; ++i) {
    const double scale = kPi * (1.0 + epsilon[i] * epsilon[i]) * inverse_width[i];  // pi sec^2/w
    T[i] = scale;
    d_upper[i] = scale * (f.lower(i) - e(i)) * inverse_width[i];
    d_lower[i] = scale * (e(i) - f.upper(i)) * inverse_width[i];
    Psi[i] = d_upper[i] * f.upper_dot(i) + d_lower[i] * f.lower_dot(i);
  }
  // Selects, not branches: the loop vectorises and the results are stored in whole vectors,
  // which the readers' vector loads take forwarded (scalar stores would make them wait).
  bool inside[6];
  for (int i = 0; i < 6; ++i) {
    inside[i] = std::abs(out.z(i)) < 0.5 * kPi;
    out.epsilon(i) = inside[i] ? epsilon[i] : out.epsilon(i);
    out.T(i) = inside[i] ? T[i] : out.T(i);
    out.d_eps_d_upper(i) = inside[i] ? d_upper[i] : out.d_eps_d_upper(i);
    out.d_eps_d_lower(i) = inside[i] ? d_lower[i] : out.d_eps_d_lower(i);
    out.Psi(i) = inside[i] ? Psi[i] : out.Psi(i);
  }
  for (int i = 0; i < 6; ++i)
    if (!inside[i]) return i;
  return -1;
}

Vector6 ErrorTransform::inverse(const Vector6& epsilon, const FunnelState& f) {
  Vector6 e;
  for (int i = 0; i < 6; ++i)
    e(i) =
        (f.upper(i) - f.lower(i)) / kPi * std::atan(epsilon(i)) + 0.5 * (f.upper(i) + f.lower(i));
  return e;
}

}  // namespace auvfunnel

#include "auvfunnel/funnel.hpp"

#include "control/funnel_generic.hpp"
#include "numerics/vector_math.hpp"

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
  generic::funnel_evaluate(parameters_, t, out);
}

int ErrorTransform::evaluate(const Vector6& e, const FunnelState& f, TransformState& out) {
  bool inside[6];
  generic::transform_error(e, f, out, inside);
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

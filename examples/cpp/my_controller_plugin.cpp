//! The controller of my_controller.cpp as a plugin: auvfunnel runs it without Python bindings,
//!   af.PluginController("build/example/libmy_controller_plugin.so", "100 300")
//!   auvfunnel bench quick-v1 --controller build/example/libmy_controller_plugin.so
//! The options are "K_P K_D" (default "100 300").
#include <auvfunnel/plugin.hpp>
#include <sstream>
#include <stdexcept>

#include "finite_difference_pd.hpp"

namespace {

FiniteDifferencePd* make(const std::string& options) {
  double kp = 100.0, kd = 300.0;
  if (!options.empty()) {
    std::istringstream in(options);
    std::string rest;
    if (!(in >> kp >> kd) || (in >> rest))
      throw std::invalid_argument("options: expected \"K_P K_D\" (two numbers), got \"" + options +
                                  "\"");
  }
  return new FiniteDifferencePd(kp, kd);
}

}  // namespace

AUVFUNNEL_CONTROLLER_PLUGIN_FACTORY(make)

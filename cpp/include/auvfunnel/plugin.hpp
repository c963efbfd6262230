//! A controller in a shared library of its own: written against this C++ API, built with the
//! installed CMake package, and run by auvfunnel (`af.PluginController(path)`, `auvfunnel bench
//! SUITE --controller path.so`) without Python bindings (docs/controllers.md, "A controller in
//! C++ only").
//!
//! In the plugin, one line after the controller's class:
//!
//!     AUVFUNNEL_CONTROLLER_PLUGIN(MyController)
//!
//! (the class made with its constructor taking `const std::string& options`, or with none), or
//! `AUVFUNNEL_CONTROLLER_PLUGIN_FACTORY(f)` with a function `Controller* f(const std::string&)`.
//! The library then exports four C symbols: the layout of the types that cross the boundary
//! (checked against the loader's before anything else is called), create, destroy, and the
//! message of the last failed create.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <type_traits>

#include "auvfunnel/closed_loop.hpp"
#include "auvfunnel/controller.hpp"

namespace auvfunnel {

//! What a plugin and its loader must agree on: the interface's version and the layout of the
//! types passed between them (a plugin built against other headers, another Eigen alignment or
//! another C++ string ABI would read them wrongly).
struct PluginAbi {
  std::uint32_t interface_version = 1;  //!< of Controller, Measurement and this struct
  std::uint32_t scenario_size = 0;      //!< sizeof(Scenario) [bytes]
  std::uint32_t measurement_size = 0;   //!< sizeof(Measurement) [bytes]
  std::uint32_t controller_size = 0;    //!< sizeof(Controller) [bytes]
  std::uint32_t eigen_alignment = 0;    //!< EIGEN_MAX_STATIC_ALIGN_BYTES [bytes]
  std::uint32_t eigen_version = 0;      //!< world * 10000 + major * 100 + minor
  std::uint32_t cxx11_string_abi = 0;   //!< _GLIBCXX_USE_CXX11_ABI (0 elsewhere)
};

//! The layout as this translation unit sees it (the plugin's and the loader's are compared).
inline PluginAbi plugin_abi() {
  PluginAbi a;
  a.scenario_size = std::uint32_t(sizeof(Scenario));
  a.measurement_size = std::uint32_t(sizeof(Measurement));
  a.controller_size = std::uint32_t(sizeof(Controller));
  a.eigen_alignment = std::uint32_t(EIGEN_MAX_STATIC_ALIGN_BYTES);
  a.eigen_version =
      std::uint32_t(EIGEN_WORLD_VERSION * 10000 + EIGEN_MAJOR_VERSION * 100 + EIGEN_MINOR_VERSION);
#if defined(_GLIBCXX_USE_CXX11_ABI)
  a.cxx11_string_abi = std::uint32_t(_GLIBCXX_USE_CXX11_ABI);
#endif
  return a;
}

//! A controller loaded from a plugin library: the plugin's controller behind this class, which
//! keeps the library loaded while it lives and can make a fresh one (copy, pickle: the path and
//! the options). Misuse (no such file, not a plugin, another layout, a create that fails) is
//! std::invalid_argument naming the library and what is wrong.
class PluginController : public Controller {
 public:
  //! path: the shared library (dlopen's search rules where it has no '/'); options: handed to
  //! the plugin's constructor or factory as they are.
  explicit PluginController(std::string path, std::string options = "");
  //! Not copyable: a copy would share the plugin controller's states (make a new one instead).
  PluginController(const PluginController&) = delete;
  PluginController& operator=(const PluginController&) = delete;
  const std::string& path() const { return path_; }
  const std::string& options() const { return options_; }
  std::string name() const override { return inner_->name(); }
  void reset(const Scenario& scenario) override { inner_->reset(scenario); }
  Vector6 update(double t, const Measurement& measurement) override {
    return inner_->update(t, measurement);
  }
  bool enforces_funnel() const override { return inner_->enforces_funnel(); }

 private:
  std::string path_, options_;
  std::shared_ptr<Controller> inner_;
};

namespace internal {
template <class T>
Controller* make_plugin_controller(const std::string& options) {
  if constexpr (std::is_constructible_v<T, const std::string&>)
    return new T(options);
  else
    return new T();
}
}  // namespace internal

}  // namespace auvfunnel

#if defined(_WIN32)
#define AUVFUNNEL_PLUGIN_EXPORT extern "C" __declspec(dllexport)
#else
#define AUVFUNNEL_PLUGIN_EXPORT extern "C" __attribute__((visibility("default")))
#endif

//! The four exported symbols of a plugin whose controllers `factory(options)` makes.
#define AUVFUNNEL_CONTROLLER_PLUGIN_FACTORY(factory)                                              \
  namespace {                                                                                     \
  thread_local std::string auvfunnel_plugin_error_message;                                        \
  }                                                                                               \
  AUVFUNNEL_PLUGIN_EXPORT void auvfunnel_plugin_abi(::auvfunnel::PluginAbi* out) {                \
    *out = ::auvfunnel::plugin_abi();                                                             \
  }                                                                                               \
  AUVFUNNEL_PLUGIN_EXPORT ::auvfunnel::Controller* auvfunnel_plugin_create(const char* options) { \
    try {                                                                                         \
      return factory(std::string(options == nullptr ? "" : options));                             \
    } catch (const std::exception& error) {                                                       \
      auvfunnel_plugin_error_message = error.what();                                              \
    } catch (...) {                                                                               \
      auvfunnel_plugin_error_message = "an exception that is not a std::exception";               \
    }                                                                                             \
    return nullptr;                                                                               \
  }                                                                                               \
  AUVFUNNEL_PLUGIN_EXPORT void auvfunnel_plugin_destroy(::auvfunnel::Controller* controller) {    \
    delete controller;                                                                            \
  }                                                                                               \
  AUVFUNNEL_PLUGIN_EXPORT const char* auvfunnel_plugin_error() {                                  \
    return auvfunnel_plugin_error_message.c_str();                                                \
  }

//! The plugin of a controller class (made with `T(const std::string& options)` or `T()`).
#define AUVFUNNEL_CONTROLLER_PLUGIN(T) \
  AUVFUNNEL_CONTROLLER_PLUGIN_FACTORY(::auvfunnel::internal::make_plugin_controller<T>)

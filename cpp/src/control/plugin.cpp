// Loading a controller plugin (auvfunnel/plugin.hpp): dlopen, the layout check, create.
#include "auvfunnel/plugin.hpp"

#include <stdexcept>
#include <utility>

#if !defined(_WIN32)
#include <dlfcn.h>
#endif

namespace auvfunnel {

namespace {

using AbiFunction = void (*)(PluginAbi*);
using CreateFunction = Controller* (*)(const char*);
using DestroyFunction = void (*)(Controller*);
using ErrorFunction = const char* (*)();

[[noreturn]] void refuse(const std::string& path, const std::string& what) {
  throw std::invalid_argument("controller plugin " + path + ": " + what);
}

std::string abi_mismatch(const PluginAbi& plugin, const PluginAbi& here) {
  const std::pair<const char*, std::pair<std::uint32_t, std::uint32_t>> fields[] = {
      {"interface_version", {plugin.interface_version, here.interface_version}},
      {"sizeof(Scenario)", {plugin.scenario_size, here.scenario_size}},
      {"sizeof(Measurement)", {plugin.measurement_size, here.measurement_size}},
      {"sizeof(Controller)", {plugin.controller_size, here.controller_size}},
      {"EIGEN_MAX_STATIC_ALIGN_BYTES", {plugin.eigen_alignment, here.eigen_alignment}},
      {"Eigen version", {plugin.eigen_version, here.eigen_version}},
      {"_GLIBCXX_USE_CXX11_ABI", {plugin.cxx11_string_abi, here.cxx11_string_abi}},
  };
  std::string out;
  for (const auto& f : fields)
    if (f.second.first != f.second.second)
      out += std::string(out.empty() ? "" : ", ") + f.first + " " + std::to_string(f.second.first) +
             " in the plugin, " + std::to_string(f.second.second) + " here";
  return out;
}

}  // namespace

PluginController::PluginController(std::string path, std::string options)
    : path_(std::move(path)), options_(std::move(options)) {
#if defined(_WIN32)
  refuse(path_, "plugins are not supported on Windows yet");
#else
  if (path_.empty()) refuse("''", "the path is empty");
  // RTLD_LOCAL: the plugin's own copy of the library's symbols stays its own
  void* handle = dlopen(path_.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    const char* why = dlerror();
    refuse(path_, std::string("cannot be loaded (") + (why ? why : "dlopen failed") + ")");
  }
  std::shared_ptr<void> library(handle, [](void* h) { dlclose(h); });
  auto symbol = [&](const char* name) {
    void* s = dlsym(handle, name);
    if (s == nullptr)
      refuse(path_,
             std::string("is not an auvfunnel controller plugin (no symbol ") + name +
                 "; AUVFUNNEL_CONTROLLER_PLUGIN(YourClass) in one of its sources makes them)");
    return s;
  };
  const auto abi = reinterpret_cast<AbiFunction>(symbol("auvfunnel_plugin_abi"));
  const auto create = reinterpret_cast<CreateFunction>(symbol("auvfunnel_plugin_create"));
  const auto destroy = reinterpret_cast<DestroyFunction>(symbol("auvfunnel_plugin_destroy"));
  const auto error = reinterpret_cast<ErrorFunction>(symbol("auvfunnel_plugin_error"));
  PluginAbi theirs;
  abi(&theirs);
  const std::string mismatch = abi_mismatch(theirs, plugin_abi());
  if (!mismatch.empty())
    refuse(path_, "was built against other auvfunnel headers or settings (" + mismatch +
                      "): rebuild it against this installation (auvfunnel.cmake_dir())");
  Controller* made = create(options_.c_str());
  if (made == nullptr) refuse(path_, std::string("could not make its controller: ") + error());
  // destroyed by the plugin's own code, then the library closed (the deleter holds it)
  inner_ = std::shared_ptr<Controller>(made, [destroy, library](Controller* c) { destroy(c); });
#endif
}

}  // namespace auvfunnel

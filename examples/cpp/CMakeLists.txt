# A user's own C++ project on the installed auvfunnel package:
#   cmake -S examples/cpp -B build/example \
#         -Dauvfunnel_DIR="$(python -c 'import auvfunnel; print(auvfunnel.cmake_dir())')"
#   cmake --build build/example && build/example/my_controller
cmake_minimum_required(VERSION 3.18)
project(my_auvfunnel_controller LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(auvfunnel CONFIG REQUIRED)
add_executable(my_controller my_controller.cpp)
target_link_libraries(my_controller PRIVATE auvfunnel::auvfunnel_core)

# The same controller as a plugin library that auvfunnel loads (af.PluginController, auvfunnel
# bench --controller path.so): no Python bindings to write.
add_library(my_controller_plugin MODULE my_controller_plugin.cpp)
target_link_libraries(my_controller_plugin PRIVATE auvfunnel::auvfunnel_core)

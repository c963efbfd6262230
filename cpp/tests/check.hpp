//! \file check.hpp
//! \brief A minimal assertion helper for the C++ tests (no third-party framework).
#pragma once

#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

namespace check {

inline int& failures() {
  static int count = 0;
  return count;
}

inline void expect(bool condition, const char* what, const char* file, int line) {
  if (!condition) {
    ++failures();
    std::printf("  FAILED %s:%d: %s\n", file, line, what);
  }
}

struct Test {
  const char* name;
  std::function<void()> body;
};

inline std::vector<Test>& registry() {
  static std::vector<Test> tests;
  return tests;
}

struct Register {
  Register(const char* name, std::function<void()> body) { registry().push_back({name, body}); }
};

//! Runs every registered test; prints the plain closing line "N passed, N failed".
inline int run_all() {
  int passed = 0, failed = 0;
  for (const Test& t : registry()) {
    const int before = failures();
    try {
      t.body();
    } catch (const std::exception& e) {
      ++failures();
      std::printf("  FAILED %s: exception %s\n", t.name, e.what());
    }
    const bool ok = failures() == before;
    std::printf("%s %s\n", ok ? "ok    " : "FAILED", t.name);
    (ok ? passed : failed)++;
  }
  std::printf("%d passed, %d failed\n", passed, failed);
  return failed == 0 ? 0 : 1;
}

}  // namespace check

#define CHECK(cond) ::check::expect((cond), #cond, __FILE__, __LINE__)
#define TEST_CASE(name)                                   \
  static void name();                                     \
  static ::check::Register register_##name(#name, &name); \
  static void name()

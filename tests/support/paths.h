// Where tests find the shared test data and the built tools (set by tests/CMakeLists.txt).
#pragma once

#include <filesystem>

#ifndef PROBE_SHARED_DATA
#error "PROBE_SHARED_DATA must be defined by the build"
#endif

namespace probe::test {

// ../shared/data beside the checkout. Tests that need it fail, not skip, when it is missing.
inline std::filesystem::path sharedData() { return PROBE_SHARED_DATA; }

}  // namespace probe::test

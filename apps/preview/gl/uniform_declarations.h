// The uniform names a GLSL source declares, read from its text (no GL): what Program checks a
// set() against, so that a misspelt name throws while one a variant or a driver left inactive is
// skipped. No GL context needed; its own fuzz target (tests/fuzz/fuzz_glsl_uniforms.cpp).
#pragma once

#include <set>
#include <string>

namespace probe::preview::gl {

// The names that `uniform` declarations of a GLSL source declare (arrays by their bare name;
// uniform blocks' members are not set one by one and are left out), in any #if branch.
std::set<std::string> declaredUniforms(const std::string& source);

}  // namespace probe::preview::gl

// One callable out of several lambdas, for std::visit over the library's variants (a probe's
// source is an image in a layout or a cube map): each alternative gets its own lambda.
#pragma once

namespace probe {

template <class... F>
struct Overloaded : F... {
  using F::operator()...;
};
// Clang 14 does not deduce aggregate template arguments by itself.
template <class... F>
Overloaded(F...) -> Overloaded<F...>;

}  // namespace probe

// The parity tests of probe's own readers against OpenImageIO's (exr_parity_test,
// png_parity_test): two descriptions of one file compared field by field, and the attributes
// printed when they differ.
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "core/oiio_module.h"

namespace probe::test {

inline std::string describe(const AttributeValue& v) {
  return std::visit(
      [](const auto& x) {
        if constexpr (std::is_same_v<std::decay_t<decltype(x)>, std::string>)
          return "\"" + x + "\"";
        else
          return std::to_string(x);
      },
      v);
}

inline std::string describe(const std::vector<Attribute>& attributes) {
  std::string s;
  for (const Attribute& a : attributes) s += "  " + a.name + " = " + describe(a.value) + "\n";
  return s;
}

// `ours` (named `reader`) and OpenImageIO's `theirs` describe the file alike: every field, and
// the attributes by name, value and order.
inline void expectSameSpec(const detail::oiio::Spec& ours, const detail::oiio::Spec& theirs,
                           const char* reader) {
  EXPECT_EQ(ours.format, theirs.format);
  EXPECT_EQ(ours.x, theirs.x);
  EXPECT_EQ(ours.y, theirs.y);
  EXPECT_EQ(ours.width, theirs.width);
  EXPECT_EQ(ours.height, theirs.height);
  EXPECT_EQ(ours.channels, theirs.channels);
  EXPECT_EQ(ours.channelNames, theirs.channelNames);
  EXPECT_EQ(ours.alphaChannel, theirs.alphaChannel);
  EXPECT_EQ(ours.pixelType, theirs.pixelType)
      << pixelTypeName(ours.pixelType) << " against " << pixelTypeName(theirs.pixelType);
  EXPECT_EQ(ours.bitsPerSample, theirs.bitsPerSample);
  EXPECT_EQ(ours.subimages, theirs.subimages);
  EXPECT_EQ(ours.tileWidth, theirs.tileWidth);
  EXPECT_EQ(ours.tileHeight, theirs.tileHeight);
  EXPECT_EQ(ours.deep, theirs.deep);
  bool same = ours.attributes.size() == theirs.attributes.size();
  for (std::size_t i = 0; same && i < ours.attributes.size(); ++i)
    same = ours.attributes[i].name == theirs.attributes[i].name &&
           ours.attributes[i].value == theirs.attributes[i].value;
  EXPECT_TRUE(same) << reader << ":\n"
                    << describe(ours.attributes) << "OpenImageIO:\n"
                    << describe(theirs.attributes);
}

}  // namespace probe::test

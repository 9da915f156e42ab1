// Named metadata carried with an image between files (EXR header attributes, EXIF, ...).
// Only scalar values are kept: int, float and string. Names compare case-insensitively,
// as OpenImageIO's do.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace probe {

using AttributeValue = std::variant<int, float, std::string>;

// ASCII case-insensitive equality: how attribute names compare (and the OpenEXR reader's and
// writer's channel, format and compression names).
bool equalsIgnoreCase(std::string_view a, std::string_view b);

struct Attribute {
  std::string name;
  AttributeValue value;
};

class Attributes {
 public:
  // Sets (replacing any attribute of the same name, case-insensitively) or adds.
  void set(std::string_view name, AttributeValue value);
  const AttributeValue* find(std::string_view name) const;
  bool erase(std::string_view name);

  // The value as a number when it is an int or float attribute.
  std::optional<double> number(std::string_view name) const;
  std::optional<std::string> string(std::string_view name) const;

  const std::vector<Attribute>& items() const noexcept { return items_; }
  bool empty() const noexcept { return items_.empty(); }
  std::size_t size() const noexcept { return items_.size(); }

 private:
  std::vector<Attribute> items_;
};

}  // namespace probe

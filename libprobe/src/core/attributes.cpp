#include "probe/core/attributes.h"

#include <algorithm>
#include <cctype>

namespace probe {
bool equalsIgnoreCase(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

void Attributes::set(std::string_view name, AttributeValue value) {
  for (auto& item : items_) {
    if (equalsIgnoreCase(item.name, name)) {
      item.value = std::move(value);
      return;
    }
  }
  items_.push_back({std::string(name), std::move(value)});
}

const AttributeValue* Attributes::find(std::string_view name) const {
  for (const auto& item : items_) {
    if (equalsIgnoreCase(item.name, name)) return &item.value;
  }
  return nullptr;
}

bool Attributes::erase(std::string_view name) {
  const auto it = std::find_if(items_.begin(), items_.end(),
                               [&](const Attribute& a) { return equalsIgnoreCase(a.name, name); });
  if (it == items_.end()) return false;
  items_.erase(it);
  return true;
}

std::optional<double> Attributes::number(std::string_view name) const {
  const AttributeValue* v = find(name);
  if (!v) return std::nullopt;
  if (const int* i = std::get_if<int>(v)) return *i;
  if (const float* f = std::get_if<float>(v)) return *f;
  return std::nullopt;
}

std::optional<std::string> Attributes::string(std::string_view name) const {
  const AttributeValue* v = find(name);
  if (!v) return std::nullopt;
  if (const auto* s = std::get_if<std::string>(v)) return *s;
  return std::nullopt;
}

}  // namespace probe

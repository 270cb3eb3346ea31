// Enums for modes, each mapped to its names in one place: the table beside the enum,
//
//   enum class Frame { kObject, kCloud };
//   template <> struct EnumTable<Frame> {
//     static constexpr std::pair<Frame, const char*> kNames[] = {{Frame::kObject, "object"}, ...};
//   };
//
// Recipes, files and messages go through these names, so the bytes of a resolved recipe, a
// fingerprint or a file attribute are the names, never the enum's integer.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "core/error.h"

namespace ngdf {

template <class E>
struct EnumTable;

template <class E>
concept NamedEnum = requires {
  EnumTable<E>::kNames;
};

template <NamedEnum E>
const char* EnumName(E value) {
  for (const auto& [entry, name] : EnumTable<E>::kNames)
    if (entry == value) return name;
  NGDF_CHECK(false, "enum value " << static_cast<int>(value) << " has no name");
  return "";
}

template <NamedEnum E>
std::optional<E> FindEnum(std::string_view name) {
  for (const auto& [entry, entry_name] : EnumTable<E>::kNames)
    if (name == entry_name) return entry;
  return std::nullopt;
}

// "a, b or c".
template <NamedEnum E>
std::string EnumChoices() {
  std::string out;
  const size_t count = std::size(EnumTable<E>::kNames);
  for (size_t i = 0; i < count; ++i) {
    if (i > 0) out += i + 1 == count ? " or " : ", ";
    out += EnumTable<E>::kNames[i].second;
  }
  return out;
}

// The enum named `name`; otherwise InputError "<what> must be a, b or c, got 'x'".
template <NamedEnum E>
E ParseEnum(std::string_view name, std::string_view what) {
  const std::optional<E> value = FindEnum<E>(name);
  NGDF_CHECK_INPUT(value.has_value(), what << " must be " << EnumChoices<E>() << ", got '" << name << "'");
  return *value;
}

}  // namespace ngdf

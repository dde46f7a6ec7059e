// Enum <-> string tables: the one way the core names its enums (tag types, mobile status,
// constraint actions, interpolation modes, root motion) for the tags JSON, the report and the
// bindings. Each enum's header declares its Name / Parse pair; its .cc holds the table.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "mimic/base/status.h"

namespace mimic {

template <class E, size_t N>
using EnumNames = std::array<std::pair<E, const char*>, N>;

// The name of `value` in `table`, "?" when it is not there (a value cast from a bad int).
template <class E, size_t N>
const char* EnumName(const EnumNames<E, N>& table, E value) {
  for (const auto& [e, name] : table) {
    if (e == value) return name;
  }
  return "?";
}

// Every name of `table`, in its order (what the bindings export, so Python never re-lists them).
template <class E, size_t N>
std::vector<std::string> EnumNameList(const EnumNames<E, N>& table) {
  std::vector<std::string> names;
  for (const auto& entry : table) names.emplace_back(entry.second);
  return names;
}

// The value named `name`; refuses any other name: "<what> must be 'a', 'b' or 'c', got 'x'".
template <class E, size_t N>
Status ParseEnum(const EnumNames<E, N>& table, const std::string& name, const char* what, E* out) {
  std::string choices;
  for (size_t i = 0; i < N; ++i) {
    if (name == table[i].second) {
      *out = table[i].first;
      return Status::Ok();
    }
    choices += (i == 0 ? "'" : (i + 1 == N ? " or '" : ", '")) + std::string(table[i].second) + "'";
  }
  return Status::Invalid(std::string(what) + " must be " + choices + ", got '" + name + "'");
}

}  // namespace mimic

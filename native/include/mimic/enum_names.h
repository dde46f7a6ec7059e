// Enum <-> name tables: one parser for every settings enum the bindings and files name.
#pragma once

#include <cstddef>
#include <string>

#include "mimic/status.h"

namespace mimic {

// Finds `name` among name_of(values[i]); refuses anything else with "<what> must be 'a', 'b'
// or 'c', got '<name>'".
template <class E, size_t N>
Status ParseEnumName(const std::string& name, const E (&values)[N], const char* (*name_of)(E), const char* what,
                     E* out) {
  std::string choices;
  for (size_t i = 0; i < N; ++i) {
    if (name == name_of(values[i])) {
      *out = values[i];
      return Status::Ok();
    }
    choices += (i == 0 ? "'" : (i + 1 == N ? " or '" : ", '")) + std::string(name_of(values[i])) + "'";
  }
  return Status::Invalid(std::string(what) + " must be " + choices + ", got '" + name + "'");
}

}  // namespace mimic

// Status and Result: how every stage of the core says why it refused its input.
#pragma once

#include <string>
#include <utility>

namespace mimic {

enum class StatusCode {
  kOk = 0,
  kInvalidArgument,  // caller's data is malformed (wrong sizes, NaN, bad indices)
  kParseError,       // a file's text does not follow its format; message names the line
  kIoError,          // a file could not be opened, read or written
  kNotFound,         // a named bone, joint or tag does not exist
};

// A code plus a one-line, human-readable message naming the culprit.
struct Status {
  StatusCode code = StatusCode::kOk;
  std::string message;

  bool ok() const { return code == StatusCode::kOk; }
  static Status Ok() { return {}; }
  static Status Invalid(std::string msg) { return {StatusCode::kInvalidArgument, std::move(msg)}; }
  static Status Parse(std::string msg) { return {StatusCode::kParseError, std::move(msg)}; }
  static Status Io(std::string msg) { return {StatusCode::kIoError, std::move(msg)}; }
  static Status NotFound(std::string msg) { return {StatusCode::kNotFound, std::move(msg)}; }
};

// A value or the reason there is none. `value` is only meaningful when `status.ok()`.
template <class T>
struct Result {
  Status status;
  T value{};

  bool ok() const { return status.ok(); }
  Result() = default;
  Result(T v) : value(std::move(v)) {}        // NOLINT: implicit on purpose
  Result(Status s) : status(std::move(s)) {}  // NOLINT: implicit on purpose
};

}  // namespace mimic

// The one error type of pfmc's libraries: what went wrong, in words that name
// the file (and JSON pointer) concerned, and which kind of failure it is. The
// command line maps the kind to its exit code in one place (app/main.cpp).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace pfmc {

enum class ErrorKind : std::uint8_t {
  bad_input,  ///< a bad file, option or output folder the user can fix: nothing was clobbered
  runtime,    ///< I/O or a tool failing at run time (a file that cannot be written, the figures' script)
};

class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, const std::string& what) : std::runtime_error(what), kind_(kind) {}
  ErrorKind kind() const { return kind_; }
  /// A line said after the error's own, unprefixed (e.g. "file: 3 problem(s)").
  const std::string& note() const { return note_; }
  void set_note(std::string note) { note_ = std::move(note); }

 private:
  ErrorKind kind_;
  std::string note_;
};

}  // namespace pfmc

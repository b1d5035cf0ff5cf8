#pragma once
// Errors a user can cause (a bad file, a bad constraint). The message names the file and the problem;
// the CLI and the editor catch it at their boundary and show it.
#include <stdexcept>
#include <string>

namespace arap {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace arap

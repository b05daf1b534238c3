// Bad user input: a config, JSON document or argument that is missing, malformed or out of
// range. The message names the file, the key and what was expected; the CLI turns it into
// exit code 2.
#ifndef FLEETRHC_IO_INPUT_ERROR_H_
#define FLEETRHC_IO_INPUT_ERROR_H_

#include <stdexcept>
#include <string>

namespace fleetrhc {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

// An output that could not be written once the work was done (a full disk, an I/O error). The
// file it would have replaced is intact; the CLI reports it and exits with code 1.
class OutputError : public std::runtime_error {
 public:
  explicit OutputError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace fleetrhc

#endif  // FLEETRHC_IO_INPUT_ERROR_H_

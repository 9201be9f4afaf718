// fogmap: the one error type of the library.
#pragma once
#include <stdexcept>
#include <string>

namespace fogmap {

// What went wrong, in words a user can act on. The CLI maps `kind` to an
// exit code (see cli/exit_codes.h) and prints `what()`.
class Error : public std::runtime_error {
public:
    enum class Kind {
        InvalidArgument,  // a parameter outside its domain (usage error)
        UnreadableInput,  // a file that cannot be opened or decoded
        BadInput,         // a file that was read but whose content is unusable
        OutputFailure,    // a file that cannot be written
    };
    Error(Kind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
    Kind kind() const { return kind_; }

private:
    Kind kind_;
};

[[noreturn]] inline void throw_invalid(const std::string& message) {
    throw Error(Error::Kind::InvalidArgument, message);
}

}  // namespace fogmap

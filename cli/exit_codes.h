// Exit codes of every fogmap command (documented in man/fogmap.1).
#pragma once
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>

#include "core/error.h"

namespace fogmap::cli {
enum ExitCode : int {
    kExitOk = 0,
    kExitInternal = 1,    // a bug or an unexpected failure
    kExitUsage = 2,       // bad flag, missing or out-of-range argument
    kExitUnreadable = 3,  // an input file that cannot be opened or decoded
    kExitBadInput = 4,    // an input whose content is unusable (shape, NaN, cube map...)
    kExitOutput = 5,      // an output that cannot be written
};

// The exit code of a library error.
inline int exit_code_for(Error::Kind kind) {
    switch (kind) {
        case Error::Kind::InvalidArgument: return kExitUsage;
        case Error::Kind::UnreadableInput: return kExitUnreadable;
        case Error::Kind::BadInput: return kExitBadInput;
        case Error::Kind::OutputFailure: return kExitOutput;
    }
    return kExitInternal;
}

// Flushes std::cout and stdout; false (and a message naming `program`) if
// anything written to standard output was lost (a full disk, /dev/full, a
// closed pipe).
inline bool flush_stdout(const std::string& program) {
    std::cout.flush();
    errno = 0;
    const bool ok = std::cout.good() && std::fflush(stdout) == 0 && !std::ferror(stdout);
    if (!ok) std::cerr << program << ": cannot write to standard output" << (errno ? std::string(": ") + std::strerror(errno) : std::string()) << "\n";
    return ok;
}
}  // namespace fogmap::cli

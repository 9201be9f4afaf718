// Exit codes of every fogmap command (documented in man/fogmap.1).
#pragma once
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
}  // namespace fogmap::cli

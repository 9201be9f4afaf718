// Exit codes of every fogmap command (documented in man/fogmap.1).
#pragma once

namespace fogmap::cli {
enum ExitCode : int {
    kExitOk = 0,
    kExitInternal = 1,    // a bug or an unexpected failure
    kExitUsage = 2,       // bad flag, missing or out-of-range argument
    kExitUnreadable = 3,  // an input file that cannot be opened or decoded
    kExitBadInput = 4,    // an input whose content is unusable (shape, NaN, cube map...)
    kExitOutput = 5,      // an output that cannot be written
};
}  // namespace fogmap::cli

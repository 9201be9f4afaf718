// Where a run's outputs go while it runs: a hidden folder inside the output
// folder. Each output is written there as soon as it is made (and its pixels
// released); only when the whole job has succeeded are they moved into
// place, so a failure leaves no partial output behind. The folder is locked
// for the run (a second run into it refuses), the partial folders of runs
// that died are removed, and this run's is removed if it is interrupted
// (io/output_safety.h).
#pragma once
#include <cstdint>
#include <filesystem>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "io/output_safety.h"

namespace fogmap {

class Staging {
public:
    // `earlier_set`: the files (relative to the folder) of the set already
    // there, which commit() removes where this set does not make them again.
    Staging(const std::filesystem::path& folder, std::set<std::string> earlier_set);
    Staging(const Staging&) = delete;
    Staging& operator=(const Staging&) = delete;
    ~Staging();

    // The staged path of `file` (relative to the output folder).
    std::string path(const std::string& file);
    // The files staged so far, with their sizes in bytes.
    std::vector<std::pair<std::string, std::uintmax_t>> manifest() const;
    // Moves the staged set into place and removes what the earlier set has
    // that this one does not: a folder holds one set. A signal waits for it
    // to finish (DeferInterrupts), so it never leaves a mixed folder.
    void commit();

private:
    void remove_earlier_set() const;

    FolderLock lock_;
    std::filesystem::path folder_, stage_;
    RemoveOnInterrupt remove_on_interrupt_;
    std::set<std::string> earlier_set_;
    std::vector<std::string> files_;
};

}  // namespace fogmap

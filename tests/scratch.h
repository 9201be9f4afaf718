// Temporary folders for tests: one per name and process, removed when the
// test program exits (also when a test fails; not when it crashes).
#pragma once
#include <unistd.h>

#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

namespace fogmap::test {

inline std::filesystem::path scratch_dir(const std::string& name) {
    namespace fs = std::filesystem;
    static struct Registry {
        std::vector<fs::path> dirs;
        ~Registry() {
            std::error_code ec;
            for (const fs::path& d : dirs) fs::remove_all(d, ec);
        }
    } registry;
    const fs::path p = fs::temp_directory_path() / ("fogmap_test_" + std::to_string(getpid()) + "_" + name);
    fs::remove_all(p);
    fs::create_directories(p);
    registry.dirs.push_back(p);
    return p;
}

}  // namespace fogmap::test

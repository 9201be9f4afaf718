#include "pipeline/staging.h"

#include <unistd.h>

#include <algorithm>

#include "core/error.h"

namespace fs = std::filesystem;

namespace fogmap {
namespace {
constexpr const char* kPartialPrefix = ".fogmap-partial-";
}

Staging::Staging(const fs::path& folder, std::set<std::string> earlier_set)
    : lock_(folder),
      folder_(folder),
      stage_(folder / (kPartialPrefix + std::to_string(getpid()))),
      remove_on_interrupt_(stage_),
      earlier_set_(std::move(earlier_set)) {
    remove_stale_partials(folder, kPartialPrefix);
    std::error_code ec;
    fs::remove_all(stage_, ec);
    fs::create_directories(stage_, ec);
    if (ec) throw Error(Error::Kind::OutputFailure, folder.string() + ": cannot write to the output folder: " + ec.message());
}

Staging::~Staging() {
    std::error_code ec;
    fs::remove_all(stage_, ec);
}

std::string Staging::path(const std::string& file) {
    const fs::path p = stage_ / file;
    std::error_code ec;
    fs::create_directories(p.parent_path(), ec);
    if (std::find(files_.begin(), files_.end(), file) == files_.end()) files_.push_back(file);  // a file made again is staged once
    return p.string();
}

std::vector<std::pair<std::string, std::uintmax_t>> Staging::manifest() const {
    std::vector<std::pair<std::string, std::uintmax_t>> files;
    for (const std::string& file : files_) {
        std::error_code ec;
        const auto bytes = fs::file_size(stage_ / file, ec);
        files.emplace_back(file, ec ? 0 : bytes);
    }
    return files;
}

void Staging::commit() {
    const DeferInterrupts defer;
    for (const std::string& file : files_) {
        const fs::path target = folder_ / file;
        std::error_code ec;
        fs::create_directories(target.parent_path(), ec);
        fs::rename(stage_ / file, target, ec);
        if (ec) throw Error(Error::Kind::OutputFailure, target.string() + ": cannot move into place: " + ec.message());
        if (target.parent_path() != folder_) sync_folder(target.parent_path());
    }
    remove_earlier_set();
    sync_folder(folder_);
    files_.clear();
}

void Staging::remove_earlier_set() const {
    const std::set<std::string> made(files_.begin(), files_.end());
    std::set<fs::path> subfolders;
    for (const std::string& file : earlier_set_) {
        if (made.count(file)) continue;
        // Only plain files inside the folder: a name that climbs out of it, or a link, is not the set's.
        const fs::path p = fs::path(file).lexically_normal();
        if (p.empty() || p.is_absolute() || *p.begin() == "..") continue;
        std::error_code ec;
        if (fs::is_regular_file(fs::symlink_status(folder_ / p, ec))) fs::remove(folder_ / p, ec);
        if (p.has_parent_path()) subfolders.insert(folder_ / p.parent_path());
    }
    for (const fs::path& sub : subfolders) {
        std::error_code ec;
        if (fs::is_directory(fs::symlink_status(sub, ec)) && fs::is_empty(sub, ec)) fs::remove(sub, ec);
    }
}

}  // namespace fogmap

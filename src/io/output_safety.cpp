#include "io/output_safety.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <set>
#include <thread>

#include "core/error.h"

namespace fs = std::filesystem;

namespace fogmap {
namespace {

[[noreturn]] void fail_os(const std::string& what) { throw Error(Error::Kind::OutputFailure, what + ": " + std::strerror(errno)); }

void sync_path(const fs::path& path, int flags) {
    const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
    if (fd < 0) fail_os(path.string() + ": cannot open to flush");
    const int rc = ::fsync(fd);
    const int saved = errno;
    ::close(fd);
    // A folder on a file system that cannot sync folders says EINVAL: nothing to do.
    if (rc != 0 && !(flags & O_DIRECTORY && (saved == EINVAL || saved == ENOTSUP))) {
        errno = saved;
        fail_os(path.string() + ": cannot flush to disk");
    }
}

struct Interrupts {
    // Recursive: a commit holding DeferInterrupts may register or drop paths.
    std::recursive_mutex mutex;
    std::multiset<std::pair<fs::path, bool>> paths;  // (path, is a partial output)
    std::string program = "fogmap";
};
Interrupts& interrupts() {
    static Interrupts* state = new Interrupts;  // never destroyed: the watcher may use it at exit
    return *state;
}

}  // namespace

void prepare_output_folder(const fs::path& folder) {
    std::error_code ec;
    fs::create_directories(folder, ec);
    if (!fs::is_directory(folder))
        throw Error(Error::Kind::OutputFailure, folder.string() + ": cannot create the output folder: " + (ec ? ec.message() : "a file of that name exists"));
    if (::access(folder.c_str(), W_OK) != 0) fail_os(folder.string() + ": cannot write to the output folder");
}

fs::path output_file_target(const fs::path& path) {
    std::error_code ec;
    fs::path target = path;
    const fs::file_status link = fs::symlink_status(path, ec);
    if (fs::is_symlink(link)) {
        // Write through the link: its final target is replaced, the link stays.
        target = fs::weakly_canonical(path, ec);
        if (ec) throw Error(Error::Kind::OutputFailure, path.string() + ": is a symbolic link that cannot be followed: " + ec.message());
    }
    const fs::file_status st = fs::status(target, ec);
    if (!fs::exists(st)) return target;
    if (fs::is_directory(st)) throw Error(Error::Kind::OutputFailure, path.string() + ": is a folder; give a file name");
    if (!fs::is_regular_file(st))
        throw Error(Error::Kind::OutputFailure, path.string() + ": is not a regular file (a device, FIFO or socket); fogmap never replaces one");
    return target;
}

void sync_file(const fs::path& path) { sync_path(path, O_RDONLY); }
void sync_folder(const fs::path& path) { sync_path(path.empty() ? fs::path(".") : path, O_RDONLY | O_DIRECTORY); }

void move_into_place(const fs::path& temp, const fs::path& target) {
    std::error_code ec;
    try {
        sync_file(temp);
    } catch (const Error& e) {
        fs::remove(temp, ec);
        throw Error(Error::Kind::OutputFailure, target.string() + ": cannot write: " + e.what());
    }
    fs::rename(temp, target, ec);
    if (ec) {
        fs::remove(temp, ec);
        throw Error(Error::Kind::OutputFailure, target.string() + ": cannot move into place: " + ec.message());
    }
    sync_folder(target.parent_path());
}

FolderLock::FolderLock(const fs::path& folder) : path_(folder / ".fogmap.lock") {
    fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) fail_os(folder.string() + ": cannot lock the output folder");
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
        char holder[32] = {0};
        const ssize_t n = ::pread(fd_, holder, sizeof holder - 1, 0);
        ::close(fd_);
        fd_ = -1;
        throw Error(Error::Kind::OutputFailure, folder.string() + ": another fogmap run" + (n > 0 ? " (pid " + std::string(holder) + ")" : std::string()) +
                                                    " is writing into this folder; wait for it or choose another output folder");
    }
    remove_on_interrupt_ = std::make_unique<RemoveOnInterrupt>(path_, false);
    const std::string pid = std::to_string(::getpid());
    if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
        // The pid is only a courtesy for the message of a second run.
    }
}

FolderLock::~FolderLock() {
    if (fd_ < 0) return;
    ::unlink(path_.c_str());  // while still held: a run waiting on it finds no file and makes its own
    ::close(fd_);
}

int remove_stale_partials(const fs::path& folder, const std::string& prefix) {
    int removed = 0;
    std::error_code ec;
    for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
        const std::string name = it->path().filename().string();
        if (name.compare(0, prefix.size(), prefix) != 0) continue;
        char* rest = nullptr;
        const long pid = std::strtol(name.c_str() + prefix.size(), &rest, 10);
        if (pid <= 0 || rest == name.c_str() + prefix.size()) continue;
        if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // alive (or not ours to judge)
        std::error_code rm;
        fs::remove_all(it->path(), rm);
        if (!rm) ++removed;
    }
    return removed;
}

void install_interrupt_cleanup(const std::string& program) {
    interrupts().program = program;
    std::signal(SIGXFSZ, SIG_IGN);
    sigset_t set;
    sigemptyset(&set);
    for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
        struct sigaction inherited {};
        if (sigaction(sig, nullptr, &inherited) == 0 && inherited.sa_handler == SIG_IGN) continue;  // nohup, or a background job's SIGINT
        sigaddset(&set, sig);
    }
    // Blocked here, so in every thread started from now on; only the watcher takes them.
    pthread_sigmask(SIG_BLOCK, &set, nullptr);
    std::thread([set] {
        int sig = 0;
        while (sigwait(&set, &sig) != 0) {
        }
        Interrupts& state = interrupts();
        std::lock_guard<std::recursive_mutex> lock(state.mutex);  // waits out a commit in progress
        bool removed_partial = false;
        for (const auto& [p, partial] : state.paths) {
            std::error_code ec;
            const bool had_content = fs::exists(fs::symlink_status(p, ec)) && !(fs::is_directory(p, ec) && fs::is_empty(p, ec));
            fs::remove_all(p, ec);
            removed_partial |= partial && had_content;
        }
        const std::string message = state.program + ": interrupted (" + strsignal(sig) + "); " +
                                    (removed_partial ? "partial outputs removed, earlier outputs left as they were" : "no partial output was left") + "\n";
        if (::write(STDERR_FILENO, message.data(), message.size()) < 0) {
        }
        ::_exit(128 + sig);
    }).detach();
}

RemoveOnInterrupt::RemoveOnInterrupt(fs::path path, bool partial_output) : path_(std::move(path)), partial_output_(partial_output) {
    std::lock_guard<std::recursive_mutex> lock(interrupts().mutex);
    interrupts().paths.insert({path_, partial_output_});
}

RemoveOnInterrupt::~RemoveOnInterrupt() {
    std::lock_guard<std::recursive_mutex> lock(interrupts().mutex);
    auto it = interrupts().paths.find({path_, partial_output_});
    if (it != interrupts().paths.end()) interrupts().paths.erase(it);
}

DeferInterrupts::DeferInterrupts() { interrupts().mutex.lock(); }
DeferInterrupts::~DeferInterrupts() { interrupts().mutex.unlock(); }

}  // namespace fogmap

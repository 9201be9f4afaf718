// What keeps a failed, interrupted or concurrent run from leaving a broken
// or mixed output set (docs/design.md section 10):
//  - every file is flushed to disk (fsync) before it is renamed into place,
//    and its folder after, so a crash after "done" cannot leave an empty
//    file under a final name;
//  - a run holds an advisory lock on its output folder, so a second run into
//    the same folder refuses instead of interleaving its files;
//  - partial outputs are registered for removal on SIGINT, SIGTERM and
//    SIGHUP (the process then exits 128 + the signal), and the partial
//    folders of processes that died (SIGKILL, a crash) are removed by the
//    next run into that folder.
#pragma once
#include <filesystem>
#include <memory>
#include <string>

namespace fogmap {

// Creates `folder` if missing and checks it can take files. Throws
// Error(OutputFailure) naming it: a file of that name, no permission.
void prepare_output_folder(const std::filesystem::path& folder);

// fsync of a file or a folder; throws Error(OutputFailure) with the OS reason.
void sync_file(const std::filesystem::path& path);
void sync_folder(const std::filesystem::path& path);

// The file a write to `path` must replace: `path` itself, or, where it is a
// symbolic link, the file it points to (the link is kept, never swapped for a
// file). Throws Error(OutputFailure) naming `path` where that is a folder, a
// device, a FIFO or a socket: those are never replaced. Call it before the
// work that makes the file too, so the refusal comes before the cost.
std::filesystem::path output_file_target(const std::filesystem::path& path);

// fsync(temp), rename(temp, target), fsync(target's folder). On failure the
// temp file is removed and Error(OutputFailure) names the target.
void move_into_place(const std::filesystem::path& temp, const std::filesystem::path& target);

// A path (file or folder) removed if the process is interrupted while this
// object lives.
class RemoveOnInterrupt {
public:
    // `partial_output` false for bookkeeping (a lock file): its removal is
    // not reported as "partial outputs removed".
    explicit RemoveOnInterrupt(std::filesystem::path path, bool partial_output = true);
    ~RemoveOnInterrupt();
    RemoveOnInterrupt(const RemoveOnInterrupt&) = delete;
    RemoveOnInterrupt& operator=(const RemoveOnInterrupt&) = delete;

private:
    std::filesystem::path path_;
    bool partial_output_;
};

// While one lives, an interruption waits: the watcher neither removes nor
// exits until it is gone. A commit of an output set (renames into place)
// holds one, so a signal lands before it (nothing changed) or after it (the
// new set complete), never in the middle.
class DeferInterrupts {
public:
    DeferInterrupts();
    ~DeferInterrupts();
    DeferInterrupts(const DeferInterrupts&) = delete;
    DeferInterrupts& operator=(const DeferInterrupts&) = delete;
};

// An exclusive advisory lock (flock) on `folder`/.fogmap.lock for the life of
// the object; the lock file is removed on release. Throws
// Error(OutputFailure) naming the folder (and the holder's pid) if another
// process holds it.
class FolderLock {
public:
    explicit FolderLock(const std::filesystem::path& folder);
    ~FolderLock();
    FolderLock(const FolderLock&) = delete;
    FolderLock& operator=(const FolderLock&) = delete;

private:
    std::filesystem::path path_;
    int fd_ = -1;
    std::unique_ptr<RemoveOnInterrupt> remove_on_interrupt_;
};

// Removes entries of `folder` named `prefix`<pid>[...] whose pid is no
// longer a running process. Returns how many were removed.
int remove_stale_partials(const std::filesystem::path& folder, const std::string& prefix);

// Call first thing in main, before any thread starts: SIGINT, SIGTERM and
// SIGHUP are then taken by one watcher thread, which removes every
// registered path and exits with 128 + the signal. A signal that was
// ignored when the process started (nohup, a shell's background job) stays
// ignored. SIGXFSZ is ignored, so a file-size limit fails the write (EFBIG,
// exit 5 as a full disk does) instead of killing the run. `program`
// prefixes its message.
void install_interrupt_cleanup(const std::string& program);

}  // namespace fogmap

// Runs an executable as a child process, as a user's shell would, with the
// faults the hardening tests need: a file-size limit (a full disk, as far as
// the child can tell: writes fail with EFBIG) and a signal after a delay.
#pragma once
#include <signal.h>
#include <sys/resource.h>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace fogmap::test {

struct Spawn {
    long file_size_limit = -1;  // bytes, -1: none
    int signal = 0;             // sent after `delay_ms`, 0: none
    int delay_ms = 0;
    std::function<bool()> ready = {};  // if set, the delay starts once it holds (polled; 30 s at most)
    std::vector<int> ignored = {};     // signals set to SIG_IGN before exec, as nohup or a shell's background job does
    std::string stdout_path = "/dev/null";
    long address_space_limit = -1;  // bytes (RLIMIT_AS), -1: none; a runaway allocation then fails instead of swamping the machine
    int timeout_ms = 0;             // SIGKILL after this long (the outcome then says timed_out), 0: none
    bool default_sigxfsz = false;  // with a limit: leave SIGXFSZ at its default (kills), as a shell with `ulimit -f` does
};

struct Outcome {
    int exit_code = -1;  // 128 + n for death by signal n, as a shell reports it
    std::string stderr_text;
    bool timed_out = false;
};

inline Outcome spawn(const std::string& exe, const std::vector<std::string>& args, const Spawn& how = {}) {
    char log_template[] = "/tmp/fogmap_spawn_XXXXXX";
    const int log = mkstemp(log_template);
    const pid_t pid = fork();
    if (pid == 0) {
        dup2(log, STDERR_FILENO);
        const int null = open(how.stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        dup2(null, STDOUT_FILENO);
        for (int sig : how.ignored) signal(sig, SIG_IGN);
        if (how.address_space_limit >= 0) {
            const rlimit limit{static_cast<rlim_t>(how.address_space_limit), static_cast<rlim_t>(how.address_space_limit)};
            setrlimit(RLIMIT_AS, &limit);
        }
        if (how.file_size_limit >= 0) {
            const rlimit limit{static_cast<rlim_t>(how.file_size_limit), static_cast<rlim_t>(how.file_size_limit)};
            setrlimit(RLIMIT_FSIZE, &limit);
            if (!how.default_sigxfsz) signal(SIGXFSZ, SIG_IGN);  // a write past the limit then fails with EFBIG, as on a full disk
        }
        std::vector<char*> argv{const_cast<char*>(exe.c_str())};
        for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
        argv.push_back(nullptr);
        execv(exe.c_str(), argv.data());
        _exit(127);
    }
    if (how.signal) {
        for (int i = 0; how.ready && !how.ready() && i < 3000; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
        std::this_thread::sleep_for(std::chrono::milliseconds(how.delay_ms));
        kill(pid, how.signal);
    }
    int status = 0;
    Outcome out;
    if (how.timeout_ms > 0) {
        const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(how.timeout_ms);
        while (waitpid(pid, &status, WNOHANG) == 0) {
            if (std::chrono::steady_clock::now() > end) {
                kill(pid, SIGKILL);
                waitpid(pid, &status, 0);
                out.timed_out = true;
                break;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
    } else {
        waitpid(pid, &status, 0);
    }
    out.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    std::ifstream f(log_template);
    std::stringstream ss;
    ss << f.rdbuf();
    out.stderr_text = ss.str();
    close(log);
    unlink(log_template);
    return out;
}

// A pid that belonged to a process which has exited (for stale leftovers).
inline pid_t dead_pid() {
    const pid_t pid = fork();
    if (pid == 0) _exit(0);
    int status;
    waitpid(pid, &status, 0);
    return pid;
}

}  // namespace fogmap::test

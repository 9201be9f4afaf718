// The programs' OpenMP threads sleep between parallel regions instead of
// spinning (docs/design.md section 16).
//
// libgomp reads OMP_WAIT_POLICY once, in its own initialiser, which runs
// before any code of ours: an OpenMP-using dependency of OpenImageIO loads
// it first, so neither main() nor a library constructor can set the
// variable in time, and a re-exec doubles the start-up. Unset, libgomp
// spins each idle thread for 300,000 iterations, so that two runs on one
// machine take each other's cores (two concurrent 1024x512 runs: 3.05-3.88 s
// each, against 1.88-2.15 s with the passive policy). These two functions
// interpose the C library's: they read the environment as it does, and
// answer PASSIVE for OMP_WAIT_POLICY when neither it nor GOMP_SPINCOUNT is
// set. A user's own setting of either is kept. The library does not carry
// this: a program that links it chooses its own policy.
#include <sys/auxv.h>

#include <cstring>

extern char** environ;

namespace {

const char* environment_value(const char* name) {
    const size_t n = std::strlen(name);
    for (char** entry = environ; entry && *entry; ++entry)
        if (std::strncmp(*entry, name, n) == 0 && (*entry)[n] == '=') return *entry + n + 1;
    return nullptr;
}

}  // namespace

extern "C" char* getenv(const char* name) noexcept {
    const char* value = environment_value(name);
    if (!value && std::strcmp(name, "OMP_WAIT_POLICY") == 0 && !environment_value("GOMP_SPINCOUNT")) value = "PASSIVE";
    return const_cast<char*>(value);
}

extern "C" char* secure_getenv(const char* name) noexcept { return getauxval(AT_SECURE) ? nullptr : getenv(name); }

// A small command-line parser: --name value, --name=value, -x value, --flag,
// positionals, and "--" before positionals that begin with a dash. A value
// option given twice, and an option where a value should be, are errors.
#pragma once
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace fogmap::cli {

struct OptionSpec {
    std::string name;      // without the leading dashes
    std::string value;     // placeholder for a value ("T"), empty for a flag
    std::string help;
    std::string alias = {};  // single-dash short form, e.g. "o" for -o
};

class ParsedArgs {
public:
    bool has(const std::string& name) const { return values_.count(name) || flags_.count(name); }
    std::optional<std::string> value(const std::string& name) const;
    const std::vector<std::string>& positional() const { return positional_; }

    // Typed accessors; errors name the flag.
    std::optional<double> number(const std::string& name) const;
    std::optional<int> integer(const std::string& name) const;
    std::vector<double> number_list(const std::string& name) const;
    // The non-empty items of a comma-separated value (empty if the flag is absent).
    std::vector<std::string> string_list(const std::string& name) const;

private:
    friend ParsedArgs parse_args(const std::vector<std::string>&, const std::vector<OptionSpec>&);
    std::map<std::string, std::string> values_;
    std::set<std::string> flags_;
    std::vector<std::string> positional_;
};

// Throws fogmap::Error(InvalidArgument) naming the unknown or incomplete flag.
ParsedArgs parse_args(const std::vector<std::string>& args, const std::vector<OptionSpec>& spec);

double parse_number(const std::string& flag, const std::string& text);
int parse_integer(const std::string& flag, const std::string& text);

// --threads N (1..1024), when given, set for the whole run (core/parallel.h).
void apply_threads_option(const ParsedArgs& args);

// The library names its parameters ("bands must lie in ...", "lobes: ...",
// "energy_tolerance must ..."): where an InvalidArgument error begins with
// the name of one of `spec`'s options (underscores for dashes), it is
// thrown again naming the flag ("--bands must lie in ..."); any other error
// is thrown again as it is. `renamed` maps a parameter to another flag (a
// shorthand the user gave instead).
[[noreturn]] void rethrow_naming_flags(const std::vector<OptionSpec>& spec, const std::map<std::string, std::string>& renamed = {});

// "  --name VALUE   help" lines for --help.
std::string format_options(const std::vector<OptionSpec>& spec);

}  // namespace fogmap::cli

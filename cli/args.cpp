#include "args.h"

#include <algorithm>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "core/error.h"
#include "core/parallel.h"

namespace fogmap::cli {

std::optional<std::string> ParsedArgs::value(const std::string& name) const {
    auto it = values_.find(name);
    if (it == values_.end()) return std::nullopt;
    return it->second;
}

std::optional<double> ParsedArgs::number(const std::string& name) const {
    auto v = value(name);
    if (!v) return std::nullopt;
    return parse_number("--" + name, *v);
}

std::optional<int> ParsedArgs::integer(const std::string& name) const {
    auto v = value(name);
    if (!v) return std::nullopt;
    return parse_integer("--" + name, *v);
}

std::vector<std::string> ParsedArgs::string_list(const std::string& name) const {
    std::vector<std::string> out;
    auto v = value(name);
    if (!v) return out;
    std::stringstream ss(*v);
    for (std::string item; std::getline(ss, item, ',');)
        if (!item.empty()) out.push_back(item);
    return out;
}

std::vector<double> ParsedArgs::number_list(const std::string& name) const {
    std::vector<double> out;
    auto v = value(name);
    if (!v) return out;
    std::stringstream ss(*v);
    std::string item;
    while (std::getline(ss, item, ',')) out.push_back(parse_number("--" + name, item));
    if (out.empty()) throw_invalid("--" + name + ": expected a comma-separated list of numbers");
    return out;
}

double parse_number(const std::string& flag, const std::string& text) {
    if (text == "inf" || text == "infinity") return INFINITY;
    errno = 0;
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size() || (errno == ERANGE && std::abs(v) >= 1.0) || std::isnan(v))  // underflow (5e-324) is a number
        throw_invalid(flag + ": expected a number, got '" + text + "'");
    return v;
}

int parse_integer(const std::string& flag, const std::string& text) {
    errno = 0;
    char* end = nullptr;
    const long v = std::strtol(text.c_str(), &end, 10);
    if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE || v < -2147483647L || v > 2147483647L)
        throw_invalid(flag + ": expected an integer, got '" + text + "'");
    return static_cast<int>(v);
}

ParsedArgs parse_args(const std::vector<std::string>& args, const std::vector<OptionSpec>& spec) {
    ParsedArgs parsed;
    auto find = [&](const std::string& name) -> const OptionSpec* {
        for (const auto& s : spec)
            if (s.name == name) return &s;
        return nullptr;
    };
    auto store = [&](const std::string& name, const std::string& shown, const std::string& value) {
        if (!parsed.values_.emplace(name, value).second) throw_invalid(shown + " is given twice");
    };
    // The value after a flag; refuses a missing one and another option in its place.
    auto next_value = [&](size_t& i, const std::string& shown, const OptionSpec& s) {
        if (i + 1 >= args.size()) throw_invalid(shown + " needs a value (" + s.value + ")");
        const std::string& v = args[i + 1];
        bool is_option = v.size() > 2 && v.compare(0, 2, "--") == 0;
        for (const auto& other : spec)
            if (!other.alias.empty() && v == "-" + other.alias) is_option = true;
        if (is_option) throw_invalid(shown + " needs a value (" + s.value + "), got the option " + v);
        return args[++i];
    };
    bool options_done = false;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        if (options_done) {
            parsed.positional_.push_back(a);
        } else if (a == "--") {
            options_done = true;  // everything after "--" is positional (a file named "-x")
        } else if (a.size() > 2 && a.compare(0, 2, "--") == 0) {
            std::string name = a.substr(2), inline_value;
            const bool has_inline = name.find('=') != std::string::npos;
            if (has_inline) {
                inline_value = name.substr(name.find('=') + 1);
                name = name.substr(0, name.find('='));
            }
            const OptionSpec* s = find(name);
            if (!s) throw_invalid("unknown option --" + name + " (see --help)");
            if (s->value.empty()) {
                if (has_inline) throw_invalid("--" + name + " takes no value");
                parsed.flags_.insert(name);
            } else {
                store(name, "--" + name, has_inline ? inline_value : next_value(i, "--" + name, *s));
            }
        } else if (a.size() > 1 && a[0] == '-' && !(std::isdigit(static_cast<unsigned char>(a[1])) || a[1] == '.')) {
            const OptionSpec* s = nullptr;
            for (const auto& candidate : spec)
                if (!candidate.alias.empty() && candidate.alias == a.substr(1)) s = &candidate;
            if (!s) throw_invalid("unknown option " + a + " (see --help)");
            if (s->value.empty()) {
                parsed.flags_.insert(s->name);
            } else {
                store(s->name, a + " (--" + s->name + ")", next_value(i, a, *s));
            }
        } else {
            parsed.positional_.push_back(a);
        }
    }
    return parsed;
}

void rethrow_naming_flags(const std::vector<OptionSpec>& spec, const std::map<std::string, std::string>& renamed) {
    try {
        throw;
    } catch (const Error& e) {
        if (e.kind() != Error::Kind::InvalidArgument) throw;
        const std::string message = e.what();
        const size_t end = message.find_first_of(": ");
        std::string name = message.substr(0, end);
        std::replace(name.begin(), name.end(), '_', '-');
        if (auto r = renamed.find(name); r != renamed.end()) name = r->second;
        const bool known = std::any_of(spec.begin(), spec.end(), [&](const OptionSpec& o) { return o.name == name; });
        if (!known || end == std::string::npos) throw;
        throw Error(Error::Kind::InvalidArgument, "--" + name + message.substr(end));
    }
}

std::string format_options(const std::vector<OptionSpec>& spec) {
    std::string out;
    for (const auto& s : spec) {
        std::string left = (s.alias.empty() ? "  " : "  -" + s.alias + ", ") + "--" + s.name + (s.value.empty() ? "" : " " + s.value);
        if (left.size() < 28) left.resize(28, ' ');
        else left += "  ";
        out += left + s.help + "\n";
    }
    return out;
}

void apply_threads_option(const ParsedArgs& args) {
    if (auto v = args.integer("threads")) {
        if (*v < 1 || *v > 1024) throw_invalid("--threads must lie in [1, 1024]");
        set_thread_count(*v);
    }
}

}  // namespace fogmap::cli

// The command-line parser every fogmap and fogview command uses.
#include <gtest/gtest.h>

#include <cmath>

#include "args.h"
#include "core/error.h"

namespace fogmap::cli {
namespace {

const std::vector<OptionSpec> kSpec = {
    {"output", "DIR", "output folder", "o"}, {"tsv", "T", "thickness"}, {"gamma", "G1,G2", "angles"},
    {"outputs", "LIST", "names"},            {"quiet", "", "no progress", "q"}, {"lmax", "L", "band"},
};

ParsedArgs parse(std::vector<std::string> args) { return parse_args(args, kSpec); }

// The message of the InvalidArgument error that parsing `args` throws.
std::string error_of(std::vector<std::string> args) {
    try {
        parse(std::move(args));
    } catch (const Error& e) {
        EXPECT_EQ(e.kind(), Error::Kind::InvalidArgument);
        return e.what();
    }
    return "(no error)";
}

TEST(Args, EveryFormOfValueFlagAndPositional) {
    const ParsedArgs a = parse({"in.exr", "--tsv", "0.5", "-o", "out", "--lmax=12", "-q", "b.exr"});
    EXPECT_EQ(a.value("tsv"), "0.5");
    EXPECT_EQ(a.value("output"), "out");  // the alias stores under the long name
    EXPECT_EQ(a.integer("lmax"), 12);
    EXPECT_TRUE(a.has("quiet"));
    EXPECT_FALSE(a.has("gamma"));
    EXPECT_EQ(a.value("gamma"), std::nullopt);
    EXPECT_EQ(a.positional(), (std::vector<std::string>{"in.exr", "b.exr"}));
    EXPECT_EQ(parse({"--output="}).value("output"), "");  // an explicit empty value
}

TEST(Args, NegativeNumbersAreValuesAndPositionals) {
    const ParsedArgs a = parse({"--tsv", "-1", "-2.5", "-.5"});
    EXPECT_EQ(a.number("tsv"), -1.0);
    EXPECT_EQ(a.positional(), (std::vector<std::string>{"-2.5", "-.5"}));
}

TEST(Args, DoubleDashEndsTheOptions) {
    const ParsedArgs a = parse({"-q", "--", "--tsv", "-o"});
    EXPECT_TRUE(a.has("quiet"));
    EXPECT_FALSE(a.has("tsv"));
    EXPECT_EQ(a.positional(), (std::vector<std::string>{"--tsv", "-o"}));
}

TEST(Args, ErrorsNameTheFlag) {
    EXPECT_EQ(error_of({"--bogus"}), "unknown option --bogus (see --help)");
    EXPECT_EQ(error_of({"-x"}), "unknown option -x (see --help)");
    EXPECT_EQ(error_of({"--tsv"}), "--tsv needs a value (T)");
    EXPECT_EQ(error_of({"-o"}), "-o needs a value (DIR)");
    EXPECT_EQ(error_of({"--output", "--tsv", "1"}), "--output needs a value (DIR), got the option --tsv");
    EXPECT_EQ(error_of({"--tsv", "-o", "out"}), "--tsv needs a value (T), got the option -o");
    EXPECT_EQ(error_of({"--quiet=yes"}), "--quiet takes no value");
    EXPECT_EQ(error_of({"--tsv", "1", "--tsv=2"}), "--tsv is given twice");
    EXPECT_EQ(error_of({"-o", "a", "--output", "b"}), "--output is given twice");
}

TEST(Args, TypedAccessorsRefuseWhatIsNotTheirType) {
    auto number_error = [](const std::string& text) {
        try {
            parse({"--tsv", text}).number("tsv");
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string("(no error)");
    };
    EXPECT_EQ(number_error("abc"), "--tsv: expected a number, got 'abc'");
    EXPECT_EQ(number_error("1.5x"), "--tsv: expected a number, got '1.5x'");
    EXPECT_EQ(number_error("nan"), "--tsv: expected a number, got 'nan'");
    EXPECT_EQ(number_error("1e999"), "--tsv: expected a number, got '1e999'");  // overflow is not inf
    EXPECT_EQ(number_error(""), "--tsv: expected a number, got ''");
    EXPECT_EQ(parse({"--tsv", "inf"}).number("tsv"), INFINITY);
    EXPECT_EQ(parse({"--tsv", "1e-300"}).number("tsv"), 1e-300);
    EXPECT_THROW(parse({"--lmax", "2.5"}).integer("lmax"), Error);
    EXPECT_THROW(parse({"--lmax", "3000000000"}).integer("lmax"), Error);
    EXPECT_EQ(parse({"--lmax", "-7"}).integer("lmax"), -7);
}

TEST(Args, Lists) {
    EXPECT_EQ(parse({"--gamma", "0.1,1,2"}).number_list("gamma"), (std::vector<double>{0.1, 1.0, 2.0}));
    EXPECT_THROW(parse({"--gamma", "0.1,,2"}).number_list("gamma"), Error);  // an empty item is not a number
    EXPECT_THROW(parse({"--gamma", ""}).number_list("gamma"), Error);
    EXPECT_TRUE(parse({}).number_list("gamma").empty());
    EXPECT_EQ(parse({"--outputs", "fogged,,airlight,"}).string_list("outputs"), (std::vector<std::string>{"fogged", "airlight"}));
}

TEST(Args, HelpLinesAlignTheirText) {  // the text starts at column 28
    const std::string help = format_options(kSpec);
    EXPECT_NE(help.find("  -o, --output DIR          output folder\n"), std::string::npos) << help;
    EXPECT_NE(help.find("  --tsv T                   thickness\n"), std::string::npos) << help;
    EXPECT_NE(help.find("  -q, --quiet               no progress\n"), std::string::npos) << help;
}

}  // namespace
}  // namespace fogmap::cli

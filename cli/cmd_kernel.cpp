// fogmap kernel: print a kernel's zonal multipliers and values, or the
// airlight of one point-light ray by the three formulations.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <numbers>
#include <random>

#include "args.h"
#include "commands.h"
#include "core/airlight.h"
#include "core/error.h"
#include "core/kernel.h"
#include "core/progress.h"
#include "core/psf.h"
#include "core/special_f.h"
#include "core/zonal.h"
#include "exit_codes.h"
#include "json_text.h"

namespace fogmap::cli {
namespace {

const std::vector<OptionSpec>& kernel_options() {
    static const std::vector<OptionSpec> spec = {
        {"kernel", "SPEC", "NAME[:param=value,...] of any kernel --list shows (default psf)"},
        {"list", "", "list every kernel with its parameters"},
        {"tsv", "T", "optical thickness source-viewer (psf exact and factored)"},
        {"psf", "MODEL", "exact (default), npsf or factored (eq. 20-22), for --kernel psf"},
        {"exponent", "S", "Phong exponent for --kernel phong (same as phong:s=S)"},
        {"lmax", "L", "highest band of the multipliers, 0..65535 (default 32)"},
        {"gamma", "G1,G2,...", "angles in radians at which to print the kernel"},
        {"format", "FMT", "json (default) or csv"},
        {"point", "", "airlight of one ray past a point light (needs --gamma --dsv --dvp --beta)"},
        {"dsv", "D", "source-viewer distance, > 0 (--point)"},
        {"dvp", "D|inf", "viewer-surface distance, >= 0 or inf (--point)"},
        {"beta", "B", "scattering coefficient, >= 0 (--point)"},
        {"accuracy", "", "print the measured errors of the F table, eq. 11 and the fast airlight, and the factorisation error"},
        {"samples", "N", "random samples for --accuracy (default 20000)"},
        {"help", "", "show this help", "h"},
    };
    return spec;
}

double require_number(const ParsedArgs& a, const std::string& name) {
    auto v = a.number(name);
    if (!v) throw_invalid("--" + name + " is required here");
    return *v;
}

std::vector<double> gamma_list(const ParsedArgs& a) {
    auto g = a.number_list("gamma");
    for (double v : g)
        if (!(v >= 0.0 && v <= std::numbers::pi)) throw_invalid("--gamma: " + json_number(v) + " is outside [0, pi]");
    return g;
}

int run_point(const ParsedArgs& a) {
    const auto gammas = gamma_list(a);
    if (gammas.size() != 1) throw_invalid("--gamma: --point takes exactly one angle");
    AirlightQuery q{gammas[0], require_number(a, "dsv"), require_number(a, "dvp"), require_number(a, "beta")};
    if (!(q.dsv > 0.0) || !std::isfinite(q.dsv)) throw_invalid("--dsv must be finite and > 0");
    if (!(q.dvp >= 0.0)) throw_invalid("--dvp must be >= 0 or inf");
    if (!(q.beta >= 0.0) || !std::isfinite(q.beta)) throw_invalid("--beta must be finite and >= 0");
    const FTable paper_table;  // the paper's 64 x 64 bilinear table over u in [0, 10]
    const AirlightTable fast;
    std::cout << "{\"reference\": " << json_number(airlight_reference(q)) << ", \"fast\": " << json_number(fast(q))
              << ", \"paper\": " << json_number(airlight_paper(q, [&](double u, double v) { return paper_table(u, v); }))
              << ", \"paper_exact_f\": " << json_number(airlight_paper(q, special_f)) << "}\n";
    return kExitOk;
}

// The accuracy report: one random sample of (gamma, Tsv, Tvp) shared by all
// formulations, each against the reference.
int run_accuracy(const ParsedArgs& a) {
    const int samples = a.integer("samples").value_or(20000);
    if (samples < 1 || samples > 10000000) throw_invalid("--samples must lie in [1, 10000000]");
    const FTable paper_table;
    const AirlightTable fast;
    std::mt19937_64 rng(2005);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    double f_table = 0, paper_inf = 0, paper_finite = 0, fast_inf = 0, fast_finite = 0, paper_exact_inf = 0;
    for (int i = 0; i < samples; ++i) {
        // F table over its own domain.
        const double u = 10.0 * u01(rng), v = std::numbers::pi / 2 * u01(rng);
        const double f = special_f(u, v);
        if (f > 0) f_table = std::max(f_table, std::abs(paper_table(u, v) - f) / f);
        // Airlight over the domain: gamma in [0.01, pi - 0.01],
        // Tsv in [0.25, 25] and Tvp in [0.5, 50], log-uniform.
        const double gamma = 0.01 + (std::numbers::pi - 0.02) * u01(rng);
        const double tsv = 0.25 * std::pow(100.0, u01(rng)), tvp = 0.5 * std::pow(100.0, u01(rng));
        const double beta = 0.1;
        const AirlightQuery qi{gamma, tsv / beta, INFINITY, beta}, qf{gamma, tsv / beta, tvp / beta, beta};
        const double ref_inf = airlight_reference(qi), ref_finite = airlight_reference(qf);
        auto table_f = [&](double x, double y) { return paper_table(x, y); };
        paper_inf = std::max(paper_inf, std::abs(airlight_paper(qi, table_f) - ref_inf) / ref_inf);
        paper_exact_inf = std::max(paper_exact_inf, std::abs(airlight_paper(qi, special_f) - ref_inf) / ref_inf);
        paper_finite = std::max(paper_finite, std::abs(airlight_paper(qf, table_f) - ref_finite) / ref_inf);
        fast_inf = std::max(fast_inf, std::abs(fast(qi) - ref_inf) / ref_inf);
        fast_finite = std::max(fast_finite, std::abs(fast(qf) - ref_finite) / ref_inf);
    }
    std::vector<double> tsvs = {0.1, 0.5, 1.0, 2.0, 3.1, 10.0}, ratios;
    const double npsf0 = zonal_npsf(0)[0];
    for (double t : tsvs) ratios.push_back(t * std::exp(-t) * npsf0 / zonal_psf_exact(t, 0)[0]);
    std::cout << "{\"samples\": " << samples << ",\n"
              << " \"domain\": \"gamma in [0.01, pi-0.01], Tsv in [0.25, 25], Tvp in [0.5, 50] log-uniform; F: u in [0, 10], v in [0, pi/2]\",\n"
              << " \"f_table_64x64_bilinear_max_rel\": " << json_number(f_table) << ",\n"
              << " \"paper_eq12_table_max_rel\": " << json_number(paper_inf) << ",\n"
              << " \"paper_eq12_exact_f_max_rel\": " << json_number(paper_exact_inf) << ",\n"
              << " \"paper_eq11_table_max_err_over_la_inf\": " << json_number(paper_finite) << ",\n"
              << " \"fast_inf_max_rel\": " << json_number(fast_inf) << ",\n"
              << " \"fast_finite_max_err_over_la_inf\": " << json_number(fast_finite) << ",\n"
              << " \"factored_over_exact_lambda0\": {";
    for (size_t i = 0; i < tsvs.size(); ++i) std::cout << (i ? ", " : "") << "\"" << tsvs[i] << "\": " << json_number(ratios[i]);
    std::cout << "}}\n";
    return kExitOk;
}

// The registry spec of --kernel, with the older spellings: --kernel psf
// [--psf exact|npsf|factored] --tsv T, and --kernel phong --exponent S.
std::string kernel_spec(const ParsedArgs& a, std::string& model) {
    const std::string name = a.value("kernel").value_or("psf");
    if (name == "psf") {
        // --psf npsf without --tsv is the NPSF itself (eq. 21); with --tsv, the
        // factorisation Tsv e^-Tsv NPSF that convolve --psf npsf applies.
        const std::string psf = a.value("psf").value_or("exact");
        PsfModel m = PsfModel::Exact;
        try {
            m = parse_psf_model(psf);
        } catch (const Error& e) {
            throw_invalid(std::string("--") + e.what());
        }
        model = psf == "npsf" && !a.has("tsv") ? "npsf" : to_string(m);
        if (model == "npsf") return "npsf";
        const double tsv = require_number(a, "tsv");
        if (!(tsv >= 0.0) || !std::isfinite(tsv)) throw_invalid("--tsv must be finite and >= 0");
        return (m == PsfModel::Exact ? "psf:tsv=" : "psf-factored:tsv=") + json_number(tsv);
    }
    if (a.has("psf")) throw_invalid("--psf applies to --kernel psf only");
    if (name == "phong") {
        const double s = require_number(a, "exponent");
        if (!(s >= 0.0) || !std::isfinite(s)) throw_invalid("--exponent must be finite and >= 0");
        return "phong:s=" + json_number(s);
    }
    return name;
}

int run_list(const std::string& format) {
    if (format != "text" && format != "json") throw_invalid("--format: --list prints text or json, got '" + format + "'");
    if (format == "json") {
        std::cout << "[";
        bool first_kernel = true;
        for (const KernelInfo& k : kernel_registry()) {
            std::cout << (first_kernel ? "\n" : ",\n") << "  {\"name\": " << json_string(k.name) << ", \"params\": [";
            for (size_t i = 0; i < k.params.size(); ++i)
                std::cout << (i ? ", " : "") << "{\"name\": " << json_string(k.params[i].name) << ", \"description\": " << json_string(k.params[i].description)
                          << (k.params[i].default_value ? ", \"default\": " + json_number(*k.params[i].default_value) : std::string()) << "}";
            std::cout << "], \"description\": " << json_string(k.description) << "}";
            first_kernel = false;
        }
        std::cout << "\n]\n";
        return kExitOk;
    }
    for (const KernelInfo& k : kernel_registry()) {
        std::string usage = k.name;
        for (size_t i = 0; i < k.params.size(); ++i)
            if (!k.params[i].default_value) usage += (i ? "," : ":") + k.params[i].name + "=VALUE";
        for (const auto& p : k.params)
            if (p.default_value) usage += "[," + p.name + "=VALUE]";
        std::printf("%-26s %s\n", usage.c_str(), k.description.c_str());
        for (const auto& p : k.params)
            std::printf("%-26s   %s: %s%s\n", "", p.name.c_str(), p.description.c_str(),
                        p.default_value ? (" (default " + json_number(*p.default_value) + ")").c_str() : "");
    }
    return kExitOk;
}

std::string kernel_help() {
    return "usage: fogmap kernel --tsv T [--psf exact|npsf|factored] [--lmax L] [--gamma g1,g2,...] [--format json|csv]\n"
           "       fogmap kernel --kernel NAME[:param=value,...] [--lmax L] [--gamma g1,g2,...]\n"
           "       fogmap kernel --list [--format json]\n"
           "       fogmap kernel --point --gamma G --dsv D --dvp D2|inf --beta B\n"
           "       fogmap kernel --accuracy [--samples N]\n\n"
           "Prints the zonal multipliers Lambda_0..L of a filter and its value at the given angles,\n"
           "or the airlight of one ray by the reference, fast and paper formulations.\n\n"
           "options:\n" + format_options(kernel_options());
}

}  // namespace

int run_kernel(const std::vector<std::string>& args) {
    const ParsedArgs a = parse_args(args, kernel_options());
    if (a.has("help")) {
        std::cout << kernel_help();
        return kExitOk;
    }
    if (!a.positional().empty()) throw_invalid("unexpected argument '" + a.positional()[0] + "'");
    if (a.has("point") && a.has("accuracy")) throw_invalid("--point and --accuracy are different reports; give one");
    if (a.has("point")) return run_point(a);
    if (a.has("accuracy")) return run_accuracy(a);

    const std::string format = a.value("format").value_or(a.has("list") ? "text" : "json");
    if (a.has("list")) return run_list(format);
    if (format != "json" && format != "csv") throw_invalid("--format: expected json or csv, got '" + format + "'");
    const int lmax = a.integer("lmax").value_or(32);
    if (lmax < 0 || lmax > 65535) throw_invalid("--lmax must lie in [0, 65535]");
    const std::vector<double> gammas = gamma_list(a);

    // A band of thousands takes a while: show how far it is, on a terminal.
    if (isatty(STDERR_FILENO))
        set_work_progress([](const std::string& what, double f) {
            std::fprintf(stderr, "\rfogmap kernel: %s %3d%%%s", what.c_str(), static_cast<int>(100 * f), f >= 1.0 ? "\n" : "");
        });
    std::string model;  // the PSF model, for --kernel psf
    ZonalKernel kernel = [&] {
        try {
            return make_kernel(kernel_spec(a, model));
        } catch (const Error& e) {
            if (e.kind() != Error::Kind::InvalidArgument) throw;
            const std::string what = e.what();
            throw_invalid(what.rfind("--", 0) == 0 ? what : "--kernel: " + what);
        }
    }();
    const std::vector<double> lambda = kernel.multipliers(lmax);
    std::vector<double> values;
    for (double g : gammas) values.push_back(kernel.value(g));
    std::string header = "\"kernel\": \"" + (model.empty() ? kernel.name() : std::string("psf")) + "\"";
    if (!model.empty()) header += ", \"psf\": \"" + model + "\"";
    for (const auto& [key, v] : kernel.params()) header += ", \"" + key + "\": " + (std::isinf(v) ? std::string(v > 0 ? "\"inf\"" : "\"-inf\"") : json_number(v));
    header += ", \"spec\": " + json_string(kernel.spec());

    if (format == "json") {
        std::cout << "{" << header << ", \"lmax\": " << lmax << ", \"lambda\": " << json_array(lambda)
                  << ", \"gamma\": " << json_array(gammas) << ", \"value\": " << json_array(values) << "}\n";
    } else {
        std::cout << "l,lambda\n";
        for (size_t l = 0; l < lambda.size(); ++l) std::cout << l << "," << json_number(lambda[l]) << "\n";
        if (!gammas.empty()) {
            std::cout << "\ngamma,value\n";
            for (size_t i = 0; i < gammas.size(); ++i) std::cout << json_number(gammas[i]) << "," << json_number(values[i]) << "\n";
        }
    }
    return kExitOk;
}

}  // namespace fogmap::cli

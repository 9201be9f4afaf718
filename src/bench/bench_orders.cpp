#include "bench/bench_orders.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <numbers>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/kernel.h"
#include "core/multiple_scattering.h"
#include "core/quadrature.h"
#include "pipeline/convolve.h"
#include "reference/photon_tracer.h"

namespace fs = std::filesystem;

namespace fogmap {
namespace {
constexpr double kPi = std::numbers::pi;
using Clock = std::chrono::steady_clock;

std::string num(double v, const char* f = "%.3g") {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

HigherOrderMultipliers walk(double tsv, double g, double albedo, double tolerance) {
    return higher_order_multipliers(higher_order_options(tsv, g, albedo, tolerance), psf_hg_kernel(tsv, g, albedo).multipliers(0)[0]);
}

// Relative RMS of single against all orders over the hemisphere about a
// source (gamma <= pi/2), normalised by the mean of all orders there, as the
// paper's fig. 6 normalises by the hemisphere's airlight; and the largest
// ratio all / single over gamma. Gauss on panels graded in log gamma from 1e-9.
std::pair<double, double> fig7(const ZonalKernel& single, const HigherOrderMultipliers& h) {
    const GaussRule& rule = gauss_legendre_20();
    double mean = 0.0, square = 0.0, area = 0.0, ratio = 1.0;
    double lo = 0.0, hi = 1e-9;
    while (lo < kPi / 2) {
        mean += integrate_fixed([&](double g) { return (single.value(g) + h.value(g)) * std::sin(g); }, lo, hi, rule);
        square += integrate_fixed([&](double g) { return std::pow(h.value(g), 2) * std::sin(g); }, lo, hi, rule);
        area += integrate_fixed([&](double g) { return std::sin(g); }, lo, hi, rule);
        lo = hi;
        hi = std::min(kPi / 2, hi * 2.0);
    }
    for (double g = 1e-4; g <= kPi; g *= 1.05) ratio = std::max(ratio, (single.value(g) + h.value(g)) / single.value(g));
    return {std::sqrt(square / area) / (mean / area), ratio};
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}
}  // namespace

void bench_orders(const std::vector<std::pair<std::string, Image>>& maps, const std::string& scratch, const OrdersBenchOptions& o, std::vector<BenchRow>& rows,
                  std::vector<std::string>& failed, std::string& md, const std::function<void(const std::string&)>& say) {
    std::ostringstream out;
    out << "\n## All scattering orders (docs/design.md section 20)\n";

    // --- The multipliers against the photon tracer, tracer walks sized to sigma <= 1e-3 Lambda_0.
    if (o.grid) {
        out << "\nHigher orders' multipliers (l <= 16) against the photon tracer (src/reference), in the same ball of fog:\n\n"
               "| Tsv | g | albedo | higher Lambda_0 | all orders' Lambda_0 | walks | walk s | kernel error | tracer walks | tracer sigma / Lambda_0 | worst |diff| / joint sigma |\n"
               "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
        for (double albedo : {1.0, 0.8})
            for (double g : {0.0, 0.5, 0.85, 0.95})
                for (double tsv : {0.1, 0.5, 1.0, 2.0, 5.0}) {
                    say("orders: Tsv " + num(tsv) + " g " + num(g) + " albedo " + num(albedo));
                    const HigherOrderMultipliers h = walk(tsv, g, albedo, o.tolerance);
                    reference::PhotonTracerOptions r;
                    r.geometry = reference::Geometry::Ball;
                    r.tsv = tsv, r.g = g, r.albedo = albedo, r.lmax = 16;
                    r.max_order = static_cast<int>(std::min(400.0, 50.0 + 16.0 * tsv * tsv));
                    r.seed = 7;
                    // A pilot, then the walks its noise says sigma <= 0.9e-3 Lambda_0 takes.
                    r.walks = 4000;
                    reference::OrderMultipliers mc = reference::trace_orders(r);
                    double pilot = 0.0;
                    for (double s : mc.higher_sigma) pilot = std::max(pilot, s / h.scale);
                    r.walks = std::clamp<long long>(static_cast<long long>(4000 * std::pow(pilot / 0.9e-3, 2.0)) + 1, 4000, 600000);
                    r.seed = 11;
                    mc = reference::trace_orders(r);
                    double worst = 0.0, sigma = 0.0;
                    for (int l = 0; l <= 16; ++l) {
                        const double joint = std::hypot(mc.higher_sigma[l], l <= h.lmax ? h.sigma[l] : 0.0) + h.fit_worst * h.scale;
                        worst = std::max(worst, std::abs(h.multiplier(l) - mc.higher_mean[l]) / joint);
                        sigma = std::max(sigma, mc.higher_sigma[l] / h.scale);
                    }
                    const double kernel_error = h.stated_error();
                    rows.push_back({"-", "orders vs tracer", "Tsv " + num(tsv) + " g " + num(g) + " albedo " + num(albedo), h.seconds, sigma, worst, 0.0, 0.0,
                                    "walks " + std::to_string(h.walks) + ", kernel error " + num(kernel_error) + ", tracer walks " + std::to_string(r.walks)});
                    out << "| " << num(tsv) << " | " << num(g) << " | " << num(albedo) << " | " << num(h.multiplier(0), "%.5f") << " | " << num(h.scale, "%.5f")
                        << " | " << h.walks << " | " << num(h.seconds) << " | " << num(kernel_error) << " | " << r.walks << " | " << num(sigma) << " | "
                        << num(worst, "%.2f") << " |\n";
                    if (worst > 4.0) failed.push_back("orders: Tsv " + num(tsv) + " g " + num(g) + " albedo " + num(albedo) + " is " + num(worst) + " joint sigma from the tracer");
                    if (sigma > 1e-3) failed.push_back("orders: the tracer's sigma " + num(sigma) + " exceeds 1e-3 Lambda_0 at Tsv " + num(tsv) + " g " + num(g));
                }
    }

    // --- Fig. 7: single against all orders as Tsv grows.
    out << "\nThe paper's fig. 7 from the walk: relative RMS of single scattering against all orders over the hemisphere about a source "
           "(RMS of the higher orders over the mean of all orders there), albedo 1:\n\n"
           "| Tsv | g | relative RMS | all / single at most | higher Lambda_0 / single Lambda_0 | walk s |\n| --- | --- | --- | --- | --- | --- |\n";
    for (double g : {0.0, 0.85})
        for (double tsv : {0.25, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0}) {
            say("orders: fig. 7 at Tsv " + num(tsv) + " g " + num(g));
            const ZonalKernel single = psf_hg_kernel(tsv, g);
            const HigherOrderMultipliers h = walk(tsv, g, 1.0, o.tolerance);
            const auto [rms, ratio] = fig7(single, h);
            const double share = h.multiplier(0) / single.multipliers(0)[0];
            rows.push_back({"-", "fig 7", "Tsv " + num(tsv) + " g " + num(g), h.seconds, rms, ratio, 0.0, 0.0, "higher / single Lambda_0 " + num(share)});
            out << "| " << num(tsv) << " | " << num(g) << " | " << num(rms) << " | " << num(ratio) << " | " << num(share) << " | " << num(h.seconds) << " |\n";
        }

    // --- What all orders change on each map (--scattering auto's reading).
    const std::vector<double> tsvs = {0.003, 0.01, 0.03, 0.1, 0.3, 1.0};
    std::map<std::pair<double, double>, double> worst_change;  // (g, Tsv) -> over the maps
    for (const auto& [name, map] : maps)
        for (double g : {0.0, 0.85})
            for (double tsv : tsvs) {
                say("orders: change on " + name + " at Tsv " + num(tsv) + " g " + num(g));
                ConvolveOptions co;
                co.input = name;
                co.output_dir = (fs::path(scratch) / "change").string();
                co.tsv = tsv, co.hg_g = g, co.tolerance = o.tolerance;
                co.scattering = Scattering::Auto;
                co.outputs = {OutputKind::Fogged};
                const auto t = Clock::now();
                const ConvolveResult r = run_convolve(map, co);
                const double seconds = std::chrono::duration<double>(Clock::now() - t).count();
                const nlohmann::json report = nlohmann::json::parse(r.report_json);
                const double change = report["higher_orders"]["change"].get<double>(), ratio = report["higher_orders"]["all_to_single_max"].get<double>();
                rows.push_back({name, "orders change", "Tsv " + num(tsv) + " g " + num(g), seconds, ratio, change, 0.0, 0.0, "auto took " + report["scattering"].get<std::string>()});
                double& w = worst_change[{g, tsv}];
                w = std::max(w, change);
            }
    if (!maps.empty()) {
        out << "\nThe largest change all orders make to any pixel of fogged.exr, over the bound's scale (|fogged| + 1e-3 mean), worst of the maps ("
            << maps.size() << "), as `--scattering auto` estimates it:\n\n| g |";
        for (double t : tsvs) out << " Tsv " << num(t) << " |";
        out << "\n| --- |";
        for (size_t i = 0; i < tsvs.size(); ++i) out << " --- |";
        out << "\n";
        for (double g : {0.0, 0.85}) {
            out << "| " << num(g) << " |";
            for (double t : tsvs) out << " " << num(worst_change[{g, t}]) << " |";
            out << "\n";
        }
    }

    // --- Cost: the default run at 2048 x 1024, single against all orders, alternated.
    if (!maps.empty()) {
        const Image& small = maps.front().second;
        Image big{small.width * 2, small.height * 2, PixelBuffer(static_cast<size_t>(small.width) * small.height * 12)};
        for (int y = 0; y < big.height; ++y)
            for (int x = 0; x < big.width; ++x)
                for (int c = 0; c < 3; ++c)
                    big.rgb[3 * (static_cast<size_t>(y) * big.width + x) + c] = small.rgb[3 * (static_cast<size_t>(y / 2) * small.width + x / 2) + c];
        out << "\nThe default run (every default output written) on " << maps.front().first << " doubled to " << big.width << " x " << big.height
            << ", medians of " << o.repeats << " alternated runs:\n\n| Tsv | g | single (s) | all orders (s) | ratio |\n| --- | --- | --- | --- | --- |\n";
        for (double g : {0.0, 0.85})
            for (double tsv : {0.5, 2.0}) {
                std::vector<double> single_s, all_s;
                for (int rep = 0; rep < o.repeats; ++rep)
                    for (Scattering s : {Scattering::Single, Scattering::All}) {
                        say("orders: cost at Tsv " + num(tsv) + " g " + num(g) + " " + to_string(s));
                        ConvolveOptions co;
                        co.input = maps.front().first;
                        co.output_dir = (fs::path(scratch) / "cost").string();
                        co.tsv = tsv, co.hg_g = g, co.tolerance = o.tolerance, co.scattering = s;
                        const auto t = Clock::now();
                        run_convolve(big, co);
                        (s == Scattering::Single ? single_s : all_s).push_back(std::chrono::duration<double>(Clock::now() - t).count());
                    }
                const double a = median(single_s), b = median(all_s);
                rows.push_back({maps.front().first + " 2x", "orders cost", "Tsv " + num(tsv) + " g " + num(g), b, 0.0, 0.0, 0.0, b / a, "single " + num(a) + " s"});
                out << "| " << num(tsv) << " | " << num(g) << " | " << num(a) << " | " << num(b) << " | " << num(b / a) << " |\n";
            }
    }
    md += out.str();
}

}  // namespace fogmap

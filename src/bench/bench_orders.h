// fogmap bench's orders section (docs/design.md section 20): the higher
// scattering orders' multipliers against the photon tracer over the grid
// Tsv {0.1, 0.5, 1, 2, 5} x g {0, 0.5, 0.85, 0.95} x albedo {1, 0.8}; the
// paper's fig. 7 (relative RMS of single against all orders over the
// hemisphere about a source, as Tsv grows), isotropic and at g 0.85; how
// much all orders change each map's fogged.exr (what --scattering auto
// reads), from which the README's "when single scattering is enough"
// table comes; and what all orders cost against the single-scattering
// default run at 2048 x 1024.
#pragma once
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "bench/bench.h"
#include "core/image.h"

namespace fogmap {

struct OrdersBenchOptions {
    int repeats = 3;          // timing runs of each model (median)
    double tolerance = 1e-3;
    bool grid = true;         // the 40 cases against the tracer (about 3 minutes)
};

// Rows: "orders vs tracer" (max_rel: worst |difference| in joint sigma over
// l <= 16; rel_l2: the tracer's largest sigma over Lambda_0), "fig 7"
// (rel_l2: relative RMS; max_rel: largest all / single over gamma),
// "orders change" per map (max_rel: the largest change of fogged.exr over
// the bound's scale; rel_l2: all / single at most), "orders cost" (seconds
// of the all-orders default run, baseline_ratio: over the single one). A
// grid case beyond 4 joint sigma, or a tracer sigma above 1e-3 Lambda_0,
// is a failed check. Appends the section's markdown to `md`.
void bench_orders(const std::vector<std::pair<std::string, Image>>& maps, const std::string& scratch, const OrdersBenchOptions& options,
                  std::vector<BenchRow>& rows, std::vector<std::string>& failed, std::string& md, const std::function<void(const std::string&)>& say);

}  // namespace fogmap

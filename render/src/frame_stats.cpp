#include "cad2sg/render/frame_stats.h"

#include <algorithm>
#include <cmath>

namespace cad2sg::render {

Summary summarize(const std::vector<double>& v) {
    Summary s;
    s.count = v.size();
    if (v.empty()) return s;
    double sum = 0.0;
    for (double x : v) sum += x;
    s.mean = sum / double(v.size());
    double sq = 0.0;
    for (double x : v) sq += (x - s.mean) * (x - s.mean);
    s.stddev = std::sqrt(sq / double(v.size()));
    s.min = *std::min_element(v.begin(), v.end());
    s.max = *std::max_element(v.begin(), v.end());
    std::vector<double> sorted = v;
    std::sort(sorted.begin(), sorted.end());
    // Nearest rank: the smallest value with at least q of the samples at or below it.
    auto rank = [&](double q) {
        const size_t r = size_t(std::ceil(q * double(sorted.size())));
        return sorted[std::clamp<size_t>(r, 1, sorted.size()) - 1];
    };
    s.median = sorted.size() % 2 ? sorted[sorted.size() / 2]
                                 : 0.5 * (sorted[sorted.size() / 2 - 1] + sorted[sorted.size() / 2]);
    s.p5 = rank(0.05);
    s.p95 = rank(0.95);
    return s;
}

}  // namespace cad2sg::render

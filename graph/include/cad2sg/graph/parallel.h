#pragma once
/// A minimal parallel loop for the modules' per-item work (meshes, parts, chunks, groups).
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace cad2sg {

/// Calls f(i) for every i in [0, n) on up to `threads` threads (this one included; 0 = all
/// cores), each thread taking the next index as it finishes one, so callers order the items
/// largest first. The first exception a call throws is rethrown here once all threads
/// stopped; after it no new index is started.
template <class F>
void parallel_for(size_t n, unsigned threads, F&& f) {
    if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
    if (threads <= 1 || n <= 1) {
        for (size_t i = 0; i < n; ++i) f(i);
        return;
    }
    std::atomic<size_t> next{0};
    std::exception_ptr error;
    std::mutex mu;
    auto work = [&] {
        for (size_t i; (i = next.fetch_add(1)) < n;) {
            try {
                f(i);
            } catch (...) {
                std::lock_guard lock(mu);
                if (!error) error = std::current_exception();
                next.store(n);
            }
        }
    };
    std::vector<std::thread> pool;
    const size_t extra = std::min<size_t>(threads, n) - 1;
    for (size_t t = 0; t < extra; ++t) pool.emplace_back(work);
    work();
    for (auto& t : pool) t.join();
    if (error) std::rethrow_exception(error);
}

}  // namespace cad2sg

// One thread pool helper for the studies.
#pragma once

#include <cstddef>
#include <functional>

namespace aero::app {

/// Runs `task(k)` for k = 0 … n−1 on `jobs` threads (work stealing by an atomic counter). Stops
/// handing out tasks once one throws or `stop()` is true, and rethrows the first exception after
/// joining every thread.
void parallel_for(std::size_t n, int jobs, const std::function<bool()>& stop,
                  const std::function<void(std::size_t)>& task);

}  // namespace aero::app

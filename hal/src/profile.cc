#include "ijpf/hal/profile.h"

#include <mutex>

namespace ijpf::hal::profile {
namespace {
std::atomic<bool> g_on{false};
std::mutex g_mutex;
Totals g_totals;
}  // namespace

const char* name(Part part) {
  switch (part) {
    case Part::kPhysics: return "physics";
    case Part::kPalmRender: return "palm render";
    case Part::kOutsideRender: return "outside render";
    case Part::kTrack: return "track";
    case Part::kEstimator: return "estimator";
    case Part::kRecorders: return "recorders";
    case Part::kCount: break;
  }
  return "?";
}

Totals Totals::operator-(const Totals& o) const {
  Totals d;
  for (std::size_t i = 0; i < seconds.size(); ++i) {
    d.seconds[i] = seconds[i] - o.seconds[i];
    d.calls[i] = calls[i] - o.calls[i];
  }
  return d;
}

void enable(bool on) { g_on.store(on, std::memory_order_relaxed); }
bool enabled() { return g_on.load(std::memory_order_relaxed); }
void reset() {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_totals = Totals{};
}
Totals totals() {
  std::lock_guard<std::mutex> lock(g_mutex);
  return g_totals;
}
void add(Part part, double seconds) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_totals.seconds[static_cast<int>(part)] += seconds;
  ++g_totals.calls[static_cast<int>(part)];
}

}  // namespace ijpf::hal::profile

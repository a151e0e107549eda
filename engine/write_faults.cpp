#include "engine/write_faults.hpp"

#include <atomic>

namespace xcsfarm::engine::write_faults {
namespace {

std::atomic<std::int64_t> calls{0};
std::atomic<std::int64_t> target{0};  // 0: disarmed
std::atomic<Fault> kind{Fault::kNone};

}  // namespace

void arm(std::int64_t at, Fault fault) {
  target.store(0);
  calls.store(0);
  kind.store(fault);
  target.store(at);
}

void disarm() {
  target.store(0);
  kind.store(Fault::kNone);
  calls.store(0);
}

std::int64_t count() {
  return calls.load(std::memory_order_relaxed);
}

Fault next() {
  const std::int64_t n = calls.fetch_add(1, std::memory_order_relaxed) + 1;
  const std::int64_t at = target.load(std::memory_order_relaxed);
  return at != 0 && n == at ? kind.load() : Fault::kNone;
}

}  // namespace xcsfarm::engine::write_faults

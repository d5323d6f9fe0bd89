#pragma once
// Waiting for another thread: spin a short, fixed time (the other thread is usually about to
// publish, and a futex wake-up costs more than that), then the caller sleeps. The bound is in
// time, not in pauses: one pause takes ~10 ns on some cores and ~170 ns on this machine's.

#include <chrono>

namespace cdnc::detail {

//! How long a waiting thread spins before it sleeps.
inline constexpr std::chrono::microseconds kSpinBudget{50};

inline void cpu_pause() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

//! Spins until ready() or kSpinBudget has passed; returns ready(). The clock is read once every
//! 16 pauses, so the spin stays a spin.
template <class Ready>
bool spin_briefly(Ready&& ready) {
  const auto deadline = std::chrono::steady_clock::now() + kSpinBudget;
  for (int spin = 1;; ++spin) {
    if (ready()) return true;
    cpu_pause();
    if (spin % 16 == 0 && std::chrono::steady_clock::now() >= deadline) return ready();
  }
}

}  // namespace cdnc::detail

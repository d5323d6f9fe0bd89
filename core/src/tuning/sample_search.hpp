#pragma once
// One sample of online tuning's search (docs/tuning.md):
// - Every personal best is scored afresh, then come the PSO iterations (eqs. 22–23), each
//   preceded by a rescatter where a fresh round starts.
// - The whole sample is one fork of the pool, not one fork an iteration. The threads' lanes
//   claim particles from the search, each thread from its own share first.
// - A particle moves on the thread that claims it, and its personal best is updated when it
//   reports. Whichever report completes an iteration updates the global best, rescatters where
//   a round starts, and opens the next iteration.
// - A thread whose lanes all wait for an iteration's last particles draws the next iteration's
//   random numbers meanwhile.
// - The result is the same as moving, scoring and updating the whole swarm one iteration after
//   another: the draws come from the one generator in the same order, every move sees the
//   bests of the iteration before, and no other particle reads a particle's best before the
//   iteration is complete.
#include "cdnc/tuning/tuning.hpp"

#include <atomic>
#include <cstdint>
#include <limits>
#include <vector>

#include "cdnc/config.hpp"
#include "cdnc/random.hpp"
#include "cdnc/kernels/simd.hpp"
#include "cdnc/tuning/swarm.hpp"
#include "cdnc/tuning/task_pool.hpp"
#include "kernels/horizon_kernel.hpp"

namespace cdnc::detail {

//! A fitness for comparisons: NaN (an evaluation gone wrong) never wins.
inline double comparable(double fitness) {
  return fitness != fitness ? std::numeric_limits<double>::infinity() : fitness;
}

//! What one sample's search does after rescoring the personal bests.
struct SearchRounds {
  int iterations = 0;        ///< PSO iterations (moves)
  int rescatter_period = 0;  ///< iteration i starts a fresh round (scatter_swarm) when i is a
                             ///< multiple of this; 0: never
  bool scatter_first = false;  ///< whether iteration 0 starts one too (not for the new swarm)
};

class SampleSearch final : public ParticleQueue {
 public:
  SampleSearch(Swarm& swarm, const PsoParams& pso, Random& random);

  //! Searches at the sample of `problem` with the pool's threads (at most advances.size()
  //! of them; each adds its samples predicted to its slot). False if `cancel` was set
  //! between two iterations; the swarm then holds the bests of the iterations completed.
  bool run(TaskPool& pool, SimdPath simd, const HorizonProblem& problem, const SearchRounds& rounds,
           const std::atomic<bool>* cancel, std::vector<std::uint64_t>& advances);

  Status claim(int stream, Claim& claim) override;
  void report(int particle, double fitness, double plain_total) override;
  //! Eq. 21's plain sum of the costs the global best's personal best predicted at this sample
  //! (its fitness unshaped, times the horizon): what scoring it again unshaped would give.
  double global_best_plain_total() const { return best_plain_[static_cast<std::size_t>(swarm_.best)]; }
  void idle(std::uint32_t seen) override;

 private:
  //! Phase −1 rescores the personal bests, phase i ≥ 0 is iteration i. Each stream (thread)
  //! has a share of the particles, [begin, end), that it claims first, so that a particle's
  //! columns mostly stay in one core's cache from one iteration to the next; then it takes
  //! what is left of the others'. A share's phase and its next particle are one word, so
  //! that a claim can never pair a particle with a stale phase.
  static constexpr int kMaxStreams = kMaxSearchThreads;
  struct alignas(64) Share {
    std::atomic<std::uint64_t> word{0};
    int begin = 0, end = 0;
  };
  static std::uint64_t pack(int phase, int next) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(phase + 1)) << 32) |
           static_cast<std::uint32_t>(next);
  }
  static int phase_of(std::uint64_t word) { return static_cast<int>(word >> 32) - 1; }
  static int next_of(std::uint64_t word) { return static_cast<int>(word & 0xffffffffu); }
  static constexpr std::uint64_t kFinished = 0xffffffff00000000u;
  static bool finished(std::uint64_t word) { return (word & kFinished) == kFinished; }

  bool fresh_round(int iteration) const;
  //! The next particle of one share, or why there is none.
  Status claim_from(Share& share, Claim& claim);
  //! Opens phase `word` (pack() or kFinished), counts it in `opened` and wakes the threads in
  //! idle().
  void publish(std::uint64_t word);
  //! Draws the random numbers of iteration phase + 1, unless another thread has begun to.
  void draw_after(int phase);
  //! offer() of a particle's fitness, keeping best_plain_ with its personal best.
  void offer_plain(int particle, double fitness, double plain_total);
  //! The global best after a complete phase, then the next phase opened (or the search finished).
  void finish_phase();

  Swarm& swarm_;
  const PsoParams& pso_;
  Random& random_;
  SearchRounds rounds_;
  const std::atomic<bool>* cancel_ = nullptr;
  bool cancelled_ = false;
  int phase_ = -1;  ///< written between phases only, by the thread that finishes one
  std::vector<double> fitness_, plain_;  ///< the global best's report, kept for finish_phase
  std::vector<double> best_plain_;        ///< of each personal best, at this sample
  //! Iteration i moves with move_draws_[i % 2] and scatters with scatter_draws_[i % 2], so the
  //! next iteration's can be drawn while this one's particles are still moving.
  std::vector<double> move_draws_[2], scatter_draws_[2];
  Share shares_[kMaxStreams];
  int streams_ = 1;
  std::atomic<int> reported_{0};  ///< fitness reports of the current phase
  std::atomic<int> drawing_{-1};  ///< the latest iteration whose draws a thread has begun
  std::atomic<int> drawn_{-1};    ///< the latest iteration whose draws are complete
};

}  // namespace cdnc::detail

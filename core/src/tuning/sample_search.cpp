#include "tuning/sample_search.hpp"

#include <algorithm>
#include <limits>

#include "kernels/horizon_batch.hpp"
#include "tuning/spin_wait.hpp"

namespace cdnc::detail {

SampleSearch::SampleSearch(Swarm& swarm, const PsoParams& pso, Random& random)
    : swarm_(swarm), pso_(pso), random_(random) {
  // Sized once, so that no sample allocates.
  const auto particles = static_cast<std::size_t>(swarm.size());
  const auto dimensions = static_cast<std::size_t>(swarm.dimensions());
  fitness_.resize(particles);
  plain_.resize(particles);
  best_plain_.assign(particles, std::numeric_limits<double>::infinity());
  for (int i = 0; i < 2; ++i) {
    move_draws_[i].reserve(2 * dimensions * particles);
    scatter_draws_[i].reserve(dimensions * particles);
  }
}

bool SampleSearch::run(TaskPool& pool, SimdPath simd, const HorizonProblem& problem, const SearchRounds& rounds,
                       const std::atomic<bool>* cancel, std::vector<std::uint64_t>& advances) {
  rounds_ = rounds;
  cancel_ = cancel;
  cancelled_ = false;
  phase_ = -1;
  reported_.store(0, std::memory_order_relaxed);
  drawing_.store(-1, std::memory_order_relaxed);
  drawn_.store(-1, std::memory_order_relaxed);
  const int lanes = simd_lanes(simd);
  streams_ = std::min({pool.threads(), (swarm_.size() + lanes - 1) / lanes, static_cast<int>(advances.size()),
                       kMaxStreams});
  for (int s = 0; s < streams_; ++s) {
    shares_[s].begin = swarm_.size() * s / streams_;
    shares_[s].end = swarm_.size() * (s + 1) / streams_;
  }
  publish(pack(-1, 0));
  pool.run(streams_, [&](int stream) { evaluate_queue(simd, problem, *this, stream, advances[stream]); });
  return !cancelled_;
}

bool SampleSearch::fresh_round(int iteration) const {
  return rounds_.rescatter_period > 0 && iteration % rounds_.rescatter_period == 0 &&
         (iteration > 0 || rounds_.scatter_first);
}

ParticleQueue::Status SampleSearch::claim(int stream, Claim& claim) {
  // Its own share first, then the others' in turn.
  for (int n = 0; n < streams_; ++n) {
    const Status status = claim_from(shares_[(stream + n) % streams_], claim);
    if (status != Status::later) return status;
  }
  return Status::later;
}

ParticleQueue::Status SampleSearch::claim_from(Share& share, Claim& claim) {
  std::uint64_t word = share.word.load(std::memory_order_acquire);
  if (finished(word)) return Status::finished;
  if (share.begin + next_of(word) >= share.end) return Status::later;  // its last particles are being scored
  word = share.word.fetch_add(1, std::memory_order_acq_rel);
  if (finished(word)) return Status::finished;
  const int phase = phase_of(word);
  const int p = share.begin + next_of(word);
  if (p >= share.end) return Status::later;
  claim.particle = p;
  claim.dimensions = swarm_.dimensions();
  if (phase < 0) {  // the personal best, scored afresh: no bound
    claim.weights = &swarm_.best_position(0, p);
    claim.bound = std::numeric_limits<double>::infinity();
  } else {
    move_particle(swarm_, pso_, p, move_draws_[phase % 2]);
    claim.weights = &swarm_.position(0, p);
    claim.bound = swarm_.best_fitness[static_cast<std::size_t>(p)];
  }
  return Status::claimed;
}

void SampleSearch::publish(std::uint64_t word) {
  for (int s = 0; s < streams_; ++s) shares_[s].word.store(word, std::memory_order_release);
  opened.fetch_add(1, std::memory_order_release);
  opened.notify_all();  // no system call while nobody sleeps
}

void SampleSearch::idle(std::uint32_t seen) {
  // Every lane of this thread waits for the phase's last particles: draw the next phase's
  // numbers meanwhile, if nobody has (not while a lane scores: it may hold the last one).
  const std::uint64_t word = shares_[0].word.load(std::memory_order_acquire);
  if (!finished(word)) draw_after(phase_of(word));
  if (spin_briefly([&] { return opened.load(std::memory_order_acquire) != seen; })) return;
  opened.wait(seen, std::memory_order_acquire);
}

void SampleSearch::report(int particle, double fitness, double plain_total) {
  const auto p = static_cast<std::size_t>(particle);
  fitness = comparable(fitness);
  // Each particle's best is updated as it reports, on its own thread: until the phase ends
  // nothing reads a particle's best but its own claim, and the moves the global best's,
  // whose update waits for finish_phase.
  if (phase_ < 0) {  // the problem has changed under the swarm: the score is replaced
    swarm_.best_fitness[p] = fitness;
    best_plain_[p] = plain_total;
  } else if (particle != swarm_.best) {
    offer_plain(particle, fitness, plain_total);
  } else {
    fitness_[p] = fitness;
    plain_[p] = plain_total;
  }
  // acq_rel: the thread that reports last sees every other report of the phase.
  if (reported_.fetch_add(1, std::memory_order_acq_rel) + 1 == swarm_.size()) finish_phase();
}

void SampleSearch::offer_plain(int particle, double fitness, double plain_total) {
  const auto p = static_cast<std::size_t>(particle);
  if (fitness < swarm_.best_fitness[p]) best_plain_[p] = plain_total;  // what offer() keeps
  offer(swarm_, particle, fitness);
}

void SampleSearch::draw_after(int phase) {
  const int iteration = phase + 1;
  if (iteration >= rounds_.iterations) return;
  int expected = phase;
  if (drawing_.load(std::memory_order_relaxed) != phase) return;  // begun already
  if (!drawing_.compare_exchange_strong(expected, iteration, std::memory_order_acq_rel)) return;
  // Scatter first, then move: the order the iteration uses them in.
  if (fresh_round(iteration)) draw_scatter(swarm_.size(), swarm_.dimensions(), random_, scatter_draws_[iteration % 2]);
  draw_move(swarm_.size(), swarm_.dimensions(), random_, move_draws_[iteration % 2]);
  drawn_.store(iteration, std::memory_order_release);
  drawn_.notify_all();  // finish_phase may sleep on it (no system call while nobody sleeps)
}

void SampleSearch::finish_phase() {
  if (phase_ >= 0) {
    const int best = swarm_.best;
    offer_plain(best, fitness_[static_cast<std::size_t>(best)], plain_[static_cast<std::size_t>(best)]);
  }
  pick_global_best(swarm_);
  const int iteration = phase_ + 1;
  cancelled_ = iteration < rounds_.iterations && cancel_ != nullptr && cancel_->load(std::memory_order_relaxed);
  if (iteration >= rounds_.iterations || cancelled_) {
    publish(kFinished);
    return;
  }
  draw_after(phase_);  // unless a waiting thread already has
  // Else the drawing thread is at it (or was preempted): a short spin, then sleep.
  if (!spin_briefly([&] { return drawn_.load(std::memory_order_acquire) == iteration; })) {
    for (int drawn; (drawn = drawn_.load(std::memory_order_acquire)) != iteration;) {
      drawn_.wait(drawn, std::memory_order_acquire);
    }
  }
  if (fresh_round(iteration)) scatter_swarm(swarm_, pso_, scatter_draws_[iteration % 2], swarm_.best);
  phase_ = iteration;
  reported_.store(0, std::memory_order_relaxed);
  publish(pack(iteration, 0));
}

}  // namespace cdnc::detail

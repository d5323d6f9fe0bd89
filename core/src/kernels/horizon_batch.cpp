#include "kernels/horizon_batch.hpp"

#include <cstddef>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

namespace cdnc {
namespace detail {
namespace {

// Lanes per path: what fills the registers without spilling them (8 lanes on AVX2 took 4×
// longer; 4 lanes with AVX-512's 32 registers beat 8 in 512-bit ones at 20 particles).
constexpr int kScalarLanes = 1;
constexpr int kSse2Lanes = 2;
constexpr int kAvx2Lanes = 4;
constexpr int kAvx512Lanes = 4;

//! advance() on robots laid out as 7 fields (x y θ v ω cos sin) of L values each.
template <int L>
CDNC_LANES_INLINE void advance_laid_out(const PredictionModel& model, double* state, const double* tau) {
  LaneState<L> s;
  lanes::Real<L>* fields[] = {&s.x, &s.y, &s.theta, &s.v, &s.omega, &s.cos, &s.sin};
  for (int f = 0; f < 7; ++f) std::memcpy(fields[f], state + f * L, sizeof s.x);
  lanes::Real<L> right, left;
  std::memcpy(&right, tau, sizeof right);
  std::memcpy(&left, tau + L, sizeof left);
  advance<L>(model, s, right, left);
  for (int f = 0; f < 7; ++f) std::memcpy(state + f * L, fields[f], sizeof s.x);
}

// One entry point per path. `flatten` inlines the whole kernel, so all of it is compiled for
// the path's instruction set (the lane helpers are always_inline for the same reason).
#define CDNC_EPISODES_ARGS const EpisodeProblem &problem, const HorizonBatch &batch, std::uint64_t &advances
#define CDNC_ADVANCE_ARGS const PredictionModel &model, double *state, const double *tau
#define CDNC_QUEUE_ARGS const HorizonProblem &problem, ParticleQueue &queue, int stream, std::uint64_t &advances

__attribute__((flatten)) void queue_scalar(CDNC_QUEUE_ARGS) { queue_stream<kScalarLanes>(problem, queue, stream, advances); }
__attribute__((flatten)) void queue_sse2(CDNC_QUEUE_ARGS) { queue_stream<kSse2Lanes>(problem, queue, stream, advances); }
__attribute__((flatten)) void episodes_scalar(CDNC_EPISODES_ARGS) {
  episode_stream<kScalarLanes>(problem, batch, advances);
}
__attribute__((flatten)) void episodes_sse2(CDNC_EPISODES_ARGS) {
  episode_stream<kSse2Lanes>(problem, batch, advances);
}
__attribute__((flatten)) void advance_scalar(CDNC_ADVANCE_ARGS) { advance_laid_out<kScalarLanes>(model, state, tau); }
__attribute__((flatten)) void advance_sse2(CDNC_ADVANCE_ARGS) { advance_laid_out<kSse2Lanes>(model, state, tau); }
#if defined(__x86_64__)
__attribute__((flatten, target("avx2"))) void queue_avx2(CDNC_QUEUE_ARGS) {
  queue_stream<kAvx2Lanes>(problem, queue, stream, advances);
}
__attribute__((flatten, target("avx512f,avx512vl"))) void queue_avx512(CDNC_QUEUE_ARGS) {
  queue_stream<kAvx512Lanes>(problem, queue, stream, advances);
}
__attribute__((flatten, target("avx2"))) void episodes_avx2(CDNC_EPISODES_ARGS) {
  episode_stream<kAvx2Lanes>(problem, batch, advances);
}
__attribute__((flatten, target("avx512f,avx512vl"))) void episodes_avx512(CDNC_EPISODES_ARGS) {
  episode_stream<kAvx512Lanes>(problem, batch, advances);
}
__attribute__((flatten, target("avx2"))) void advance_avx2(CDNC_ADVANCE_ARGS) {
  advance_laid_out<kAvx2Lanes>(model, state, tau);
}
__attribute__((flatten, target("avx512f,avx512vl"))) void advance_avx512(CDNC_ADVANCE_ARGS) {
  advance_laid_out<kAvx512Lanes>(model, state, tau);
}
#endif

#undef CDNC_ADVANCE_ARGS
#undef CDNC_EPISODES_ARGS
#undef CDNC_QUEUE_ARGS

//! A HorizonBatch as a queue for queue_stream: its particles all there from the start, each
//! claimed once by whichever thread asks first.
class BatchQueue final : public ParticleQueue {
 public:
  explicit BatchQueue(const HorizonBatch& batch) : batch_(batch) {}
  Status claim(int /*stream*/, Claim& claim) override {
    const int p = batch_.next->fetch_add(1, std::memory_order_relaxed);
    if (p >= batch_.count) return Status::finished;
    claim.particle = p;
    claim.dimensions = batch_.dimensions;
    claim.weights = batch_.weights + static_cast<std::ptrdiff_t>(p) * batch_.dimensions;
    claim.bound = batch_.bounds != nullptr ? batch_.bounds[p] : std::numeric_limits<double>::infinity();
    return Status::claimed;
  }
  void report(int particle, double fitness, double /*plain_total*/) override { batch_.fitness[particle] = fitness; }
  void idle(std::uint32_t /*seen*/) override {}  // never called: a claim succeeds or finishes

 private:
  const HorizonBatch& batch_;
};

[[noreturn]] void unsupported(SimdPath path) {
  throw std::invalid_argument("SIMD path " + std::string(to_string(path)) + " is not supported by this CPU");
}

}  // namespace

void evaluate_horizons(SimdPath path, const HorizonProblem& problem, const HorizonBatch& batch,
                       std::uint64_t& advances) {
  BatchQueue queue(batch);
  evaluate_queue(path, problem, queue, 0, advances);
}

void evaluate_queue(SimdPath path, const HorizonProblem& problem, ParticleQueue& queue, int stream,
                    std::uint64_t& advances) {
  switch (path) {
    case SimdPath::scalar: return queue_scalar(problem, queue, stream, advances);
    case SimdPath::sse2: return queue_sse2(problem, queue, stream, advances);
#if defined(__x86_64__)
    case SimdPath::avx2: return queue_avx2(problem, queue, stream, advances);
    case SimdPath::avx512: return queue_avx512(problem, queue, stream, advances);
#endif
    default: unsupported(path);
  }
}

void evaluate_episodes(SimdPath path, const EpisodeProblem& problem, const HorizonBatch& batch,
                       std::uint64_t& advances) {
  switch (path) {
    case SimdPath::scalar: return episodes_scalar(problem, batch, advances);
    case SimdPath::sse2: return episodes_sse2(problem, batch, advances);
#if defined(__x86_64__)
    case SimdPath::avx2: return episodes_avx2(problem, batch, advances);
    case SimdPath::avx512: return episodes_avx512(problem, batch, advances);
#endif
    default: unsupported(path);
  }
}

void advance_batch(SimdPath path, const PredictionModel& model, double* state, const double* torques) {
  switch (path) {
    case SimdPath::scalar: return advance_scalar(model, state, torques);
    case SimdPath::sse2: return advance_sse2(model, state, torques);
#if defined(__x86_64__)
    case SimdPath::avx2: return advance_avx2(model, state, torques);
    case SimdPath::avx512: return advance_avx512(model, state, torques);
#endif
    default: unsupported(path);
  }
}

}  // namespace detail

bool simd_supported(SimdPath path) {
  switch (path) {
    case SimdPath::automatic:
    case SimdPath::scalar: return true;
#if defined(__x86_64__)
    case SimdPath::sse2: return true;  // part of x86-64
    case SimdPath::avx2: return __builtin_cpu_supports("avx2");
    case SimdPath::avx512: return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl");
#else
    default: return false;
#endif
  }
  return false;
}

SimdPath supported_simd(SimdPath path) {
  const SimdPath resolved = resolve_simd(path);
  if (!simd_supported(resolved)) detail::unsupported(resolved);
  return resolved;
}

SimdPath resolve_simd(SimdPath path) {
  if (path != SimdPath::automatic) return path;
  for (SimdPath widest : {SimdPath::avx512, SimdPath::avx2, SimdPath::sse2}) {
    if (simd_supported(widest)) return widest;
  }
  return SimdPath::scalar;
}

int simd_lanes(SimdPath path) {
  switch (resolve_simd(path)) {
    case SimdPath::avx512: return detail::kAvx512Lanes;
    case SimdPath::avx2: return detail::kAvx2Lanes;
    case SimdPath::sse2: return detail::kSse2Lanes;
    default: return detail::kScalarLanes;
  }
}

std::string_view to_string(SimdPath path) {
  switch (path) {
    case SimdPath::automatic: return "auto";
    case SimdPath::scalar: return "scalar";
    case SimdPath::sse2: return "sse2";
    case SimdPath::avx2: return "avx2";
    case SimdPath::avx512: return "avx512";
  }
  return "?";
}

std::optional<SimdPath> parse_simd_path(std::string_view name) {
  for (SimdPath path : {SimdPath::automatic, SimdPath::scalar, SimdPath::sse2, SimdPath::avx2,
                        SimdPath::avx512}) {
    if (name == to_string(path)) return path;
  }
  return std::nullopt;
}

}  // namespace cdnc

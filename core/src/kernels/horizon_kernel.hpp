#pragma once
// The online fitness of many particles, L at a time (MODEL.md's horizon cost, shaped by
// TuningParams): each lane predicts the disturbance-free model H samples ahead from the same
// state and controller memory with its particle's weights and adds up the cost. A lane stops
// once its total reaches its particle's bound or its prediction diverges (+∞), or at the
// horizon's end, and takes the next unclaimed particle at once, so lanes stay busy however
// unevenly the particles stop. Instantiated per instruction set by horizon_batch.cpp.

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "cdnc/config.hpp"
#include "cdnc/controllers/controller.hpp"
#include "cdnc/plant/prediction.hpp"
#include "cdnc/reference/reference.hpp"
#include "controllers/law_lanes.hpp"
#include "kernels/prediction_lanes.hpp"

namespace cdnc::detail {

//! What shapes the online fitness (TuningParams): sample j of the horizon counts discount^(j−1)
//! (the first first_weight instead of 1) times the cost weights (cost_weights times
//! horizon_cost_weights), the last adds the terminal cost, and the total is divided by
//! normaliser = the sum of those factors. The lanes add up MODEL.md's plain costs alongside.
struct HorizonShaping {
  std::array<double, kCostTerms> cost_weights = {1, 1, 1, 1, 1};
  double terminal_weight = 0;
  double discount = 1;
  double first_weight = 1;
  double normaliser = 1;

  static HorizonShaping of(const TuningParams& tuning) {
    HorizonShaping s{tuning.cost_weights, tuning.terminal_weight, tuning.discount, tuning.first_weight, 0};
    for (int i = 0; i < kCostTerms; ++i) s.cost_weights[i] *= tuning.horizon_cost_weights[i];
    double factor = 1;  // exactly H when the discount and the first weight are 1
    for (int j = 1; j <= tuning.horizon; ++j, factor *= s.discount) s.normaliser += j == 1 ? s.first_weight : factor;
    return s;
  }
  bool is_plain() const {
    return cost_weights == HorizonShaping{}.cost_weights && terminal_weight == 0 && discount == 1 &&
           first_weight == 1;
  }
};

//! What every particle's horizon shares at sample k.
struct HorizonProblem {
  const Config* config = nullptr;
  const PredictionModel* model = nullptr;
  const Reference* reference = nullptr;  ///< at least k + horizon + 1 samples
  int k = 0;
  RobotState state;         ///< of the real plant at k
  Heading heading;          ///< cos and sin of state.theta
  TrackingError error;      ///< at k
  ControllerMemory memory;  ///< of the real run at k
  HorizonShaping shaping;
};

//! The particles to score: particle p has the `dimensions` parameters from
//! weights + p · dimensions (a column of Swarm::Matrix) and bound bounds[p] (bounds null: none),
//! and its fitness goes to fitness[p]. Every caller of a stream on one batch claims particles
//! from `next`, so several threads can share it.
struct HorizonBatch {
  const double* weights = nullptr;
  int dimensions = 0;
  const double* bounds = nullptr;
  double* fitness = nullptr;
  int count = 0;
  std::atomic<int>* next = nullptr;
};

//! Particles handed to lanes one at a time while a search runs: the lanes of every thread
//! claim from it and report to it, and it may have more particles later than now (the next
//! PSO iteration, once this one is complete). Implemented by SampleSearch (sample_search.hpp);
//! virtual, so that its work between iterations (moves, draws, personal bests) stays out of
//! the kernels compiled once per instruction set.
class ParticleQueue {
 public:
  struct Claim {
    int particle = 0;
    const double* weights = nullptr;  ///< the particle's parameters, `dimensions` of them
    int dimensions = 0;
    double bound = 0;  ///< its fitness can only count below this (+∞: none)
  };
  enum class Status { claimed, later, finished };
  //! A particle for thread `stream` (0 … the threads sharing the queue − 1) to score now,
  //! none yet (`later`: ask again), or none ever again.
  virtual Status claim(int stream, Claim& claim) = 0;
  //! The fitness of a claimed particle, and eq. 21's plain sum of the costs it predicted
  //! (the unshaped figure of the same horizon; +∞ where the fitness is).
  virtual void report(int particle, double fitness, double plain_total) = 0;
  //! Returns once `opened` differs from `seen`: for a thread whose lanes all wait. Spins a
  //! while, then sleeps, so a thread that was preempted gets the core.
  virtual void idle(std::uint32_t seen) = 0;
  //! Counts the rounds of particles opened (and the queue's finish): a claim that found none
  //! will find none until this changes, so a lane need not ask again before.
  std::atomic<std::uint32_t> opened{0};

 protected:
  ~ParticleQueue() = default;
};

template <int L>
struct LaneError {
  lanes::Real<L> x, y, theta;
};

//! wrap_angle (reference.cpp) in lanes: into (−π, π].
template <int L>
CDNC_LANES_INLINE lanes::Real<L> wrap_angle(lanes::Real<L> angle) {
  constexpr double pi = 3.14159265358979323846;
  return angle - 2 * pi * lanes::ceil<L>((angle - pi) / (2 * pi));
}

//! The reference at each lane's own sample.
template <int L>
struct LaneReference {
  lanes::Real<L> x, y, theta, wheel_right, wheel_left;
  CDNC_LANES_INLINE LaneReference(const Reference& ref, const int* samples) {
    for (int l = 0; l < L; ++l) {
      const int k = samples[l];
      x[l] = ref.x[k];
      y[l] = ref.y[k];
      theta[l] = ref.theta[k];
      wheel_right[l] = ref.wheel_right[k];
      wheel_left[l] = ref.wheel_left[k];
    }
  }
};

//! tracking_error (controller.cpp) in lanes, eqs. 8–10, with cos/sin of θ carried in `s`.
template <int L>
CDNC_LANES_INLINE LaneError<L> tracking_error(const LaneReference<L>& ref, const LaneState<L>& s) {
  const lanes::Real<L> dx = ref.x - s.x;
  const lanes::Real<L> dy = ref.y - s.y;
  return {dx * s.cos + dy * s.sin, dy * s.cos - dx * s.sin, wrap_angle<L>(ref.theta - s.theta)};
}

//! The CDNC's memory in lanes: e(k−1) and the applied τ(k−1).
template <int L>
struct LaneMemory {
  LaneError<L> error;
  lanes::Real<L> right, left;
};

//! The law's torques for every lane (law_lanes.hpp), then the actuator limit, each lane at its
//! own sample; `w` holds parameter d of every lane in w[d]. The CDNC also updates its memory.
template <int L, class Law>
CDNC_LANES_INLINE void lane_torques(Law, const Config& config, const Reference& ref, const lanes::Real<L>* w,
                                    const int* samples, const LaneState<L>& s, const LaneError<L>& e,
                                    LaneMemory<L>& m, lanes::Real<L>& right, lanes::Real<L>& left) {
  const laws::Error<L> error{e.x, e.y, e.theta};
  laws::LaneTorques<L> tau;
  if constexpr (std::is_same_v<Law, laws::CdncLaw>) {
    tau = laws::CdncLaw::torques<L>(w, error, {m.error.x, m.error.y, m.error.theta}, m.right, m.left);
  } else {
    lanes::Real<L> v_ref, omega_ref;
    for (int l = 0; l < L; ++l) {
      v_ref[l] = ref.v[samples[l]];
      omega_ref[l] = ref.omega[samples[l]];
    }
    tau = laws::baseline_torques<Law, L>(config.robot, w, {error, v_ref, omega_ref, s.v, s.omega});
  }
  const double limit = config.controller.torque_limit;
  right = lanes::clamp<L>(tau.right, -limit, limit);
  left = lanes::clamp<L>(tau.left, -limit, limit);
  // The network remembers what the actuator applied; the baselines keep no memory.
  if constexpr (std::is_same_v<Law, laws::CdncLaw>) m = {e, right, left};
}

//! Everything a lane carries for its particle.
template <int L>
struct Lanes {
  using Real = lanes::Real<L>;
  LaneState<L> state;
  LaneError<L> error;
  LaneMemory<L> memory;
  std::array<Real, kMaxWeights> w{};  ///< structure of arrays: weight d of every lane
  Real total{}, total_bound{}, factor{};
  Real plain{};  ///< the sum of the unweighted costs predicted (MODEL.md's fitness × samples)
  lanes::Mask<L> live{};      ///< all ones while the lane holds a particle
  lanes::Mask<L> predicted{}; ///< samples the lane has predicted for its particle
  int particle[L] = {};
  int sample[L] = {};                 ///< k + samples predicted: where the lane's robot is
};

//! Puts a particle into lane l: `weights` (`dimensions` of them), at `sample` from `state`
//! (cos/sin in `heading`) with `error` and the controller `memory`, its running total bounded
//! by `bound`.
template <int L>
CDNC_LANES_INLINE void load_lane(Lanes<L>& a, int l, int particle, const double* weights, int dimensions,
                                 double bound, int sample, const RobotState& state, const Heading& heading,
                                 const TrackingError& error, const ControllerMemory& memory) {
  for (int d = 0; d < dimensions; ++d) a.w[d][l] = weights[d];
  a.particle[l] = particle;
  a.sample[l] = sample;
  a.live[l] = -1;
  a.predicted[l] = 0;
  a.total[l] = 0;
  a.plain[l] = 0;
  a.total_bound[l] = bound;
  const double fields[] = {state.x, state.y, state.theta, state.v, state.omega, heading.cos, heading.sin};
  lanes::Real<L>* lane_state[] = {&a.state.x, &a.state.y, &a.state.theta, &a.state.v, &a.state.omega,
                                  &a.state.cos, &a.state.sin};
  for (int f = 0; f < 7; ++f) (*lane_state[f])[l] = fields[f];
  a.error.x[l] = error.x;
  a.error.y[l] = error.y;
  a.error.theta[l] = error.theta;
  a.memory.error.x[l] = memory.error.x;
  a.memory.error.y[l] = memory.error.y;
  a.memory.error.theta[l] = memory.error.theta;
  a.memory.right[l] = memory.torques.right;
  a.memory.left[l] = memory.torques.left;
}

//! Gives lane l the next unclaimed particle of `batch`, at `sample` from `state` (cos/sin in
//! `heading`) with `error` and the controller `memory`, its bound times `bound_scale`; false
//! if none is left.
template <int L>
CDNC_LANES_INLINE bool claim(const HorizonBatch& batch, Lanes<L>& a, int l, int sample, double bound_scale,
                             const RobotState& state, const Heading& heading, const TrackingError& error,
                             const ControllerMemory& memory) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const int p = batch.next->fetch_add(1, std::memory_order_relaxed);
  if (p >= batch.count) {
    a.live[l] = 0;  // the lane idles on: its results are not read
    return false;
  }
  const double bound = (batch.bounds != nullptr ? batch.bounds[p] : kInf) * bound_scale;
  load_lane<L>(a, l, p, batch.weights + static_cast<std::ptrdiff_t>(p) * batch.dimensions, batch.dimensions,
               bound, sample, state, heading, error, memory);
  return true;
}

//! Gives the fitness of every `done` lane's particle to give(lanes, l, fitness), counts its
//! samples into `advances` and gives the lane the next particle by take(lanes, l); true while
//! any lane still has one.
template <int L, class Give, class Take>
CDNC_LANES_INLINE bool hand_over(Lanes<L>& a, lanes::Mask<L> done, lanes::Real<L> fitness,
                                 std::uint64_t& advances, Give&& give, Take&& take) {
  bool any_live = false;
  for (int l = 0; l < L; ++l) {
    if (done[l]) {
      give(a, l, fitness[l]);
      advances += static_cast<std::uint64_t>(a.predicted[l]);
      take(a, l);
    }
    any_live |= a.live[l] != 0;
  }
  return any_live;
}

//! Scores the particles that take(lanes, l) puts into lanes, L at a time, gives each fitness to
//! source.give(particle, fitness) and adds the samples predicted to `advances`. Returns once
//! every lane is idle and source.more() says no particle will come.
template <int L, class Source, class Take>
CDNC_LANES_INLINE void horizon_lanes(const HorizonProblem& pb, Source& source, Take&& take,
                                     std::uint64_t& advances) {
  using Real = lanes::Real<L>;
  using Mask = lanes::Mask<L>;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const Config& config = *pb.config;
  const PredictionModel& model = *pb.model;
  const Reference& ref = *pb.reference;
  const int horizon = config.tuning.horizon;
  const HorizonShaping& shaping = pb.shaping;

  Lanes<L> a;
  bool any_live = false;
  for (int l = 0; l < L; ++l) any_live |= take(a, l);
  for (;;) {
    if (!any_live) {
      if (!source.more()) return;
      source.idle();
      for (int l = 0; l < L; ++l) any_live |= take(a, l);
      continue;
    }
    Real right, left;
    laws::with_law(config.controller.kind, [&](auto law) {
      lane_torques<L>(law, config, ref, a.w.data(), a.sample, a.state, a.error, a.memory, right, left);
    });
    advance<L>(model, a.state, right, left);
    a.predicted -= a.live;  // live lanes are all ones: −1
    for (int l = 0; l < L; ++l) a.sample[l] += a.live[l] != 0;  // idle lanes stay in range
    const Mask diverged = ~is_finite<L>(a.state);
    const LaneReference<L> at(ref, a.sample);  // where each lane's robot now is
    a.error = tracking_error<L>(at, a.state);
    const LaneError<L>& e = a.error;
    const Real off_right = at.wheel_right - (a.state.v + a.state.omega * model.half_track) * model.inv_radius;
    const Real off_left = at.wheel_left - (a.state.v - a.state.omega * model.half_track) * model.inv_radius;
    const Real terms[kCostTerms] = {e.x * e.x, e.y * e.y, e.theta * e.theta, off_right * off_right,
                                    off_left * off_left};
    for (int i = 0; i < kCostTerms; ++i) a.total += a.factor * shaping.cost_weights[i] * terms[i];
    // The same sums with MODEL.md's plain fitness (factor and weights 1, no terminal cost), so
    // that the best's unshaped figure needs no evaluation of its own.
    for (int i = 0; i < kCostTerms; ++i) a.plain += terms[i];
    const Mask last = a.predicted == horizon;
    if (shaping.terminal_weight > 0) {
      a.total = last ? a.total + a.factor * shaping.terminal_weight * (e.x * e.x + e.y * e.y) : a.total;
    }
    const Mask over = a.total >= a.total_bound;
    // γ^(j−1) from the second sample on, the same chain of products whatever the first weight.
    a.factor = a.predicted == 1 ? lanes::broadcast<L>(shaping.discount) : a.factor * shaping.discount;
    // A lane is done when its prediction diverged, its total reached the bound (+∞ for both) or
    // its horizon is complete; it then takes the next particle.
    const Mask done = a.live & (diverged | over | last);
    if (!lanes::any<L>(done)) {
      // Lanes idle while the source has nothing may get a particle of its next round.
      if (source.more() && !lanes::all<L>(a.live)) {
        for (int l = 0; l < L; ++l) {
          if (!a.live[l]) take(a, l);
        }
      }
      continue;
    }
    const Real fitness = (diverged | over) ? lanes::broadcast<L>(kInf) : a.total / shaping.normaliser;
    auto give = [&](const Lanes<L>& lanes, int l, double f) { source.template give<L>(lanes, l, f); };
    any_live = hand_over<L>(a, done, fitness, advances, give, take);
  }
}

//! The particles of `queue` as horizon_lanes() takes them: claimed one at a time, and more
//! may come until the queue has finished.
struct QueueSource {
  ParticleQueue& queue;
  bool finished = false;
  std::uint32_t exhausted = ~0u;  ///< queue.opened when a claim last found nothing
  template <int L>
  void give(const Lanes<L>& a, int l, double fitness) const {
    queue.report(a.particle[l], fitness, fitness == std::numeric_limits<double>::infinity() ? fitness : a.plain[l]);
  }
  bool more() const { return !finished; }
  void idle() const { queue.idle(exhausted); }
};

//! Scores the particles of `queue` with this thread's L lanes until the queue has finished,
//! and adds the samples predicted to `advances`. Any number of threads may share one queue.
template <int L>
CDNC_LANES_INLINE void queue_stream(const HorizonProblem& pb, ParticleQueue& queue, int stream,
                                    std::uint64_t& advances) {
  QueueSource source{queue};
  auto take = [&](Lanes<L>& lanes, int l) {
    // Read before the claim, so that a round opened meanwhile makes the lane ask again.
    const std::uint32_t opened = queue.opened.load(std::memory_order_acquire);
    ParticleQueue::Claim c;
    const ParticleQueue::Status status = source.finished || opened == source.exhausted
                                             ? ParticleQueue::Status::later
                                             : queue.claim(stream, c);
    if (status != ParticleQueue::Status::claimed) {
      source.finished |= status == ParticleQueue::Status::finished;
      if (status == ParticleQueue::Status::later) source.exhausted = opened;
      lanes.live[l] = 0;
      return false;
    }
    load_lane<L>(lanes, l, c.particle, c.weights, c.dimensions, c.bound * pb.shaping.normaliser, pb.k, pb.state,
                 pb.heading, pb.error, pb.memory);
    lanes.factor[l] = pb.shaping.first_weight;  // sample 1's weight, then γ^(j−1) (horizons only)
    return true;
  };
  horizon_lanes<L>(pb, source, take, advances);
}

}  // namespace cdnc::detail

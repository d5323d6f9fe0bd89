// cdnc_scalar_port: a straightforward scalar port of docs/spec/MODEL.md's on-line PSO tuning,
// written from MODEL.md (and the paper's eqs. 8–20 it cites) alone, as the yardstick that the
// README's benchmark table measures the project against.
//
// "Straightforward" on purpose: one thread, no SIMD, no batching, no early exit, no analytic
// shortcuts. Every fitness evaluation predicts its whole horizon with classic RK4 calling
// std::cos, std::sin and std::tanh. MODEL.md asks only that any thread count give the same bits;
// it describes no parallel scheme, so this port runs on one thread (compare CPU times, not only
// wall times, against a run with --threads 2).
//
// It reads no files: it runs MODEL.md's default configuration (the "paper" preset, on-line
// tuning, seed 1; `--seed N` changes only pso.seed, to compare MSEs over seeds) and prints one
// JSON line,
//   {"wall_s": ..., "cpu_s": ..., "mse": ..., "samples": ...}
// with the in-process wall and CPU time of the whole run, eq. 21's MSE of the real run and the
// number of samples it took. The random generator is the project's (xoshiro256** seeded through
// splitmix64), so that a seed means the same stream of numbers; the order of the draws is this
// port's own (initial positions particle by particle, then r1, r2 per dimension per move).

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <limits>
#include <vector>

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kWeights = 17;  // v11 v12 v13 v24 v25 v26 v37 v38 v39 w11 w12 w13 w21 w22 w23 M1 M2

using Weights = std::array<double, kWeights>;

//! MODEL.md's defaults ("paper" preset, on-line tuning).
struct Config {
  double wheel_radius = 0.075;     ///< r [m]
  double track_width = 0.39;       ///< L [m]
  double mass = 10.0;              ///< m [kg]
  double inertia = 0.34;           ///< I [kg m^2]
  double max_wheel_speed = 13.33;  ///< [rad/s]
  double sample_time = 0.4;        ///< Ts [s]
  int substeps = 10;               ///< RK4 substeps per sample
  double duration = 120.0;         ///< [s]
  double x0 = 0.2;                 ///< initial pose [m]
  double y0 = 0.0;                 ///< [m]
  double theta0 = 0.0;             ///< [rad]
  double disturbance_amplitude = 0.01;  ///< A [m/s and rad/s]
  double disturbance_frequency = 2.0;   ///< f [rad/s]
  double torque_limit = 3.0;       ///< [N m]
  int particles = 20;
  int iterations = 25;             ///< PSO moves per sample
  double inertia_weight = 0.7298;  ///< w of eq. 22
  double c1 = 1.49618;
  double c2 = 1.49618;
  double velocity_clamp = 0.2;     ///< fraction of each dimension's range
  std::uint64_t seed = 1;
  int horizon = 20;                ///< H [samples]
  Weights lower{-3, -3, -3, -3, -3, -3, -3, -3, -3, -3, -3, -3, -3, -3, -3, 0, 0};
  Weights upper{3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 0.99, 0.99};

  int samples() const { return static_cast<int>(std::lround(duration / sample_time)); }
};

//! xoshiro256** seeded through splitmix64, the same generator as the project's.
class Random {
 public:
  explicit Random(std::uint64_t seed) {
    for (auto& word : state_) word = splitmix64(seed);
  }
  std::uint64_t next() {
    const std::uint64_t result = rotl(state_[1] * 5, 7) * 9;
    const std::uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }
  //! Uniform in [0, 1), 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static std::uint64_t splitmix64(std::uint64_t& x) {
    std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  std::uint64_t state_[4];
};

//! Wraps an angle into (−π, π].
double wrap_angle(double a) {
  double r = std::fmod(a, 2.0 * kPi);
  if (r > kPi) {
    r -= 2.0 * kPi;
  } else if (r <= -kPi) {
    r += 2.0 * kPi;
  }
  return r;
}

//! The reference of eqs. 24–26 on the sample grid, tabulated past the run's end for the horizon.
struct Reference {
  std::vector<double> x, y, theta, wheel_right, wheel_left;
};

Reference make_reference(const Config& c, int count) {
  // θ_r(k) needs p(k+1), ω_r(k) needs θ_r(k+1): two points more than rows.
  const int points = count + 2;
  std::vector<double> px(points), py(points);
  for (int k = 0; k < points; ++k) {
    const double t = k * c.sample_time;
    px[k] = 1.5 * std::cos(kPi * t / 60.0) - std::cos(5.0 * kPi * t / 60.0);  // eq. 24
    py[k] = 1.5 * std::sin(kPi * t / 60.0) - std::sin(4.0 * kPi * t / 60.0);  // eq. 25
  }
  std::vector<double> theta(points - 1);
  for (int k = 0; k + 1 < points; ++k) {
    const double raw = std::atan2(py[k + 1] - py[k], px[k + 1] - px[k]);  // eq. 26
    theta[k] = k == 0 ? raw : theta[k - 1] + wrap_angle(raw - theta[k - 1]);  // unwrapped
  }
  Reference ref;
  for (int k = 0; k < count; ++k) {
    const double v = std::hypot(px[k + 1] - px[k], py[k + 1] - py[k]) / c.sample_time;
    const double omega = (theta[k + 1] - theta[k]) / c.sample_time;
    ref.x.push_back(px[k]);
    ref.y.push_back(py[k]);
    ref.theta.push_back(theta[k]);
    ref.wheel_right.push_back((v + omega * c.track_width / 2.0) / c.wheel_radius);
    ref.wheel_left.push_back((v - omega * c.track_width / 2.0) / c.wheel_radius);
  }
  return ref;
}

//! Plant state s = (x, y, θ, v, ω).
struct State {
  double x, y, theta, v, omega;
};

State add_scaled(const State& s, double a, const State& k) {
  return {s.x + a * k.x, s.y + a * k.y, s.theta + a * k.theta, s.v + a * k.v, s.omega + a * k.omega};
}

bool is_finite(const State& s) {
  return std::isfinite(s.x) && std::isfinite(s.y) && std::isfinite(s.theta) && std::isfinite(s.v) &&
         std::isfinite(s.omega);
}

double wheel_right(const Config& c, const State& s) { return (s.v + s.omega * c.track_width / 2.0) / c.wheel_radius; }
double wheel_left(const Config& c, const State& s) { return (s.v - s.omega * c.track_width / 2.0) / c.wheel_radius; }

//! Eqs. 2 and 7 with the kinematic disturbance d on v and ω.
State derivative(const Config& c, const State& s, double tau_r, double tau_l, double d) {
  return {(s.v + d) * std::cos(s.theta),
          (s.v + d) * std::sin(s.theta),
          s.omega + d,
          (tau_r + tau_l) / (c.mass * c.wheel_radius),
          c.track_width * (tau_r - tau_l) / (2.0 * c.wheel_radius * c.inertia)};
}

//! One sample of zero-order-hold torques: `substeps` classic RK4 steps from time t0, each
//! followed by the wheel-speed clamp. `disturbed` false is the prediction model.
void advance_sample(const Config& c, State& s, double tau_r, double tau_l, double t0, bool disturbed) {
  const double h = c.sample_time / c.substeps;
  auto disturbance = [&](double t) {
    return disturbed ? c.disturbance_amplitude * std::sin(c.disturbance_frequency * t) : 0.0;
  };
  for (int i = 0; i < c.substeps; ++i) {
    const double t = t0 + i * h;
    const State k1 = derivative(c, s, tau_r, tau_l, disturbance(t));
    const State k2 = derivative(c, add_scaled(s, h / 2.0, k1), tau_r, tau_l, disturbance(t + h / 2.0));
    const State k3 = derivative(c, add_scaled(s, h / 2.0, k2), tau_r, tau_l, disturbance(t + h / 2.0));
    const State k4 = derivative(c, add_scaled(s, h, k3), tau_r, tau_l, disturbance(t + h));
    s.x += h / 6.0 * (k1.x + 2.0 * k2.x + 2.0 * k3.x + k4.x);
    s.y += h / 6.0 * (k1.y + 2.0 * k2.y + 2.0 * k3.y + k4.y);
    s.theta += h / 6.0 * (k1.theta + 2.0 * k2.theta + 2.0 * k3.theta + k4.theta);
    s.v += h / 6.0 * (k1.v + 2.0 * k2.v + 2.0 * k3.v + k4.v);
    s.omega += h / 6.0 * (k1.omega + 2.0 * k2.omega + 2.0 * k3.omega + k4.omega);
    // Wheel speed limit: clamp the wheels, then v and ω from the clamped wheels.
    const double right = std::clamp(wheel_right(c, s), -c.max_wheel_speed, c.max_wheel_speed);
    const double left = std::clamp(wheel_left(c, s), -c.max_wheel_speed, c.max_wheel_speed);
    s.v = c.wheel_radius * (right + left) / 2.0;
    s.omega = c.wheel_radius * (right - left) / c.track_width;
  }
}

struct Errors {
  double x, y, theta;
};

//! Eqs. 8–10, the heading error wrapped into (−π, π].
Errors tracking_errors(const Reference& ref, int k, const State& s) {
  const double dx = ref.x[k] - s.x;
  const double dy = ref.y[k] - s.y;
  return {dx * std::cos(s.theta) + dy * std::sin(s.theta), dy * std::cos(s.theta) - dx * std::sin(s.theta),
          wrap_angle(ref.theta[k] - s.theta)};
}

//! Eq. 21's per-sample cost c(k).
double sample_cost(const Config& c, const Reference& ref, int k, const Errors& e, const State& s) {
  const double dr = ref.wheel_right[k] - wheel_right(c, s);
  const double dl = ref.wheel_left[k] - wheel_left(c, s);
  return e.x * e.x + e.y * e.y + e.theta * e.theta + dr * dr + dl * dl;
}

//! What the network remembers: e(k−1) and the applied (clamped) τ(k−1).
struct Memory {
  Errors e{0.0, 0.0, 0.0};
  double tau_r = 0.0;
  double tau_l = 0.0;
};

//! Eqs. 11–20: the torques at this sample, clamped to the torque limit; the memory moves on.
void cdnc_torques(const Config& c, const Weights& w, const Errors& e, Memory& m) {
  const double net_x = e.x * w[0] + (e.x + m.e.x) * w[1] + (e.x - m.e.x) * w[2];                  // eq. 11
  const double net_y = e.y * w[3] + (e.y + m.e.y) * w[4] + (e.y - m.e.y) * w[5];                  // eq. 12
  const double net_t = e.theta * w[6] + (e.theta + m.e.theta) * w[7] + (e.theta - m.e.theta) * w[8];  // eq. 13
  const double o_x = std::tanh(net_x / 2.0);  // eqs. 14–16: 2/(1+e^−x) − 1 = tanh(x/2)
  const double o_y = std::tanh(net_y / 2.0);
  const double o_t = std::tanh(net_t / 2.0);
  const double net1 = o_x * w[9] + o_y * w[10] + o_t * w[11];   // eq. 17
  const double net2 = o_x * w[12] + o_y * w[13] + o_t * w[14];  // eq. 18
  m.tau_r = std::clamp(net1 + w[15] * m.tau_r, -c.torque_limit, c.torque_limit);  // eq. 19
  m.tau_l = std::clamp(net2 + w[16] * m.tau_l, -c.torque_limit, c.torque_limit);  // eq. 20
  m.e = e;
}

//! A particle's on-line fitness at sample k: the mean cost of samples k+1 … k+H predicted by the
//! disturbance-free model from the current state and memory; +∞ once the prediction diverges.
double predicted_fitness(const Config& c, const Reference& ref, int k, const State& state, const Memory& memory,
                         const Weights& w) {
  State s = state;
  Memory m = memory;
  Errors e = tracking_errors(ref, k, s);
  double sum = 0.0;
  for (int j = 1; j <= c.horizon; ++j) {
    cdnc_torques(c, w, e, m);
    advance_sample(c, s, m.tau_r, m.tau_l, 0.0, false);
    if (!is_finite(s)) return std::numeric_limits<double>::infinity();
    e = tracking_errors(ref, k + j, s);
    sum += sample_cost(c, ref, k + j, e, s);
  }
  return sum / c.horizon;
}

//! Global-best PSO (eqs. 22–23) whose swarm carries over from sample to sample.
class Swarm {
 public:
  Swarm(const Config& c, Random& rng) : c_(c), rng_(rng), n_(c.particles) {
    position_.resize(n_);
    velocity_.assign(n_, Weights{});
    best_.resize(n_);
    best_fitness_.assign(n_, std::numeric_limits<double>::infinity());
    for (int d = 0; d < kWeights; ++d) max_speed_[d] = c.velocity_clamp * (c.upper[d] - c.lower[d]);
    for (auto& x : position_) {
      for (int d = 0; d < kWeights; ++d) x[d] = c.lower[d] + (c.upper[d] - c.lower[d]) * rng_.uniform();
    }
  }

  //! Tunes at sample k: scores the start positions (first sample) or re-scores every personal
  //! best (the state has moved), then `iterations` moves; returns the global best's weights.
  const Weights& tune(const Reference& ref, int k, const State& s, const Memory& m) {
    for (int i = 0; i < n_; ++i) {
      if (first_) {
        best_[i] = position_[i];
      }
      best_fitness_[i] = predicted_fitness(c_, ref, k, s, m, best_[i]);
    }
    first_ = false;
    pick_global_best();
    for (int it = 0; it < c_.iterations; ++it) {
      for (int i = 0; i < n_; ++i) move(i);
      for (int i = 0; i < n_; ++i) {
        const double f = predicted_fitness(c_, ref, k, s, m, position_[i]);
        if (f < best_fitness_[i]) {
          best_fitness_[i] = f;
          best_[i] = position_[i];
        }
      }
      pick_global_best();
    }
    return best_[global_];
  }

 private:
  void pick_global_best() {
    global_ = 0;
    for (int i = 1; i < n_; ++i) {
      if (best_fitness_[i] < best_fitness_[global_]) global_ = i;
    }
  }

  void move(int i) {
    Weights& x = position_[i];
    Weights& v = velocity_[i];
    const Weights& p = best_[i];
    const Weights& g = best_[global_];
    for (int d = 0; d < kWeights; ++d) {
      const double r1 = rng_.uniform();
      const double r2 = rng_.uniform();
      v[d] = c_.inertia_weight * v[d] + c_.c1 * r1 * (p[d] - x[d]) + c_.c2 * r2 * (g[d] - x[d]);  // eq. 22
      v[d] = std::clamp(v[d], -max_speed_[d], max_speed_[d]);
      x[d] = std::clamp(x[d] + v[d], c_.lower[d], c_.upper[d]);  // eq. 23, kept in the box
    }
  }

  const Config& c_;
  Random& rng_;
  int n_;
  std::vector<Weights> position_, velocity_, best_;
  std::vector<double> best_fitness_;
  Weights max_speed_{};
  int global_ = 0;
  bool first_ = true;
};

struct Outcome {
  double mse;
  int samples;
};

//! The on-line run: at each sample tune, then drive the real (disturbed) plant for one sample
//! with the global best's torques.
Outcome run_online(const Config& c) {
  const int n = c.samples();
  const Reference ref = make_reference(c, n + c.horizon);
  Random rng(c.seed);
  Swarm swarm(c, rng);
  State s{c.x0, c.y0, c.theta0, 0.0, 0.0};
  Memory m;
  double total = 0.0;
  int taken = 0;
  for (int k = 0; k < n; ++k) {
    const Errors e = tracking_errors(ref, k, s);
    total += sample_cost(c, ref, k, e, s);
    ++taken;
    const Weights& w = swarm.tune(ref, k, s, m);
    cdnc_torques(c, w, e, m);
    advance_sample(c, s, m.tau_r, m.tau_l, k * c.sample_time, true);
    if (!is_finite(s)) break;  // the run ends where its state stops being finite
  }
  return {total / taken, taken};
}

}  // namespace

int main(int argc, char** argv) {
  Config config;
  if (argc == 3 && std::strcmp(argv[1], "--seed") == 0) {
    config.seed = std::strtoull(argv[2], nullptr, 10);
  } else if (argc != 1) {
    std::fprintf(stderr, "usage: cdnc_scalar_port [--seed N]\n");
    return 2;
  }
  const auto wall_start = std::chrono::steady_clock::now();
  const std::clock_t cpu_start = std::clock();
  const Outcome outcome = run_online(config);
  const double cpu = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  std::printf("{\"wall_s\": %.4f, \"cpu_s\": %.4f, \"mse\": %.17g, \"samples\": %d}\n", wall, cpu, outcome.mse,
              outcome.samples);
  return 0;
}

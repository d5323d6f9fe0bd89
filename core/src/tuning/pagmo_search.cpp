#include "tuning/pagmo_search.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <utility>
#include <variant>

#include <pagmo/algorithms/cmaes.hpp>
#include <pagmo/algorithms/sade.hpp>
#include <pagmo/algorithms/xnes.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>

#include "cdnc/random.hpp"

namespace cdnc::detail {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

//! Thrown by the recording problem once it holds a whole generation's candidates.
struct Recorded {};

//! What the recording and the replaying problem share with the search: a generation's
//! candidates, their scores, and the incumbent.
struct Oracle {
  enum class Mode { record, replay };
  Mode mode = Mode::replay;
  int dimensions = 0;
  std::vector<double> lower, upper;
  const BatchFitness* evaluate = nullptr;
  std::vector<double> recorded;  ///< the generation's candidates, one after another
  std::vector<double> fitness, plain;
  std::size_t next = 0;  ///< the replay's next candidate
  std::size_t expected = 0;  ///< candidates a generation (the population's size)
  //! Whether the recording stops the copy at the generation's last candidate (cmaes, xnes: the
  //! update it skips costs more than the throw) or lets it finish (sade: a throw through
  //! pagmo's frames costs more than its selection).
  bool stop_at_last = true;
  std::uint64_t evaluations = 0, misses = 0;
  double lone_seconds = 0;  ///< inside the replay's lone scoring
  std::vector<double> incumbent;
  double incumbent_fitness = kInf;
  double incumbent_plain = kInf;

  void offer(const double* x, double f, double p) {
    // Strictly better, or the first: the earliest of equal candidates stays.
    if (f < incumbent_fitness || incumbent.empty()) {
      incumbent.assign(x, x + dimensions);
      incumbent_fitness = f;
      incumbent_plain = p;
    }
  }

  double answer(const pagmo::vector_double& x) {
    if (mode == Mode::record) {
      recorded.insert(recorded.end(), x.begin(), x.end());
      // The generation's last candidate: the copy's update would be wasted work.
      if (stop_at_last && recorded.size() >= expected * static_cast<std::size_t>(dimensions)) throw Recorded{};
      return kInf;
    }
    const auto d = static_cast<std::size_t>(dimensions);
    double f = 0, p = 0;
    if (next < fitness.size() && std::memcmp(recorded.data() + next * d, x.data(), d * sizeof(double)) == 0) {
      f = fitness[next];
      p = plain[next];
    } else {
      ++misses;
      ++evaluations;
      const auto start = std::chrono::steady_clock::now();
      (*evaluate)(x.data(), 1, &f, &p);
      lone_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (f != f) f = kInf;
    }
    ++next;
    offer(x.data(), f, p);
    return f;
  }
};

//! The pagmo problem: the box, and a fitness that the oracle answers.
struct KernelProblem {
  std::shared_ptr<Oracle> oracle;
  pagmo::vector_double fitness(const pagmo::vector_double& x) const { return {oracle->answer(x)}; }
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
    return {oracle->lower, oracle->upper};
  }
  std::string get_name() const { return "cdnc batch kernels"; }
};

using Algorithm = std::variant<pagmo::cmaes, pagmo::xnes, pagmo::sade>;

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

//! pagmo's seeds are 32 bits: both halves of pso.seed count.
unsigned pagmo_seed(std::uint64_t seed) { return static_cast<unsigned>(seed ^ (seed >> 32)); }

Algorithm make_algorithm(const Config& config) {
  const TuningParams& t = config.tuning;
  const unsigned seed = pagmo_seed(config.pso.seed);
  // One generation a call, memory kept between calls (the on-line state carried from sample to
  // sample); no stopping on tolerances (0): the budget alone ends a search.
  switch (t.optimizer) {
    case OptimizerKind::cmaes:
      return pagmo::cmaes(1, t.cmaes.cc, t.cmaes.cs, t.cmaes.c1, t.cmaes.cmu, t.cmaes.sigma0, 0, 0, true,
                          t.cmaes.force_bounds, seed);
    case OptimizerKind::xnes:
      return pagmo::xnes(1, t.xnes.eta_mu, t.xnes.eta_sigma, t.xnes.eta_b, t.xnes.sigma0, 0, 0, true,
                         t.xnes.force_bounds, seed);
    case OptimizerKind::sade:
      return pagmo::sade(1, static_cast<unsigned>(t.sade.variant), static_cast<unsigned>(t.sade.variant_adptv), 0,
                         0, true, seed);
    case OptimizerKind::pso: break;
  }
  throw std::logic_error("PagmoSearch needs a pagmo optimiser, not pso");
}

//! The oracle of a configuration's box.
std::shared_ptr<Oracle> make_oracle(const Config& config) {
  auto oracle = std::make_shared<Oracle>();
  oracle->dimensions = config.pso.lower.size();
  oracle->lower.assign(config.pso.lower.data(), config.pso.lower.data() + oracle->dimensions);
  oracle->upper.assign(config.pso.upper.data(), config.pso.upper.data() + oracle->dimensions);
  return oracle;
}

}  // namespace

struct PagmoSearch::Impl {
  std::shared_ptr<Oracle> oracle;
  Algorithm algorithm;
  pagmo::problem problem;
  pagmo::population population;
  int size = 0;
  std::uint64_t seed = 1;
  double generation_seconds = 0, recording_seconds = 0;

  explicit Impl(const Config& config)
      : oracle(make_oracle(config)),
        algorithm(make_algorithm(config)),
        problem(KernelProblem{oracle}),
        population(problem, 0u, 0u),
        size(population_size(config)),
        seed(config.pso.seed) {
    oracle->stop_at_last = config.tuning.optimizer != OptimizerKind::sade;
  }

  //! A population of the candidates xs (one after another) with their scores, offered to the
  //! incumbent.
  void refill(const std::vector<double>& xs, const std::vector<double>& f, const std::vector<double>& p) {
    const auto d = static_cast<std::size_t>(oracle->dimensions);
    population = pagmo::population(problem, 0u, 0u);
    for (std::size_t i = 0; i < f.size(); ++i) {
      pagmo::vector_double x(xs.begin() + static_cast<std::ptrdiff_t>(i * d),
                             xs.begin() + static_cast<std::ptrdiff_t>((i + 1) * d));
      population.push_back(std::move(x), pagmo::vector_double{f[i]});
      oracle->offer(xs.data() + i * d, f[i], p[i]);
    }
  }

  void score(const BatchFitness& evaluate, const std::vector<double>& xs, std::vector<double>& f,
             std::vector<double>& p) {
    const auto count = xs.size() / static_cast<std::size_t>(oracle->dimensions);
    f.assign(count, 0);
    p.assign(count, 0);
    if (count > 0) evaluate(xs.data(), static_cast<int>(count), f.data(), p.data());
    for (double& v : f) v = v != v ? kInf : v;
    oracle->evaluations += count;
  }
};

PagmoSearch::PagmoSearch(const Config& config) : impl_(std::make_unique<Impl>(config)) {}
PagmoSearch::~PagmoSearch() = default;

int PagmoSearch::population() const { return impl_->size; }
const std::vector<double>& PagmoSearch::incumbent() const { return impl_->oracle->incumbent; }
double PagmoSearch::incumbent_fitness() const { return impl_->oracle->incumbent_fitness; }
double PagmoSearch::incumbent_plain() const { return impl_->oracle->incumbent_plain; }
std::uint64_t PagmoSearch::evaluations() const { return impl_->oracle->evaluations; }
std::uint64_t PagmoSearch::misses() const { return impl_->oracle->misses; }
double PagmoSearch::generation_seconds() const { return impl_->generation_seconds - impl_->oracle->lone_seconds; }
double PagmoSearch::recording_seconds() const { return impl_->recording_seconds; }

void PagmoSearch::start(const BatchFitness& evaluate) {
  Oracle& o = *impl_->oracle;
  o.evaluate = &evaluate;
  // Uniform in the box from the project's generator, as make_swarm draws the swarm.
  Random random(impl_->seed);
  std::vector<double> xs(static_cast<std::size_t>(impl_->size) * o.dimensions);
  for (int i = 0; i < impl_->size; ++i) {
    for (int d = 0; d < o.dimensions; ++d) {
      const auto j = static_cast<std::size_t>(d);
      xs[static_cast<std::size_t>(i) * o.dimensions + j] = o.lower[j] + random.uniform() * (o.upper[j] - o.lower[j]);
    }
  }
  std::vector<double> f, p;
  impl_->score(evaluate, xs, f, p);
  impl_->refill(xs, f, p);
}

void PagmoSearch::rescore(const BatchFitness& evaluate) {
  Oracle& o = *impl_->oracle;
  o.evaluate = &evaluate;
  std::vector<double> xs;
  for (const auto& x : impl_->population.get_x()) xs.insert(xs.end(), x.begin(), x.end());
  const std::vector<double> incumbent = o.incumbent;
  xs.insert(xs.end(), incumbent.begin(), incumbent.end());
  std::vector<double> f, p;
  impl_->score(evaluate, xs, f, p);
  // The incumbent first, so that it stays on a tie with a member of the population.
  o.incumbent.clear();
  o.incumbent_fitness = kInf;
  o.offer(incumbent.data(), f.back(), p.back());
  xs.resize(xs.size() - incumbent.size());
  f.pop_back();
  p.pop_back();
  impl_->refill(xs, f, p);
}

bool PagmoSearch::evolve(long long budget, const BatchFitness& evaluate, const std::function<bool()>& stop,
                         const std::function<void()>& on_generation) {
  Impl& s = *impl_;
  Oracle& o = *s.oracle;
  o.evaluate = &evaluate;
  for (long long spent = 0; spent + s.size <= budget; spent += s.size) {
    if (stop && stop()) return false;
    // The recording pass: a copy of the algorithm (state and random stream) and of the population.
    o.mode = Oracle::Mode::record;
    o.recorded.clear();
    o.expected = static_cast<std::size_t>(s.size);
    auto start = std::chrono::steady_clock::now();
    try {
      std::visit([&](const auto& algorithm) {
        auto copy = algorithm;
        (void)copy.evolve(s.population);
      }, s.algorithm);
    } catch (const Recorded&) {
      // the normal way out: the copy stops at its generation's last candidate
    }
    s.recording_seconds += seconds_since(start);
    s.score(evaluate, o.recorded, o.fitness, o.plain);
    // The real generation, answered from the batch.
    o.mode = Oracle::Mode::replay;
    o.next = 0;
    start = std::chrono::steady_clock::now();
    std::visit([&](auto& algorithm) { s.population = algorithm.evolve(std::move(s.population)); }, s.algorithm);
    s.generation_seconds += seconds_since(start);
    if (on_generation) on_generation();
  }
  return true;
}

PopulationSpread PagmoSearch::spread() const {
  const Oracle& o = *impl_->oracle;
  const auto& xs = impl_->population.get_x();
  const auto& fs = impl_->population.get_f();
  PopulationSpread spread;
  if (xs.empty()) return spread;
  double sum = 0, best = kInf, worst = -kInf, distances = 0;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const double f = fs[i][0];
    sum += f;
    best = std::min(best, f);
    worst = std::max(worst, f);
    double squares = 0;
    for (int d = 0; d < o.dimensions; ++d) {
      const auto j = static_cast<std::size_t>(d);
      const double width = o.upper[j] - o.lower[j];
      const double u = width > 0 ? (xs[i][j] - o.incumbent[j]) / width : 0.0;
      squares += u * u;
    }
    distances += o.dimensions > 0 ? std::sqrt(squares / o.dimensions) : 0.0;
  }
  // The incumbent's fitness is the best the search holds (it may have left the population).
  spread.best = std::min(best, o.incumbent_fitness);
  spread.mean = sum / static_cast<double>(xs.size());
  spread.worst = worst;
  spread.diversity = distances / static_cast<double>(xs.size());
  return spread;
}

}  // namespace cdnc::detail

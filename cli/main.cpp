// cdnc: the simulation core on the command line. Reads a JSON configuration from a file or
// stdin, prints a JSON result on stdout. Bad input: a message naming the field on stderr and
// exit status 2. Output that cannot be written (a full disk): a message on
// stderr and exit status 1, so that a batch job never "succeeds" with a truncated file.

#include <cerrno>
#include <cstdio>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <atomic>
#include <chrono>
#include <sstream>
#include <optional>
#include <string>
#include <tuple>
#include <utility>

#include <unistd.h>

#include "cdnc/io/json.hpp"
#include "cdnc/io/optimizers_json.hpp"
#include "cdnc/io/study_json.hpp"

namespace {

constexpr int kBadInput = 2;
constexpr int kWriteFailed = 1;

#ifndef CDNC_VERSION
#define CDNC_VERSION "0.0.0"
#endif

const char* kUsage = R"(usage:
  cdnc simulate FILE|-              run fixed weights or open-loop torques
  cdnc tune [--threads N] [--simd PATH] FILE|-
                                    tune the controller by PSO (offline or online)
  cdnc compare [--threads N] [--simd PATH] FILE|-
                                    tune every controller kind on one configuration
  cdnc config [--kind KIND] [--trajectory PATH]
                                    print the default configuration (of a kind; PATH
                                    waypoints: a waypoint path's fields, on an example path)
  cdnc study [--shard I/N] [--threads N] FILE|-
                                    run a robustness study: one JSON line per trial
  cdnc study-summary                read trial lines on stdin, print the summary
  cdnc optimizers [--seeds LIST] [--optimizers LIST] [--threads N] [--shard I/N] FILE|-
                                    tune FILE once per optimiser and seed at equal budgets,
                                    print per optimiser the final MSE quartiles, best so far
                                    against evaluations and evaluations per second
  cdnc optimizers-summary           read optimizer run lines on stdin, print the summary
  cdnc path [--speed V] [--closed] [--interpolation cubic|linear] FILE.csv|-
                                    read a CSV path (x,y or t,x,y lines), print its trajectory
  cdnc path --preview FILE|-        print a configuration's reference and its warnings, no run
  cdnc --help | --version

FILE holds a JSON configuration (partial: it merges over the defaults); - reads stdin.
controller.kind is cdnc (default), kanayama, ramsete or mpc; weights, pso.lower and pso.upper
have its length (17, 5, 4, 5). simulate needs "weights" or "torques" ([[tau_right, tau_left], ...]),
except that kanayama and ramsete default to their textbook gains and mpc to its weights
(q_x, q_y, q_theta, q_w, q_T). mpc is tuned offline only (tuning.mode online is refused).
compare takes no weights, pso.lower, pso.upper or controller.kind: each kind has its own
(online, mpc runs with its default weights; offline, it is tuned like the others).
Output on stdout: {"samples": {column: [...]}, "mse": ..., "metrics": {...}, ...};
compare prints {"controllers": [{"kind", "weights", "mse", "metrics", "outcome"}, ...],
"warnings": [...]}; every result has "warnings": [{"field", "message"}], [] when none applies.
study prints {"trial", "values", "outcome", "failed", "metrics"} per trial, in trial order;
--shard I/N runs the trials whose index is I mod N (0 <= I < N): the lines of all N shards,
sorted by trial, are byte for byte those of the whole study.
optimizers (--seeds 1-15, --optimizers pso,cmaes,xnes,sade by default) prints {"grid",
"optimizers": [{"optimizer", "runs", "mse": {"q1", "median", "q3"}, "rms_position",
"evaluations", "evaluations_per_second", "final_mse", "curve": {"q1", "median", "q3"}}]};
with --shard I/N it prints one JSON line per run instead (runs I, I+N, ... of the optimiser-major
order), which optimizers-summary turns into the same summary.
path prints {"kind": "waypoints", "points": [[x, y], ...], ...} to paste as "trajectory" (a bad
line names its number); path --preview prints {"samples": {"t", "x_ref", "y_ref", "theta_ref",
"v_ref", "omega_ref", "wheel_right_ref", "wheel_left_ref"}, "warnings": [{"field", "message"}]}.
Exit status 2 on bad input, 1 if the output cannot be written.
)";

//! Wrong command-line words: the message, then the usage text.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

//! A file that cannot be read: the message alone.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

//! stdout failed (full disk, closed pipe): the message alone, exit status 1.
struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string read_input(const std::string& path) {
  if (path == "-") return {std::istreambuf_iterator<char>(std::cin), std::istreambuf_iterator<char>()};
  // A directory opens as a stream on Linux and reads as nothing, which would be "malformed JSON".
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError("cannot read " + path + ": it is a directory");
  std::ifstream file(path, std::ios::binary);
  if (!file) throw InputError("cannot read " + path + ": " + std::strerror(errno));
  std::ostringstream text;
  text << file.rdbuf();
  if (file.bad()) throw InputError("cannot read " + path + ": " + std::strerror(errno));
  return text.str();
}

//! Throws OutputError once a write to stdout has failed (cout's state, or stdio's when cout is
//! synchronised with it), after pushing out what is buffered. `earlier` is the errno of a
//! failure seen before (0 if none), for the message.
void check_stdout(int earlier = 0) {
  errno = 0;
  std::cout.flush();
  std::fflush(stdout);
  if (std::cout.good() && !std::ferror(stdout)) return;
  const int error = earlier != 0 ? earlier : errno;
  throw OutputError(std::string("cannot write the output to stdout") +
                    (error != 0 ? std::string(": ") + std::strerror(error) : std::string()));
}

//! Writes `text` and a newline to stdout and pushes it out; OutputError with the errno text of
//! the failed write (the same message whichever command wrote it: tune, simulate, study …).
void print_line(const std::string& text) {
  errno = 0;
  std::cout << text << '\n';
  std::cout.flush();
  std::fflush(stdout);
  check_stdout(errno);
}

int parse_threads(const std::string& text) {
  std::size_t used = 0;
  int threads = -1;
  try {
    threads = std::stoi(text, &used);
  } catch (const std::exception&) {
  }
  if (used != text.size() || threads < 1 || threads > 256) {
    throw UsageError("--threads must be an integer between 1 and 256, got " + text);
  }
  return threads;
}

//! A SIMD path this CPU runs (auto, scalar, sse2, avx2, avx512).
cdnc::SimdPath parse_simd(const std::string& text) {
  const auto path = cdnc::parse_simd_path(text);
  if (!path) throw UsageError("--simd must be auto, scalar, sse2, avx2 or avx512, got " + text);
  if (!cdnc::simd_supported(*path)) throw UsageError("--simd " + text + ": this CPU does not support it");
  return *path;
}

//! "I/N" with 0 ≤ I < N ≤ kMaxStudyTrials.
std::pair<int, int> parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  int shard = -1, shards = -1;
  try {
    std::size_t used_i = 0, used_n = 0;
    if (slash != std::string::npos) {
      shard = std::stoi(text.substr(0, slash), &used_i);
      shards = std::stoi(text.substr(slash + 1), &used_n);
      if (used_i != slash || used_n != text.size() - slash - 1) shard = -1;
    }
  } catch (const std::exception&) {
    shard = -1;
  }
  if (shard < 0 || shards < 1 || shards > cdnc::kMaxStudyTrials || shard >= shards) {
    throw UsageError("--shard must be I/N with 0 <= I < N <= " + std::to_string(cdnc::kMaxStudyTrials) +
                     ", got " + text);
  }
  return {shard, shards};
}

//! The value of `--name V` or `--name=V` at argv[i] (then i is past it), or nothing if argv[i]
//! is another word. `--name` as the last word is a UsageError naming the missing value.
std::optional<std::string> flag_value(int argc, char** argv, int& i, const std::string& name,
                                      const char* what) {
  const std::string arg = argv[i];
  if (arg == name) {
    if (i + 1 >= argc) throw UsageError(name + " needs a value (" + what + ")");
    return std::string(argv[++i]);
  }
  if (arg.rfind(name + "=", 0) == 0) return arg.substr(name.size() + 1);
  return std::nullopt;
}

constexpr const char* kThreadsValue = "an integer between 1 and 256";
constexpr const char* kSimdValue = "auto, scalar, sse2, avx2 or avx512";

//! A progress bar on stderr, drawn only when stderr is a terminal.
class ProgressBar {
 public:
  explicit ProgressBar(int total) : total_(total), enabled_(isatty(STDERR_FILENO) == 1 && total > 0) {}
  void advance() {
    ++done_;
    if (!enabled_) return;
    const int width = 40;
    const int filled = static_cast<int>(static_cast<long long>(done_) * width / total_);
    if (filled == drawn_ && done_ != total_) return;
    drawn_ = filled;
    std::cerr << "\r[" << std::string(filled, '#') << std::string(width - filled, ' ') << "] " << done_ << "/"
              << total_ << (done_ == total_ ? "\n" : "") << std::flush;
  }

 private:
  int total_, done_ = 0, drawn_ = -1;
  bool enabled_;
};

int run_study_command(int argc, char** argv) {
  using namespace cdnc;
  StudyOptions options;
  std::string path;
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    if (auto threads = flag_value(argc, argv, i, "--threads", kThreadsValue)) {
      options.threads = parse_threads(*threads);
    } else if (auto shard = flag_value(argc, argv, i, "--shard", "I/N")) {
      std::tie(options.shard, options.shards) = parse_shard(*shard);
    } else if (path.empty() && (arg == "-" || arg[0] != '-')) {
      path = arg;
    } else {
      throw UsageError("unexpected argument " + arg);
    }
  }
  if (path.empty()) throw UsageError("study needs FILE or -");
  const Study study = io::study_from_json(io::parse_document(read_input(path)));
  const int count = options.shard < study.trials
                        ? (study.trials - options.shard + options.shards - 1) / options.shards
                        : 0;
  ProgressBar progress(count);
  std::ios::sync_with_stdio(false);
  // A failed write stops the study between trials: the rest would be lost all the same.
  std::atomic<bool> write_failed{false};
  int write_errno = 0;
  options.cancel = &write_failed;
  run_study(study, options, [&](const TrialResult& trial) {
    if (write_failed) return;
    errno = 0;
    std::cout << io::trial_line(study, trial) << '\n';
    if (!std::cout.good()) {
      write_errno = errno;
      write_failed = true;
    }
    progress.advance();
  });
  check_stdout(write_errno);
  return 0;
}

int run_summary_command() {
  using namespace cdnc;
  const std::string text{std::istreambuf_iterator<char>(std::cin), std::istreambuf_iterator<char>()};
  std::vector<std::string> fields;
  const std::vector<TrialRecord> records = io::trial_records_from_lines(text, fields);
  std::cout << io::summary_to_json(summarize(fields, records)).dump() << "\n";
  return 0;
}

//! `cdnc optimizers`: every (optimiser, seed) run of FILE's configuration, timed here (the
//! core keeps no clock), then the summary, or with --shard the run lines of one shard.
int run_optimizers_command(int argc, char** argv) {
  using namespace cdnc;
  TuningOptions options;
  std::string path;
  std::vector<std::uint64_t> seeds = io::seeds_from_list("1-15", "--seeds");
  std::vector<OptimizerKind> optimizers = io::optimizers_from_list("pso,cmaes,xnes,sade", "--optimizers");
  std::optional<std::pair<int, int>> shard;
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    if (auto threads = flag_value(argc, argv, i, "--threads", kThreadsValue)) {
      options.threads = parse_threads(*threads);
    } else if (auto list = flag_value(argc, argv, i, "--seeds", "seeds like 1-15 or 1,4,9-12")) {
      seeds = io::seeds_from_list(*list, "--seeds");
    } else if (auto names = flag_value(argc, argv, i, "--optimizers", "a list like pso,cmaes,xnes,sade")) {
      optimizers = io::optimizers_from_list(*names, "--optimizers");
    } else if (auto part = flag_value(argc, argv, i, "--shard", "I/N")) {
      shard = parse_shard(*part);
    } else if (path.empty() && (arg == "-" || arg[0] != '-')) {
      path = arg;
    } else {
      throw UsageError("unexpected argument " + arg);
    }
  }
  if (path.empty()) throw UsageError("optimizers needs FILE or -");
  const Config base = io::config_from_json(io::parse_document(read_input(path)));
  // Every run's configuration is refused before the first one starts.
  for (OptimizerKind optimizer : optimizers) validate_for_tuning(optimizer_config(base, optimizer, seeds.front()));
  const int total = static_cast<int>(optimizers.size() * seeds.size());
  const int first = shard ? shard->first : 0, step = shard ? shard->second : 1;
  ProgressBar progress(first < total ? (total - first + step - 1) / step : 0);
  std::vector<OptimizerRun> runs;
  for (int index = first; index < total; index += step) {
    const OptimizerKind optimizer = optimizers[static_cast<std::size_t>(index) / seeds.size()];
    const std::uint64_t seed = seeds[static_cast<std::size_t>(index) % seeds.size()];
    const auto start = std::chrono::steady_clock::now();
    const TuningResult result = tune(optimizer_config(base, optimizer, seed), {}, options);
    OptimizerRun run = optimizer_run(result, seed);
    run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (shard) {
      std::cout << io::optimizer_run_to_json(run).dump() << '\n';
      check_stdout();
    } else {
      runs.push_back(std::move(run));
    }
    progress.advance();
  }
  if (!shard) std::cout << io::optimizer_summary_to_json(summarise_optimizer_runs(runs)).dump() << "\n";
  return 0;
}

int run_optimizers_summary_command() {
  using namespace cdnc;
  const std::string text{std::istreambuf_iterator<char>(std::cin), std::istreambuf_iterator<char>()};
  std::cout << io::optimizer_summary_to_json(summarise_optimizer_runs(io::optimizer_runs_from_lines(text))).dump()
            << "\n";
  return 0;
}

//! A number of --speed: the whole word, finite (the range is validate's).
double parse_speed(const std::string& text) {
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size()) throw UsageError("--speed must be a number in m/s, got " + text);
  return value;
}

int run_path_command(int argc, char** argv) {
  using namespace cdnc;
  Config config;
  config.trajectory.kind = TrajectoryKind::waypoints;
  WaypointPath& path = config.trajectory.waypoints;
  bool preview = false;
  std::string file;
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    if (auto speed = flag_value(argc, argv, i, "--speed", "a speed in m/s")) {
      path.speed = parse_speed(*speed);
    } else if (auto interpolation = flag_value(argc, argv, i, "--interpolation", "cubic or linear")) {
      if (*interpolation != "cubic" && *interpolation != "linear") {
        throw UsageError("--interpolation must be cubic or linear, got " + *interpolation);
      }
      path.interpolation = *interpolation == "linear" ? Interpolation::linear : Interpolation::cubic;
    } else if (arg == "--closed") {
      path.closed = true;
    } else if (arg == "--preview") {
      preview = true;
    } else if (file.empty() && (arg == "-" || arg[0] != '-')) {
      file = arg;
    } else {
      throw UsageError("unexpected argument " + arg);
    }
  }
  if (file.empty()) throw UsageError(std::string("path needs ") + (preview ? "FILE or -" : "FILE.csv or -"));
  const std::string text = read_input(file);
  if (preview) {
    print_line(io::path_preview_to_json(io::config_from_json(io::parse_document(text))).dump());
    return 0;
  }
  try {
    path = waypoint_path_from_csv(text, path.closed, path.interpolation, path.speed);
  } catch (const CsvError& e) {
    throw InputError((file == "-" ? std::string("stdin") : file) + ": " + e.what());
  }
  // A speed that is not a positive number gives no duration (1 / speed): validate names the
  // speed, not the infinite duration that would follow from it.
  if (std::isfinite(path.speed) && path.speed > 0) config.trajectory.duration = waypoint_duration(path);
  validate(config);  // the points, times and speed, as a configuration would be refused
  io::json trajectory = io::trajectory_to_json(config.trajectory);
  trajectory.erase("duration");  // the default, the last knot, follows any later edit
  if (trajectory["times"].is_null()) trajectory.erase("times");
  print_line(trajectory.dump());
  return 0;
}

int run(int argc, char** argv) {
  using namespace cdnc;
  if (argc < 2) throw UsageError("missing command");
  const std::string command = argv[1];
  if (command == "--help" || command == "-h" || command == "help") {
    std::cout << kUsage;
    return 0;
  }
  if (command == "--version") {
    std::cout << "cdnc " << CDNC_VERSION << "\n";
    return 0;
  }
  if (command == "config") {
    ControllerKind kind = ControllerKind::cdnc;
    std::optional<TrajectoryKind> trajectory;
    for (int i = 2; i < argc; ++i) {
      if (auto name = flag_value(argc, argv, i, "--kind", "cdnc, kanayama, ramsete or mpc")) {
        kind = io::kind_from_string(*name, "--kind");
      } else if (auto path = flag_value(argc, argv, i, "--trajectory", "paper, circle, figure_eight or waypoints")) {
        trajectory = io::trajectory_kind_from_string(*path, "--trajectory");
      } else {
        throw UsageError(std::string("unexpected argument ") + argv[i]);
      }
    }
    Config config = default_config(kind);
    if (trajectory) use_trajectory_kind(config, *trajectory);
    print_line(io::config_to_json(config).dump(2));
    return 0;
  }
  if (command == "simulate" && argc == 3) {
    const auto request = io::simulate_request_from_json(io::parse_document(read_input(argv[2])));
    print_line(io::result_to_json(request, simulate(request)).dump());
    return 0;
  }
  if (command == "study") return run_study_command(argc, argv);
  if (command == "path") return run_path_command(argc, argv);
  if (command == "study-summary" && argc == 2) return run_summary_command();
  if (command == "optimizers") return run_optimizers_command(argc, argv);
  if (command == "optimizers-summary" && argc == 2) return run_optimizers_summary_command();
  if (command == "tune" || command == "compare") {
    TuningOptions options;
    std::string path;
    for (int i = 2; i < argc; ++i) {
      const std::string arg = argv[i];
      if (auto threads = flag_value(argc, argv, i, "--threads", kThreadsValue)) {
        options.threads = parse_threads(*threads);
      } else if (auto simd = flag_value(argc, argv, i, "--simd", kSimdValue)) {
        options.simd = parse_simd(*simd);
      } else if (path.empty() && (arg == "-" || arg[0] != '-')) {
        path = arg;
      } else {
        throw UsageError("unexpected argument " + arg);
      }
    }
    if (path.empty()) throw UsageError(command + " needs FILE or -");
    const io::json doc = io::parse_document(read_input(path));
    if (command == "tune") {
      print_line(io::result_to_json(tune(io::config_from_json(doc), {}, options)).dump());
      return 0;
    }
    io::json controllers = io::json::array();
    std::vector<Warning> warnings;  // one reference for every kind: the same warnings
    for (const Config& config : io::compare_configs_from_json(doc)) {
      TuningResult result = run_comparison_entry(config, {}, options);
      warnings = result.warnings;
      controllers.push_back(io::compare_entry_to_json(result));
    }
    print_line(io::json{{"controllers", std::move(controllers)}, {"warnings", io::warnings_to_json(warnings)}}.dump());
    return 0;
  }
  throw UsageError("unknown command or arguments: " + command);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const int status = run(argc, argv);
    check_stdout();
    return status;
  } catch (const OutputError& e) {
    std::cerr << "cdnc: " << e.what() << "\n";
    return kWriteFailed;
  } catch (const cdnc::ConfigError& e) {
    for (const cdnc::FieldError& f : e.errors()) std::cerr << "cdnc: " << f.message << "\n";  // each names its field
  } catch (const UsageError& e) {
    std::cerr << "cdnc: " << e.what() << "\n\n" << kUsage;
  } catch (const std::exception& e) {
    std::cerr << "cdnc: " << e.what() << "\n";
  }
  return kBadInput;
}

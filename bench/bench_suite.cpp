// The throughput suite: runs every benchmark of bench/ on generated inputs of each size (10k, 100k
// and 1M faces by default), one process per benchmark, size and thread count so that each
// peak-memory figure belongs to that run alone and no run starts on another's warm memory, and prints
//   - every stage's best wall time on 1 and 2 threads, the speed-up, faces per second on 2 threads
//     and the growth of its time from the previous size;
//   - the baselines each benchmark measured in the same run, as ratios peer / genusmap (above 1:
//     genusmap is faster);
//   - the peak resident memory of every process;
// and writes all of it, with every benchmark's own figures, as one JSON file. Benchmarks print
// figures and never fail: a benchmark that fails, or exceeds the time or memory cap, is reported
// and the suite goes on. Run through scripts/bench.sh (which builds the benchmarks first):
//   bench_suite [--sizes 10k,100k,1M] [--json FILE] [--bench-dir DIR] [--logs DIR]
//               [--timeout SECONDS] [--memory-limit GIB]
// Each benchmark is run as NAME [its own arguments] --threads T --faces N --repeats R --json TMP (the
// contract of bench_report.h), once with T = 2 and once with T = 1, each a fresh process; its printed
// figures go to LOGS/NAME-SIZE-Tt.log. Benchmarks that time both thread counts themselves
// (openvdb_peer_bench at 2 threads only, refine_bench) run once per size, without --threads.
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench_report.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// The benchmarks in the order they run for each size, with the arguments that pick the suite's
/// inputs: the generated genus-3 -> genus-1 pair of that size, or its genus-3 source alone.
struct BenchSpec {
  const char* name;
  std::vector<std::string> arguments;
  const char* input;  ///< what it runs on, for the table
  /// Run once per thread count (--threads 2, then --threads 1), each in a fresh process, so that
  /// neither inherits the other's warm memory; otherwise once, timing what it chooses.
  bool per_thread_count = true;
};

const std::vector<BenchSpec>& bench_specs() {
  static const std::vector<BenchSpec> specs = {
      {"mesh_core_bench", {}, "torus, through an OBJ file"},
      {"topology_bench", {"--genus", "3"}, "genus-3 surface"},
      {"genus_reduction_bench", {}, "torus, one meridian"},
      {"morse_function_bench", {"--genus", "3"}, "genus-3 surface"},
      {"map_bench", {}, "genus-3 -> genus-1 pair"},
      {"morph_bench", {}, "genus-3 -> genus-1 pair"},
      {"openvdb_peer_bench", {"--generated", "--threads", "2"}, "genus-3 -> genus-1 pair", false},
      // Times 1 and 2 threads itself (OpenSubdiv refinement; a morph of a pair a tenth the size).
      {"refine_bench", {}, "genus-3 surface", false},
  };
  return specs;
}

struct Options {
  std::vector<unsigned> sizes{10'000, 100'000, 1'000'000};
  fs::path json_path, bench_dir, logs;
  double timeout_seconds = 300;
  double memory_limit_gib = 8;
};

struct Run {
  std::string bench;
  unsigned size = 0;
  int threads = 0;  ///< the --threads it was given; 0: none
  std::vector<std::string> argv;
  std::string status = "ok";  ///< "ok", or why there are no figures
  double wall_seconds = 0, peak_rss_mib = 0;
  /// CPU time the rest of the machine used while it ran, as a share of all cores' wall time: above a
  /// few percent, other work disturbed its timings.
  double others_cpu_share = 0;
  fs::path log;
  json figures;  ///< what the benchmark wrote (null when nothing)
};

std::string size_label(double faces) {
  char text[32];
  if (faces >= 1e6)
    std::snprintf(text, sizeof text, "%.3gM", faces / 1e6);
  else if (faces >= 1e3)
    std::snprintf(text, sizeof text, "%.3gk", faces / 1e3);
  else
    std::snprintf(text, sizeof text, "%.0f", faces);
  return text;
}

std::string seconds_text(double s) {
  char text[32];
  std::snprintf(text, sizeof text, s < 0.1 ? "%.4f s" : s < 100 ? "%.3f s" : "%.1f s", s);
  return text;
}

std::string rate_text(double per_second) {
  char text[32];
  if (per_second >= 1e6)
    std::snprintf(text, sizeof text, "%.2f M/s", per_second / 1e6);
  else
    std::snprintf(text, sizeof text, "%.0f k/s", per_second / 1e3);
  return text;
}

std::string ratio_text(double r) {
  char text[32];
  std::snprintf(text, sizeof text, r < 10 ? "%.2fx" : "%.1fx", r);
  return text;
}

std::vector<double> load_average() {
  std::ifstream in("/proc/loadavg");
  std::vector<double> load(3, 0.0);
  in >> load[0] >> load[1] >> load[2];
  return load;
}

/// Seconds of CPU time all processes have used since boot (/proc/stat: every state but idle and
/// I/O wait).
double busy_cpu_seconds() {
  std::ifstream in("/proc/stat");
  std::string cpu;
  double user = 0, nice = 0, system = 0, idle = 0, iowait = 0, irq = 0, softirq = 0, steal = 0;
  in >> cpu >> user >> nice >> system >> idle >> iowait >> irq >> softirq >> steal;
  return (user + nice + system + irq + softirq + steal) / double(sysconf(_SC_CLK_TCK));
}

double resident_mib(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::atof(line.c_str() + 6) / 1024.0;
  return 0;
}

/// Runs one benchmark with its output going to run.log, stopping it past the time or memory cap.
void execute(Run& run, const Options& options, const fs::path& json_file) {
  std::fflush(stdout);
  const double busy_before = busy_cpu_seconds();
  const auto start = std::chrono::steady_clock::now();
  const pid_t child = fork();
  if (child < 0) {
    run.status = "could not start (fork failed)";
    return;
  }
  if (child == 0) {
    const int out = ::open(run.log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (out >= 0) {
      dup2(out, 1);
      dup2(out, 2);
    }
    std::vector<char*> argv;
    for (std::string& a : run.argv) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    std::perror("execv");
    _exit(127);
  }
  int status = 0;
  rusage usage{};
  std::string stopped;
  for (;;) {
    const pid_t done = wait4(child, &status, WNOHANG, &usage);
    if (done == child) break;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double resident = resident_mib(child);
    if (stopped.empty() && elapsed > options.timeout_seconds) {
      stopped = "stopped after " + std::to_string(int(options.timeout_seconds)) + " s (the --timeout cap)";
      kill(child, SIGKILL);
    } else if (stopped.empty() && resident > options.memory_limit_gib * 1024) {
      char text[128];
      std::snprintf(text, sizeof text, "stopped at %.1f GiB resident after %.0f s (the --memory-limit cap)",
                    resident / 1024, elapsed);
      stopped = text;
      kill(child, SIGKILL);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  run.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  run.peak_rss_mib = usage.ru_maxrss / 1024.0;
  const double own = double(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                     1e-6 * double(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
  const double cores = std::max(1u, std::thread::hardware_concurrency());
  run.others_cpu_share =
      std::max(0.0, busy_cpu_seconds() - busy_before - own) / (cores * std::max(run.wall_seconds, 1e-3));
  if (!stopped.empty()) {
    run.status = stopped;
  } else if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    run.status = WIFEXITED(status) ? "failed with exit code " + std::to_string(WEXITSTATUS(status))
                                   : "killed by signal " + std::to_string(WTERMSIG(status));
  }
  std::ifstream in(json_file);
  if (in) {
    try {
      run.figures = json::parse(in);
    } catch (const std::exception& e) {
      if (run.status == "ok") run.status = std::string("wrote unreadable JSON: ") + e.what();
    }
  } else if (run.status == "ok") {
    run.status = "wrote no JSON";
  }
  std::error_code ignored;
  fs::remove(json_file, ignored);
}

// ---- Tables ---------------------------------------------------------------------------------

struct StageRow {
  std::string bench, stage;
  unsigned size = 0;
  double faces = 0;
  std::optional<double> one, two;
};

struct BaselineRow {
  std::string bench, name, genusmap, peer, check;
  unsigned size = 0;
  std::optional<double> genusmap_seconds, peer_seconds;
  std::string missing;  ///< why there is no ratio
};

std::optional<double> number(const json& j, const char* key) {
  if (j.is_object() && j.contains(key) && j[key].is_number()) return j[key].get<double>();
  return std::nullopt;
}

std::string text(const json& j, const char* key) {
  return j.is_object() && j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : std::string();
}

std::vector<StageRow> stage_rows(const std::vector<Run>& runs) {
  std::vector<StageRow> rows;
  for (const Run& run : runs) {
    if (!run.figures.is_object() || !run.figures.contains("stages")) continue;
    for (const json& s : run.figures["stages"]) {
      StageRow row{run.bench, text(s, "name"), run.size, number(s, "faces").value_or(run.size), {}, {}};
      if (s.contains("seconds")) {
        row.one = number(s["seconds"], "1");
        row.two = number(s["seconds"], "2");
      }
      // The processes of the other thread count reported the same stage.
      const auto same = std::find_if(rows.begin(), rows.end(), [&](const StageRow& r) {
        return r.bench == row.bench && r.stage == row.stage && r.size == row.size;
      });
      if (same == rows.end()) {
        rows.push_back(std::move(row));
      } else {
        if (!same->one) same->one = row.one;
        if (!same->two) same->two = row.two;
      }
    }
  }
  // Stage-major within each benchmark (the order it reported its stages), sizes ascending.
  std::vector<std::string> order;
  for (const StageRow& r : rows)
    if (std::find(order.begin(), order.end(), r.bench + '\n' + r.stage) == order.end())
      order.push_back(r.bench + '\n' + r.stage);
  std::stable_sort(rows.begin(), rows.end(), [&](const StageRow& a, const StageRow& b) {
    const auto ka = std::find(order.begin(), order.end(), a.bench + '\n' + a.stage) - order.begin();
    const auto kb = std::find(order.begin(), order.end(), b.bench + '\n' + b.stage) - order.begin();
    return ka != kb ? ka < kb : a.size < b.size;
  });
  return rows;
}

/// A baseline whose peer ran in its own process names the genusmap figure it is set against.
std::optional<double> resolve_versus(const json& versus, unsigned size, const std::vector<StageRow>& stages) {
  const std::string bench = text(versus, "bench"), stage = text(versus, "stage");
  const int threads = int(number(versus, "threads").value_or(2));
  for (const StageRow& r : stages)
    if (r.bench == bench && r.stage == stage && r.size == size) return threads == 1 ? r.one : r.two;
  return std::nullopt;
}

std::vector<BaselineRow> baseline_rows(const std::vector<Run>& runs, const std::vector<StageRow>& stages) {
  std::vector<BaselineRow> rows;
  for (const Run& run : runs) {
    if (!run.figures.is_object() || !run.figures.contains("baselines")) continue;
    for (const json& b : run.figures["baselines"]) {
      BaselineRow row{
          run.bench,         text(b, "name"), text(b, "genusmap"),           text(b, "peer"),
          text(b, "check"),  run.size,        number(b, "genusmap_seconds"), number(b, "peer_seconds"),
          text(b, "missing")};
      if (!row.genusmap_seconds && b.contains("versus")) {
        row.genusmap_seconds = resolve_versus(b["versus"], run.size, stages);
        if (!row.genusmap_seconds && row.missing.empty())
          row.missing = "no genusmap figure (" + text(b["versus"], "bench") + " did not report it)";
      }
      rows.push_back(std::move(row));
    }
  }
  // By baseline in the order the benchmarks reported them, sizes ascending.
  std::vector<std::string> order;
  for (const BaselineRow& r : rows)
    if (std::find(order.begin(), order.end(), r.name) == order.end()) order.push_back(r.name);
  std::stable_sort(rows.begin(), rows.end(), [&](const BaselineRow& a, const BaselineRow& b) {
    const auto ka = std::find(order.begin(), order.end(), a.name) - order.begin();
    const auto kb = std::find(order.begin(), order.end(), b.name) - order.begin();
    return ka != kb ? ka < kb : a.size < b.size;
  });
  return rows;
}

void print_stages(const std::vector<StageRow>& rows) {
  std::printf(
      "\nStages: best wall time on 1 and 2 threads; faces/s on 2 threads; growth = time / time at the "
      "previous size\n");
  std::printf("%-44s %7s %11s %11s %8s %11s %7s\n", "bench / stage", "faces", "1 thread", "2 threads",
              "speed-up", "faces/s", "growth");
  std::string bench, stage;
  double previous = -1;  // the stage's time at the previous size; -1: none
  for (const StageRow& r : rows) {
    if (r.bench != bench) {
      std::printf("%s\n", r.bench.c_str());
      bench = r.bench;
      stage.clear();
    }
    const bool first = r.stage != stage;
    if (first) previous = -1;
    stage = r.stage;
    const std::optional<double> best = r.two ? r.two : r.one;
    const bool long_name = first && r.stage.size() > 42;  // on a line of its own
    if (long_name) std::printf("  %s\n", r.stage.c_str());
    std::printf("  %-42s %7s %11s %11s %8s %11s %7s\n", first && !long_name ? r.stage.c_str() : "",
                size_label(r.faces).c_str(), r.one ? seconds_text(*r.one).c_str() : "-",
                r.two ? seconds_text(*r.two).c_str() : "-",
                r.one && r.two && *r.two > 0 ? ratio_text(*r.one / *r.two).c_str() : "-",
                best && *best >= 1e-4 ? rate_text(r.faces / *best).c_str() : "-",
                previous > 0 && best ? ratio_text(*best / previous).c_str() : "-");
    previous = best.value_or(-1);
  }
}

void print_baselines(const std::vector<BaselineRow>& rows) {
  std::printf(
      "\nBaselines measured in the same run: ratio = peer seconds / genusmap seconds (above 1: genusmap "
      "is faster)\n");
  std::printf("%-7s %-36s %11s %11s %8s  %s\n", "faces", "baseline", "genusmap", "peer", "ratio", "check");
  std::vector<const BaselineRow*> legend;
  for (const BaselineRow& r : rows) {
    const bool ratio = r.genusmap_seconds && r.peer_seconds && *r.genusmap_seconds > 0;
    std::printf("%-7s %-36s %11s %11s %8s  %s\n", size_label(r.size).c_str(), r.name.c_str(),
                r.genusmap_seconds ? seconds_text(*r.genusmap_seconds).c_str() : "-",
                r.peer_seconds ? seconds_text(*r.peer_seconds).c_str() : "-",
                ratio ? ratio_text(*r.peer_seconds / *r.genusmap_seconds).c_str() : "-",
                ratio || r.missing.empty() ? r.check.c_str() : r.missing.c_str());
    if (std::none_of(legend.begin(), legend.end(), [&](const BaselineRow* l) { return l->name == r.name; }))
      legend.push_back(&r);
  }
  for (const BaselineRow* l : legend)
    std::printf("  %s (%s): genusmap = %s; peer = %s\n", l->name.c_str(), l->bench.c_str(),
                l->genusmap.c_str(), l->peer.c_str());
}

void print_processes(const std::vector<Run>& runs, const std::vector<unsigned>& sizes) {
  std::printf("\nPeak resident memory per process, MiB (2 threads / 1 thread: one process each)\n%-24s",
              "bench");
  for (unsigned s : sizes) std::printf(" %13s", size_label(s).c_str());
  std::printf("\n");
  std::vector<std::string> names;
  for (const Run& r : runs)
    if (std::find(names.begin(), names.end(), r.bench) == names.end()) names.push_back(r.bench);
  std::vector<std::string> problems;
  for (const std::string& name : names) {
    std::printf("%-24s", name.c_str());
    for (unsigned s : sizes) {
      std::string cell;
      for (const int threads : {2, 1, 0})
        for (const Run& r : runs)
          if (r.bench == name && r.size == s && r.threads == threads) {
            char text[32];
            std::snprintf(text, sizeof text, "%s%.0f", cell.empty() ? "" : " / ", r.peak_rss_mib);
            cell += text;
          }
      std::printf(" %13s", cell.empty() ? "-" : cell.c_str());
    }
    std::printf("\n");
    for (const Run& r : runs)
      if (r.bench == name && r.status != "ok")
        problems.push_back(r.bench + (r.size ? " at " + size_label(r.size) : "") +
                           (r.threads ? ", " + std::to_string(r.threads) + " thread(s)" : "") + ": " +
                           r.status + " (log " + r.log.string() + ")");
  }
  for (const std::string& p : problems) std::printf("  %s\n", p.c_str());
}

/// refine_bench writes the bench_report.h contract (its stages are in the stage table) and a headline
/// number "refined_faces_per_second"; without stages, that number (and input_faces, refined_faces,
/// levels, seconds, threads when present) is all the suite shows.
void print_refine(const std::vector<Run>& runs) {
  bool header = false;
  for (const Run& run : runs) {
    if (run.bench != "refine_bench" || run.status != "ok") continue;
    const auto rate = number(run.figures, "refined_faces_per_second");
    if (!rate) continue;
    if (!header) std::printf("\nrefine_bench headline: refined faces per second\n");
    header = true;
    std::printf("  %-7s %s", size_label(run.size).c_str(), rate_text(*rate).c_str());
    for (const char* key : {"input_faces", "refined_faces", "levels", "seconds", "threads"})
      if (const auto v = number(run.figures, key)) std::printf(", %s %g", key, *v);
    std::printf("\n");
  }
}

json stages_json(const std::vector<StageRow>& rows) {
  json out = json::array();
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const StageRow& r = rows[i];
    json j{{"bench", r.bench}, {"stage", r.stage}, {"size", r.size}, {"faces", r.faces}};
    j["seconds_1_thread"] = r.one ? json(*r.one) : json();
    j["seconds_2_threads"] = r.two ? json(*r.two) : json();
    j["speed_up"] = r.one && r.two && *r.two > 0 ? json(*r.one / *r.two) : json();
    const std::optional<double> best = r.two ? r.two : r.one;
    j["faces_per_second"] = best && *best > 0 ? json(r.faces / *best) : json();
    // Rows are stage-major with sizes ascending: the previous row is the previous size.
    const StageRow* previous =
        i > 0 && rows[i - 1].bench == r.bench && rows[i - 1].stage == r.stage ? &rows[i - 1] : nullptr;
    const std::optional<double> before =
        previous ? (previous->two ? previous->two : previous->one) : std::nullopt;
    j["growth_from_previous_size"] = best && before && *before > 0 ? json(*best / *before) : json();
    out.push_back(std::move(j));
  }
  return out;
}

json baselines_json(const std::vector<BaselineRow>& rows) {
  json out = json::array();
  for (const BaselineRow& r : rows) {
    json j{{"bench", r.bench},       {"name", r.name}, {"size", r.size},
           {"genusmap", r.genusmap}, {"peer", r.peer}, {"check", r.check}};
    j["genusmap_seconds"] = r.genusmap_seconds ? json(*r.genusmap_seconds) : json();
    j["peer_seconds"] = r.peer_seconds ? json(*r.peer_seconds) : json();
    const bool ratio = r.genusmap_seconds && r.peer_seconds && *r.genusmap_seconds > 0;
    j["ratio_peer_over_genusmap"] = ratio ? json(*r.peer_seconds / *r.genusmap_seconds) : json();
    if (!r.missing.empty()) j["missing"] = r.missing;
    out.push_back(std::move(j));
  }
  return out;
}

int usage(const std::string& error) {
  std::fprintf(
      stderr,
      "bench_suite: %s\n"
      "usage: bench_suite [--sizes 10k,100k,1M] [--json FILE] [--bench-dir DIR] [--logs DIR]\n"
      "                   [--timeout SECONDS (300, per benchmark and size)] [--memory-limit GIB (8)]\n",
      error.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  options.bench_dir = fs::read_symlink("/proc/self/exe").parent_path();
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (i + 1 >= argc) return usage("unknown argument or missing value: " + arg);
    const std::string value = argv[++i];
    if (arg == "--sizes") {
      options.sizes.clear();
      std::stringstream list(value);
      for (std::string item; std::getline(list, item, ',');) {
        const unsigned faces = genusmap::bench::parse_face_count(item);
        // The generated genus-3 surface needs 1000 faces at least.
        if (faces < 1000) return usage("--sizes takes face counts of 1k or more, such as 10k,100k,1M");
        options.sizes.push_back(faces);
      }
      if (options.sizes.empty()) return usage("--sizes is empty");
      std::sort(options.sizes.begin(), options.sizes.end());
    } else if (arg == "--json") {
      options.json_path = value;
    } else if (arg == "--bench-dir") {
      options.bench_dir = value;
    } else if (arg == "--logs") {
      options.logs = value;
    } else if (arg == "--timeout") {
      options.timeout_seconds = std::atof(value.c_str());
      if (!(options.timeout_seconds > 0)) return usage("--timeout takes seconds > 0");
    } else if (arg == "--memory-limit") {
      options.memory_limit_gib = std::atof(value.c_str());
      if (!(options.memory_limit_gib > 0)) return usage("--memory-limit takes GiB > 0");
    } else {
      return usage("unknown argument " + arg);
    }
  }
  if (options.json_path.empty()) options.json_path = options.bench_dir / "suite.json";
  if (options.logs.empty()) options.logs = options.bench_dir / "suite-logs";
  fs::create_directories(options.logs);

  const std::vector<double> load_start = load_average();
  const auto suite_start = std::chrono::steady_clock::now();
  std::printf("genusmap throughput suite: %u hardware threads, load average %.2f %.2f %.2f at the start\n",
              std::thread::hardware_concurrency(), load_start[0], load_start[1], load_start[2]);
  std::printf("sizes:");
  for (unsigned s : options.sizes) std::printf(" %s", size_label(s).c_str());
  std::printf(" faces (best of 3 below 1M faces, 1 from 1M); logs in %s\n", options.logs.string().c_str());

  std::vector<Run> runs;
  std::vector<std::string> absent;
  for (const BenchSpec& spec : bench_specs())
    if (!fs::exists(options.bench_dir / spec.name)) absent.push_back(spec.name);
  for (unsigned size : options.sizes) {
    const int repeats = size >= 1'000'000 ? 1 : 3;
    for (const BenchSpec& spec : bench_specs()) {
      const fs::path exe = options.bench_dir / spec.name;
      if (!fs::exists(exe)) continue;
      for (const int threads : spec.per_thread_count ? std::vector<int>{2, 1} : std::vector<int>{0}) {
        Run run;
        run.bench = spec.name;
        run.size = size;
        run.threads = threads;
        const std::string stem = std::string(spec.name) + "-" + size_label(size) +
                                 (threads ? "-" + std::to_string(threads) + "t" : std::string());
        run.log = options.logs / (stem + ".log");
        const fs::path json_file = options.logs / (stem + ".json");
        run.argv = {exe.string()};
        run.argv.insert(run.argv.end(), spec.arguments.begin(), spec.arguments.end());
        if (threads) run.argv.insert(run.argv.end(), {"--threads", std::to_string(threads)});
        for (const std::string& a : {std::string("--faces"), std::to_string(size), std::string("--repeats"),
                                     std::to_string(repeats), std::string("--json"), json_file.string()})
          run.argv.push_back(a);
        std::printf("  %-22s %5s faces, %s (%s) ...", spec.name, size_label(size).c_str(),
                    threads == 0   ? "its threads"
                    : threads == 1 ? "1 thread "
                                   : "2 threads",
                    spec.input);
        execute(run, options, json_file);
        std::printf(" %.1f s, peak %.0f MiB, other work %.0f%% of the CPUs%s%s\n", run.wall_seconds,
                    run.peak_rss_mib, 100 * run.others_cpu_share, run.status == "ok" ? "" : ": ",
                    run.status == "ok" ? "" : run.status.c_str());
        runs.push_back(std::move(run));
      }
    }
  }
  const std::vector<StageRow> stages = stage_rows(runs);
  const std::vector<BaselineRow> baselines = baseline_rows(runs, stages);
  print_stages(stages);
  print_baselines(baselines);
  print_processes(runs, options.sizes);
  print_refine(runs);
  for (const std::string& name : absent) std::printf("not built, skipped: %s\n", name.c_str());

  // How much other work shared the machine, weighted by run time: the figures' noise floor.
  double other = 0, wall = 0;
  const Run* busiest = nullptr;
  for (const Run& r : runs) {
    other += r.others_cpu_share * r.wall_seconds;
    wall += r.wall_seconds;
    if (r.wall_seconds >= 1 && (!busiest || r.others_cpu_share > busiest->others_cpu_share)) busiest = &r;
  }
  if (wall > 0)
    std::printf("\nother work on the machine while the benchmarks ran: %.0f%% of the CPUs on average%s",
                100 * other / wall, busiest ? ", at most " : "\n");
  if (wall > 0 && busiest)
    std::printf("%.0f%% (%s at %s)\n", 100 * busiest->others_cpu_share, busiest->bench.c_str(),
                size_label(busiest->size).c_str());
  const std::vector<double> load_end = load_average();
  const double suite_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - suite_start).count();
  std::printf("suite %.0f s; load average %.2f %.2f %.2f at the end\n", suite_seconds, load_end[0],
              load_end[1], load_end[2]);

  json out;
  const std::time_t now = std::time(nullptr);
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  out["suite"] = "genusmap throughput";
  out["date"] = date;
  out["hardware_threads"] = std::thread::hardware_concurrency();
  out["load_average_start"] = load_start;
  out["load_average_end"] = load_end;
  out["seconds"] = suite_seconds;
  out["others_cpu_share"] = wall > 0 ? json(other / wall) : json();
  out["sizes"] = options.sizes;
  out["stages"] = stages_json(stages);
  out["baselines"] = baselines_json(baselines);
  json& peaks = out["peak_rss_mib"];  // bench -> size -> thread count ("0": the benchmark's own) -> MiB
  for (const Run& r : runs)
    peaks[r.bench][std::to_string(r.size)][std::to_string(r.threads)] = r.peak_rss_mib;
  out["runs"] = json::array();
  for (const Run& r : runs)
    out["runs"].push_back({{"bench", r.bench},
                           {"size", r.size},
                           {"threads", r.threads},
                           {"argv", r.argv},
                           {"status", r.status},
                           {"wall_seconds", r.wall_seconds},
                           {"others_cpu_share", r.others_cpu_share},
                           {"peak_rss_mib", r.peak_rss_mib},
                           {"log", r.log.string()},
                           {"figures", r.figures}});
  out["not_built"] = absent;
  std::ofstream file(options.json_path);
  file << out.dump(2) << '\n';
  if (file)
    std::printf("figures written to %s\n", options.json_path.string().c_str());
  else
    std::printf("could not write %s\n", options.json_path.string().c_str());
  return 0;
}

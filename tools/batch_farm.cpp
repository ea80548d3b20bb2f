#include "batch_farm.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <mutex>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <openssl/evp.h>
#include <signal.h>
#include <unistd.h>

#include "cli_common.h"
#include "files.h"
#include "mesh_io.h"

namespace gm = genusmap;

namespace genusmap::cli {

namespace {

/// Incremental SHA-256 of length-prefixed fields, so that no two field lists hash alike.
class Sha256 {
public:
  Sha256() : context_(EVP_MD_CTX_new()) {
    if (!context_ || EVP_DigestInit_ex(context_, EVP_sha256(), nullptr) != 1)
      throw std::runtime_error("SHA-256 is not available");
  }
  ~Sha256() { EVP_MD_CTX_free(context_); }
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;

  void field(std::string_view bytes) {
    unsigned char length[8];
    for (int k = 0; k < 8; ++k)
      length[k] = static_cast<unsigned char>(std::uint64_t(bytes.size()) >> (8 * k));
    update(length, sizeof length);
    update(bytes.data(), bytes.size());
  }

  std::string hex() {
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned int size = 0;
    if (EVP_DigestFinal_ex(context_, digest, &size) != 1) throw std::runtime_error("SHA-256 failed");
    static constexpr char kDigits[] = "0123456789abcdef";
    std::string text;
    for (unsigned int i = 0; i < size; ++i) {
      text += kDigits[digest[i] >> 4];
      text += kDigits[digest[i] & 15];
    }
    return text;
  }

private:
  void update(const void* data, std::size_t size) {
    if (EVP_DigestUpdate(context_, data, size) != 1) throw std::runtime_error("SHA-256 failed");
  }
  EVP_MD_CTX* context_;
};

std::uintmax_t size_or_zero(const std::string& path) {
  std::error_code error;
  const std::uintmax_t size = std::filesystem::file_size(path, error);
  return error ? 0 : size;
}

/// Makes `target` hold the bytes of `source`: nothing is written when it does already, else a
/// temporary beside it is renamed onto it.
void copy_into_place(const std::filesystem::path& source, const std::filesystem::path& target) {
  if (std::filesystem::exists(target) &&
      std::filesystem::file_size(target) == std::filesystem::file_size(source) &&
      io::file_bytes(target) == io::file_bytes(source))
    return;
  if (target.has_parent_path()) std::filesystem::create_directories(target.parent_path());
  io::write_atomically(target, [&](const std::filesystem::path& temporary) {
    std::filesystem::copy_file(source, temporary, std::filesystem::copy_options::overwrite_existing);
  });
}

/// `text` as one shell word.
std::string shell_quote(const std::string& text) {
  std::string quoted = "'";
  for (const char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

std::string host_name() {
  char name[256] = {};
  if (::gethostname(name, sizeof name - 1) != 0) return "host";
  return name;
}

// ---- Clean-up on termination ---------------------------------------------------------------

struct InProgress {
  std::vector<std::filesystem::path> targets, folders;
};

std::mutex& registry_mutex() {
  static std::mutex mutex;
  return mutex;
}

std::vector<std::optional<InProgress>>& registry() {
  static std::vector<std::optional<InProgress>> slots;
  return slots;
}

int signal_pipe[2] = {-1, -1};

extern "C" void forward_signal(int number) {
  const unsigned char byte = static_cast<unsigned char>(number);
  const ssize_t written = ::write(signal_pipe[1], &byte, 1);
  (void)written;
}

/// Removes the temporaries of a write to `target`: ".NAME.XXXXXX" beside it (io::write_atomically)
/// and NAME.partial.
void remove_temporaries_of(const std::filesystem::path& target) {
  std::error_code ignored;
  std::filesystem::remove(target.string() + ".partial", ignored);
  std::string prefix = ".";  // io::write_atomically's ".NAME.XXXXXX"
  prefix += target.filename().string();
  prefix += '.';
  const auto folder = target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
  for (std::filesystem::directory_iterator it(folder, ignored), end; !ignored && it != end;
       it.increment(ignored)) {
    const std::string name = it->path().filename().string();
    if (name.size() == prefix.size() + 6 && name.compare(0, prefix.size(), prefix) == 0)
      std::filesystem::remove(it->path(), ignored);
  }
}

/// Removes the temporaries of every registered job and the registered folders. Runs outside the
/// signal handler, on a thread of its own.
void remove_registered() {
  std::lock_guard lock(registry_mutex());
  std::error_code ignored;
  for (const auto& slot : registry()) {
    if (!slot) continue;
    for (const auto& target : slot->targets) remove_temporaries_of(target);
    for (const auto& folder : slot->folders) std::filesystem::remove_all(folder, ignored);
  }
}

}  // namespace

void write_text_atomically(const std::filesystem::path& path, const std::string& text) {
  io::write_atomically(path, [&](const std::filesystem::path& temporary) {
    std::ofstream out(temporary, std::ios::binary);
    out << text;
    if (!out.flush()) throw CommandError{kExitFailed, "cannot write " + path.string()};
  });
}

std::string sha256_hex(std::string_view bytes) {
  Sha256 hash;
  hash.field(bytes);
  return hash.hex();
}

namespace {

/// The files a mesh file reads besides itself: an OBJ's material libraries (`mtllib`) and the
/// texture maps they name, a .gltf's external buffers and images. Paths as the file resolves them.
std::vector<std::filesystem::path> referenced_files(const std::filesystem::path& mesh) {
  std::vector<std::filesystem::path> out;
  const std::string ext = io::lower_extension(mesh);
  const std::filesystem::path folder = mesh.parent_path();
  auto lines_of = [](const std::filesystem::path& path, auto&& each) {
    std::ifstream in(path);
    for (std::string line; std::getline(in, line);) {
      while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
      each(line);
    }
  };
  if (ext == ".obj") {
    std::vector<std::filesystem::path> libraries;
    lines_of(mesh, [&](const std::string& line) {
      if (line.rfind("mtllib ", 0) == 0) libraries.push_back(folder / line.substr(7));
    });
    for (const auto& library : libraries) {
      out.push_back(library);
      lines_of(library, [&](const std::string& line) {
        std::istringstream words(line);
        std::string key, last;
        words >> key;
        if (key.rfind("map_", 0) != 0 && key != "bump" && key != "disp" && key != "decal") return;
        for (std::string word; words >> word;) last = word;  // options first, the file name last
        if (!last.empty()) out.push_back(library.parent_path() / last);
      });
    }
  } else if (ext == ".gltf") {
    std::ifstream in(mesh);
    const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
    if (j.is_object())
      for (const char* array : {"buffers", "images"})
        if (j.contains(array) && j[array].is_array())
          for (const auto& item : j[array])
            if (item.is_object() && item.contains("uri") && item["uri"].is_string() &&
                item["uri"].get<std::string>().rfind("data:", 0) != 0)
              out.push_back(folder / item["uri"].get<std::string>());
  }
  return out;
}

}  // namespace

std::string job_key(const BatchEntry& entry) {
  Sha256 hash;
  hash.field("genusmap batch job");
  hash.field(GENUSMAP_VERSION);
  hash.field(io::file_bytes(entry.job.source));
  hash.field(io::file_bytes(entry.job.target));
  hash.field(entry.job.landmarks.empty() ? std::string() : io::file_bytes(entry.job.landmarks));
  hash.field(entry.options.dump());
  // What the inputs read besides themselves (materials, textures, external buffers), when they read
  // anything: a changed texture is a changed job. Inputs that read nothing keep their keys.
  for (const std::string* input : {&entry.job.source, &entry.job.target})
    for (const auto& file : referenced_files(*input)) {
      hash.field(file.filename().string());
      std::error_code error;
      hash.field(std::filesystem::is_regular_file(file, error) ? io::file_bytes(file)
                                                               : std::string("missing"));
    }
  return hash.hex();
}

std::vector<std::size_t> shard_jobs(const std::vector<BatchEntry>& entries, std::size_t shard,
                                    std::size_t shards) {
  std::vector<std::uintmax_t> size(entries.size(), 0);
  for (std::size_t i = 0; i < entries.size(); ++i)
    if (entries[i].error.empty())
      size[i] = size_or_zero(entries[i].job.source) + size_or_zero(entries[i].job.target);
  std::vector<std::size_t> order(entries.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return size[a] > size[b]; });
  // Longest processing time first: each job to the shard with the least input so far.
  std::vector<std::uintmax_t> load(shards, 0);
  std::vector<std::size_t> mine;
  for (const std::size_t i : order) {
    const std::size_t s = std::size_t(std::min_element(load.begin(), load.end()) - load.begin());
    load[s] += size[i] + 1;  // + 1: jobs of empty or missing files spread too
    if (s == shard) mine.push_back(i);
  }
  std::sort(mine.begin(), mine.end());
  return mine;
}

std::pair<std::size_t, std::size_t> parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  std::size_t shard = 0, shards = 0;
  try {
    std::size_t used = 0;
    if (slash == std::string::npos) throw std::invalid_argument("no slash");
    const std::string a = text.substr(0, slash), b = text.substr(slash + 1);
    shard = std::stoul(a, &used);
    if (used != a.size()) throw std::invalid_argument("junk");
    shards = std::stoul(b, &used);
    if (used != b.size()) throw std::invalid_argument("junk");
  } catch (const std::exception&) {
    throw CommandError{kExitUsage, "--shard must be I/N with 0 <= I < N (got '" + text + "')"};
  }
  if (shards == 0 || shard >= shards)
    throw CommandError{kExitUsage, "--shard must be I/N with 0 <= I < N (got '" + text + "')"};
  return {shard, shards};
}

JobCache::JobCache(std::filesystem::path folder) : folder_(std::move(folder)) {
  std::error_code error;
  std::filesystem::create_directories(folder_ / "tmp", error);
  if (error)
    throw CommandError{kExitFailed,
                       "cannot use the cache folder " + folder_.string() + ": " + error.message()};
  // What a process of this host killed outright (SIGKILL, a lost node that came back) left in
  // tmp/: KEY.HOST.PID.N of a PID that no longer runs.
  const std::string host = "." + host_name() + ".";
  for (std::filesystem::directory_iterator it(folder_ / "tmp", error), end; !error && it != end;
       it.increment(error)) {
    const std::string name = it->path().filename().string();
    const auto at = name.find(host);
    if (at == std::string::npos) continue;
    const long pid = std::strtol(name.c_str() + at + host.size(), nullptr, 10);
    std::error_code ignored;
    if (pid > 0 && ::kill(pid_t(pid), 0) != 0 && errno == ESRCH)
      std::filesystem::remove_all(it->path(), ignored);
  }
}

std::filesystem::path JobCache::entry_folder(const std::string& key) const {
  return folder_ / key.substr(0, 2) / key;
}

bool JobCache::fetch(const std::string& key, const BatchEntry& entry, nlohmann::json& line) const {
  const std::filesystem::path folder = entry_folder(key);
  if (!std::filesystem::is_directory(folder)) return false;
  const nlohmann::json stored = nlohmann::json::parse(io::file_bytes(folder / "line.json"), nullptr, false);
  if (!stored.is_object()) return false;
  copy_into_place(folder / "output", entry.job.out);
  if (!entry.job.preview.empty()) copy_into_place(folder / "preview", entry.job.preview);
  for (const auto& [name, value] : stored.items()) line[name] = value;
  return true;
}

void JobCache::publish(const std::string& key, const BatchEntry& entry, const nlohmann::json& line) const {
  const std::filesystem::path final_folder = entry_folder(key);
  if (std::filesystem::is_directory(final_folder)) return;
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path temporary =
      folder_ / "tmp" /
      (key + "." + host_name() + "." + std::to_string(::getpid()) + "." + std::to_string(counter++));
  OutputsInProgress guard({}, {temporary});
  std::error_code error;
  try {
    std::filesystem::create_directories(temporary);
    std::filesystem::copy_file(entry.job.out, temporary / "output");
    if (!entry.job.preview.empty()) std::filesystem::copy_file(entry.job.preview, temporary / "preview");
    std::ofstream(temporary / "line.json", std::ios::binary) << line.dump() << '\n';
    std::filesystem::create_directories(final_folder.parent_path());
    std::filesystem::rename(temporary, final_folder, error);  // fails when another task was first
  } catch (const std::filesystem::filesystem_error& e) {
    std::cerr << "genusmap batch: warning: cannot publish " << entry.job.out
              << " into the cache: " << e.code().message() << '\n';
  }
  std::filesystem::remove_all(temporary, error);
}

int merge_summaries(const std::vector<BatchEntry>& entries, const std::string& out,
                    const std::vector<std::string>& parts) {
  std::vector<nlohmann::json> lines(entries.size());
  for (const std::string& part : parts) {
    std::ifstream in(part, std::ios::binary);
    if (!in) {
      std::cerr << "genusmap batch: " << part << ": no such summary part (its jobs count as missing)\n";
      continue;
    }
    for (std::string text; std::getline(in, text);) {
      if (text.empty()) continue;
      nlohmann::json line = nlohmann::json::parse(text, nullptr, false);
      if (!line.is_object() || !line.contains("job") || !line["job"].is_number_unsigned() ||
          line["job"].get<std::size_t>() >= entries.size()) {
        std::cerr << "genusmap batch: " << part << ": a line that is not a job of the manifest, ignored\n";
        continue;
      }
      const std::size_t job = line["job"].get<std::size_t>();
      lines[job] = std::move(line);
    }
  }
  std::string summary;
  bool failed = false;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    nlohmann::json& line = lines[i];
    if (line.is_null())
      line = {{"job", i},
              {"src", entries[i].job.source},
              {"dst", entries[i].job.target},
              {"out", entries[i].job.out},
              {"status", "missing"},
              {"error", "no shard reported this job"}};
    failed |= line["status"] == "failed" || line["status"] == "missing";
    summary += line.dump();
    summary += '\n';
  }
  write_text_atomically(out, summary);
  return failed ? kExitFailed : kExitOk;
}

void write_slurm_plan(const SlurmPlan& plan) {
  const std::filesystem::path dir = plan.folder;
  std::error_code error;
  std::filesystem::create_directories(dir / "logs", error);
  if (!error) std::filesystem::create_directories(dir / "parts", error);
  if (error)
    throw CommandError{kExitFailed,
                       "cannot write the Slurm plan into " + plan.folder + ": " + error.message()};
  // A new plan starts with no summaries: parts of an earlier manifest would be merged as its jobs.
  for (std::filesystem::directory_iterator it(dir / "parts", error), end; !error && it != end;
       it.increment(error))
    std::filesystem::remove(it->path(), error);
  std::filesystem::remove(dir / "summary.jsonl", error);
  std::filesystem::remove(dir / "merge.exit", error);

  const std::string d = dir.string(), n = std::to_string(plan.tasks);
  std::string common;
  if (!plan.partition.empty()) common += "#SBATCH --partition=" + plan.partition + "\n";
  if (!plan.time.empty()) common += "#SBATCH --time=" + plan.time + "\n";
  for (const std::string& arg : plan.extra) common += "#SBATCH " + arg + "\n";
  const std::string tool = shell_quote(plan.genusmap), manifest = shell_quote(plan.manifest);

  std::ostringstream array;
  array << "#!/bin/bash\n"
        << "# genusmap batch as a Slurm job array: task I runs shard I of " << n << " of\n# " << plan.manifest
        << "\n# on its CPUs and writes its summary lines to parts/part-I.jsonl. Exit code: 0 when every job\n"
        << "# of the shard is done, 1 when one failed (the others still ran), 2 or 3 for a bad manifest,\n"
        << "# 143 when the task was cancelled or timed out (nothing partial is left; a rerun finishes it).\n"
        << "#SBATCH --job-name=genusmap-batch\n"
        << "#SBATCH --array=0-" << plan.tasks - 1 << "\n"
        << "#SBATCH --cpus-per-task=" << plan.cpus_per_task << "\n"
        << "#SBATCH --output=" << d << "/logs/task-%a.log\n"
        << "#SBATCH --open-mode=append\n"
        << "#SBATCH --requeue\n"
        << common << "exec " << tool << " --threads \"${SLURM_CPUS_PER_TASK:-" << plan.cpus_per_task
        << "}\" batch " << manifest << " --shard \"${SLURM_ARRAY_TASK_ID}/" << n << "\" --summary "
        << shell_quote(d + "/parts/part-") << "\"${SLURM_ARRAY_TASK_ID}\"" << shell_quote(".jsonl");
  if (!plan.cache.empty()) array << " --cache " << shell_quote(plan.cache);
  array << "\n";

  std::ostringstream merge;
  merge << "#!/bin/bash\n"
        << "# After every task of the array (afterany): the one summary, in manifest order, and the exit\n"
        << "# status of the whole run (0 every job done, 1 a job failed or is missing), also in merge.exit.\n"
        << "#SBATCH --job-name=genusmap-merge\n"
        << "#SBATCH --cpus-per-task=1\n"
        << "#SBATCH --output=" << d << "/logs/merge.log\n"
        << "#SBATCH --open-mode=append\n"
        << common << tool << " batch " << manifest << " --merge-summaries "
        << shell_quote(d + "/summary.jsonl");
  for (std::size_t i = 0; i < plan.tasks; ++i)
    merge << " " << shell_quote(d + "/parts/part-" + std::to_string(i) + ".jsonl");
  merge << "\nstatus=$?\necho \"$status\" > " << shell_quote(d + "/merge.exit") << "\nexit \"$status\"\n";

  std::ostringstream submit;
  submit << "#!/bin/bash\n"
         << "# Submits the array, then the merge job once every task has ended; prints both job ids.\n"
         << "set -euo pipefail\n"
         << "array=$(sbatch --parsable " << shell_quote(d + "/array.sbatch") << ")\n"
         << "array=${array%%;*}\n"
         << "merge=$(sbatch --parsable --dependency=afterany:\"$array\" " << shell_quote(d + "/merge.sbatch")
         << ")\n"
         << "echo \"array ${array} merge ${merge%%;*}\"\n";

  try {
    write_text_atomically(dir / "array.sbatch", array.str());
    write_text_atomically(dir / "merge.sbatch", merge.str());
    write_text_atomically(dir / "submit.sh", submit.str());
    for (const char* name : {"array.sbatch", "merge.sbatch", "submit.sh"})
      std::filesystem::permissions(dir / name,
                                   std::filesystem::perms::owner_exec | std::filesystem::perms::group_exec |
                                       std::filesystem::perms::others_exec,
                                   std::filesystem::perm_options::add);
  } catch (const std::filesystem::filesystem_error& e) {
    throw CommandError{kExitFailed,
                       "cannot write the Slurm plan into " + plan.folder + ": " + e.code().message()};
  }
}

std::pair<std::string, std::string> submit_slurm_plan(const SlurmPlan& plan) {
  const std::string command = "bash " + shell_quote(plan.folder + "/submit.sh") + " 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) throw CommandError{kExitFailed, "cannot run sbatch: " + std::string(std::strerror(errno))};
  std::string output;
  char buffer[512];
  while (const std::size_t n = std::fread(buffer, 1, sizeof buffer, pipe)) output.append(buffer, n);
  const int status = ::pclose(pipe);
  std::istringstream words(output);
  std::string array_word, array_id, merge_word, merge_id;
  if (status != 0 || !(words >> array_word >> array_id >> merge_word >> merge_id) || array_word != "array" ||
      merge_word != "merge") {
    while (!output.empty() && output.back() == '\n') output.pop_back();
    throw CommandError{kExitFailed, "sbatch failed: " + (output.empty() ? std::string("no output") : output)};
  }
  return {array_id, merge_id};
}

void remove_stale_temporaries(const std::vector<std::filesystem::path>& targets) {
  for (const auto& target : targets) remove_temporaries_of(target);
}

void remove_partial_outputs_on_termination() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (::pipe(signal_pipe) != 0) return;
    std::thread([] {
      unsigned char number = 0;
      while (::read(signal_pipe[0], &number, 1) != 1)
        if (errno != EINTR) return;
      remove_registered();
      ::_exit(128 + number);
    }).detach();
    struct sigaction action = {};
    action.sa_handler = forward_signal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESTART;
    ::sigaction(SIGTERM, &action, nullptr);
    ::sigaction(SIGINT, &action, nullptr);
  });
}

OutputsInProgress::OutputsInProgress(std::vector<std::filesystem::path> targets,
                                     std::vector<std::filesystem::path> folders) {
  std::lock_guard lock(registry_mutex());
  auto& slots = registry();
  slot_ = std::size_t(std::find(slots.begin(), slots.end(), std::nullopt) - slots.begin());
  if (slot_ == slots.size()) slots.emplace_back();
  slots[slot_] = InProgress{std::move(targets), std::move(folders)};
}

OutputsInProgress::~OutputsInProgress() {
  std::lock_guard lock(registry_mutex());
  registry()[slot_].reset();
}

}  // namespace genusmap::cli

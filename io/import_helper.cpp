// The import helper process and its protocol (see import_helper.h).
//
// Assimp's loaders (Debian's libassimp5 5.2.5) crash on some malformed files: a PLY with a broken
// header, for one, reads past its buffer. genusmap must refuse a bad file with one line, never die
// on it, so the import runs in a helper process, `genusmap-import` (import_helper_main.cpp), that
// sends the scene's arrays back through a pipe. A helper that dies is a file Assimp could not read.
// The helper is started with posix_spawn, a fresh program: forking this process instead would copy
// it with whatever locks its other threads hold (the allocator's, Assimp's logger's, TBB's), and the
// child could wait on them for ever.
#include "import_helper.h"

#include <dlfcn.h>
#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "errors.h"
#include "mesh_io.h"

namespace genusmap::io {

namespace {

class Packet {
public:
  template <class T>
  void put(const T& value) {
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof value);
  }
  template <class T>
  void put_array(const std::vector<T>& values) {
    put(std::uint64_t(values.size()));
    if (!values.empty())
      bytes_.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
  }
  void put_text(const std::string& text) {
    put(std::uint64_t(text.size()));
    bytes_ += text;
  }
  const std::string& bytes() const { return bytes_; }

private:
  std::string bytes_;
};

class PacketReader {
public:
  explicit PacketReader(std::string_view bytes) : bytes_(bytes) {}
  template <class T>
  bool get(T& value) {
    if (bytes_.size() - at_ < sizeof value) return false;
    std::memcpy(&value, bytes_.data() + at_, sizeof value);
    at_ += sizeof value;
    return true;
  }
  template <class T>
  bool get_array(std::vector<T>& values) {
    std::uint64_t n = 0;
    if (!get(n) || n > (bytes_.size() - at_) / sizeof(T)) return false;
    values.resize(n);
    if (n) std::memcpy(values.data(), bytes_.data() + at_, n * sizeof(T));  // data() may be null when empty
    at_ += n * sizeof(T);
    return true;
  }
  bool get_text(std::string& text) {
    std::uint64_t n = 0;
    if (!get(n) || n > bytes_.size() - at_) return false;
    text.assign(bytes_.substr(at_, n));
    at_ += n;
    return true;
  }
  bool at_end() const { return at_ == bytes_.size(); }

private:
  std::string_view bytes_;
  std::size_t at_ = 0;
};

/// The attributes after the geometry: one byte saying whether any follow, so a file without them
/// costs one byte.
void put_attributes(Packet& packet, const SceneArrays& scene) {
  const bool any = !scene.uv[0].empty() || !scene.uv[1].empty() || !scene.color.empty() ||
                   scene.has_material || scene.materials_dropped;
  packet.put(std::uint8_t{any});
  if (!any) return;
  packet.put_array(scene.uv[0]);
  packet.put_array(scene.uv[1]);
  packet.put_array(scene.color);
  packet.put(std::uint8_t{scene.has_material});
  packet.put(scene.materials_dropped);
  if (!scene.has_material) return;
  const SurfaceMaterial& m = scene.material;
  packet.put_text(m.name);
  for (const double channel : m.base_color) packet.put(channel);
  packet.put_text(m.texture_path);
  packet.put_array(m.texture_bytes);
  packet.put_text(m.texture_mime);
  packet.put(std::int32_t(m.texture_uv_set));
}

/// The reading side of put_attributes(): false on any size or value the sender could not have
/// written for the scene's vertex count.
bool get_attributes(PacketReader& in, SceneArrays& scene) {
  std::uint8_t any = 0;
  if (!in.get(any) || any > 1) return false;
  if (!any) return true;
  const std::size_t n = scene.positions.size() / 3;
  std::uint8_t has_material = 0;
  if (!in.get_array(scene.uv[0]) || !in.get_array(scene.uv[1]) || !in.get_array(scene.color) ||
      !in.get(has_material) || has_material > 1 || !in.get(scene.materials_dropped))
    return false;
  for (const auto& uv : scene.uv)
    if (!uv.empty() && uv.size() != 2 * n) return false;
  if (!scene.color.empty() && scene.color.size() != 4 * n) return false;
  scene.has_material = has_material != 0;
  if (!scene.has_material) return true;
  SurfaceMaterial& m = scene.material;
  std::int32_t uv_set = 0;
  bool ok = in.get_text(m.name);
  for (double& channel : m.base_color) ok = ok && in.get(channel);
  ok = ok && in.get_text(m.texture_path) && in.get_array(m.texture_bytes) && in.get_text(m.texture_mime) &&
       in.get(uv_set) && (uv_set == 0 || uv_set == 1);
  m.texture_uv_set = uv_set;
  return ok;
}

// The start word carries the protocol version, so a helper from another build is noticed.
constexpr std::uint32_t kPacketStart = 0x50414D02, kPacketEnd = 0x454E4F44;
/// The exit status of a program the loader could not start (a missing shared library, say).
constexpr int kHelperCannotStart = 127;

std::string packet_of(const std::filesystem::path& path) {
  Packet packet;
  packet.put(kPacketStart);
  try {
    const SceneArrays scene = import_scene(path);
    packet.put(std::uint8_t{1});
    packet.put(std::uint8_t{scene.per_corner});
    packet.put(scene.skipped_primitives);
    packet.put_array(scene.positions);
    packet.put_array(scene.triangles);
    put_attributes(packet, scene);
  } catch (const std::exception& e) {
    packet.put(std::uint8_t{0});
    packet.put_text(dynamic_cast<const IoError*>(&e)
                        ? std::string(e.what())
                        : file_message(path, std::string("cannot read: ") + e.what()));
  } catch (...) {
    packet.put(std::uint8_t{0});
    packet.put_text(file_message(path, "cannot read: the importer failed"));
  }
  packet.put(kPacketEnd);
  return packet.bytes();
}

void write_all(int fd, const std::string& bytes) {
  for (std::size_t at = 0; at < bytes.size();) {
    const ssize_t n = ::write(fd, bytes.data() + at, bytes.size() - at);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    at += std::size_t(n);
  }
}

/// Where the helper is: beside this library in a build tree, in libexec in an installed prefix;
/// GENUSMAP_IMPORT_HELPER names another one, and set empty it makes the import run in this process.
std::optional<std::filesystem::path> helper_program() {
  if (const char* chosen = std::getenv("GENUSMAP_IMPORT_HELPER"))
    return *chosen ? std::optional<std::filesystem::path>(chosen) : std::nullopt;
  static const std::optional<std::filesystem::path> found = [] {
    Dl_info info{};
    if (!::dladdr(reinterpret_cast<const void*>(&helper_program), &info) || !info.dli_fname)
      return std::optional<std::filesystem::path>();
    std::error_code ignored;
    const std::filesystem::path library_dir =
        std::filesystem::canonical(info.dli_fname, ignored).parent_path();
    for (const std::filesystem::path& candidate :
         {library_dir / "genusmap-import", library_dir / GENUSMAP_LIB_TO_LIBEXEC / "genusmap-import"})
      if (::access(candidate.c_str(), X_OK) == 0) return std::optional<std::filesystem::path>(candidate);
    return std::optional<std::filesystem::path>();
  }();
  return found;
}

/// The helper's environment: this process's, with `glibc.malloc.hugetlb=1` added to GLIBC_TUNABLES
/// (after whatever tunables the user set, unless the user chose that one). Assimp 5.2's OBJ importer
/// fills a 16 MB stream buffer per file; backed by transparent huge pages that is a few page faults
/// instead of 4096, which is most of a small file's import time. glibc ignores a tunable it does not
/// know, so older glibc versions start the helper as before.
std::vector<std::string> helper_environment() {
  constexpr std::string_view kName = "GLIBC_TUNABLES=", kHugePages = "glibc.malloc.hugetlb=1";
  std::vector<std::string> env;
  bool tuned = false;
  for (char** entry = environ; entry && *entry; ++entry) {
    std::string variable(*entry);
    if (variable.starts_with(kName)) {
      tuned = true;
      if (variable.find("glibc.malloc.hugetlb=") == std::string::npos)
        variable += (variable.size() > kName.size() ? ":" : "") + std::string(kHugePages);
    }
    env.push_back(std::move(variable));
  }
  if (!tuned) env.push_back(std::string(kName) + std::string(kHugePages));
  return env;
}

}  // namespace

SceneArrays import_isolated(const std::filesystem::path& path) {
  const std::optional<std::filesystem::path> helper = helper_program();
  if (!helper) return import_scene(path);
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) return import_scene(path);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
  // Whatever a dying importer (or a sanitizer's report) prints stays out of the user's one-line error.
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  const std::string program = helper->string(), file = path.string();
  char* argv[] = {const_cast<char*>(program.c_str()), const_cast<char*>(file.c_str()), nullptr};
  std::vector<std::string> env = helper_environment();
  std::vector<char*> envp;
  envp.reserve(env.size() + 1);
  for (std::string& variable : env) envp.push_back(variable.data());
  envp.push_back(nullptr);
  pid_t child = -1;
  const int spawned = ::posix_spawn(&child, program.c_str(), &actions, nullptr, argv, envp.data());
  posix_spawn_file_actions_destroy(&actions);
  ::close(fds[1]);
  if (spawned != 0) {
    ::close(fds[0]);
    return import_scene(path);
  }
  // A watchdog for what the header checks do not foresee: Assimp spending minutes on a small file.
  // Far beyond any honest import (Assimp reads tens of megabytes a second).
  std::error_code ignored;
  const auto size = std::filesystem::file_size(path, ignored);
  const int limit_seconds = 30 + int(2 * (size == std::uintmax_t(-1) ? 0 : size >> 20));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(limit_seconds);
  std::string bytes;
  std::vector<char> buffer(1 << 16);
  bool late = false;
  for (;;) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      late = true;
      ::kill(child, SIGKILL);
      break;
    }
    pollfd ready{fds[0], POLLIN, 0};
    const int r = ::poll(&ready, 1, int(std::min<long long>(left.count(), 1000)));
    if (r < 0 && errno != EINTR) break;
    if (r <= 0) continue;
    const ssize_t n = ::read(fds[0], buffer.data(), buffer.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    bytes.append(buffer.data(), std::size_t(n));
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(child, &status, 0) < 0 && errno == EINTR) {
  }

  PacketReader in(bytes);
  std::uint32_t start = 0, end = 0;
  std::uint8_t ok = 0;
  SceneArrays scene;
  std::string error;
  bool whole = in.get(start) && start == kPacketStart && in.get(ok);
  if (whole && ok) {
    std::uint8_t per_corner = 0;
    whole = in.get(per_corner) && in.get(scene.skipped_primitives) && in.get_array(scene.positions) &&
            in.get_array(scene.triangles) && get_attributes(in, scene);
    scene.per_corner = per_corner != 0;
  } else if (whole) {
    whole = in.get_text(error);
  }
  whole = whole && in.get(end) && end == kPacketEnd && in.at_end();
  if (late)
    throw IoError(file_message(path, "cannot read: the importer did not finish within " +
                                         std::to_string(limit_seconds) +
                                         " s (does the file declare far more data than it holds?)"));
  if (!whole) {
    if (WIFEXITED(status) && WEXITSTATUS(status) == kHelperCannotStart)
      throw IoError(file_message(path, "cannot read: the import helper " + program + " did not start"));
    const std::string how = WIFSIGNALED(status) ? "killed by signal " + std::to_string(WTERMSIG(status)) +
                                                      ": " + ::strsignal(WTERMSIG(status))
                                                : "exit status " + std::to_string(WEXITSTATUS(status));
    throw IoError(file_message(path, "corrupt: the importer crashed on this file (" + how + ")"));
  }
  if (!ok) throw IoError(error);
  return scene;
}

int import_helper_main(int argc, char** argv) {
  if (argc != 2) return 2;
  // Die at once on a fault: a sanitizer's handler would spend seconds symbolising Assimp's stack.
  for (const int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) std::signal(sig, SIG_DFL);
  write_all(STDOUT_FILENO, packet_of(argv[1]));
  return 0;
}

}  // namespace genusmap::io

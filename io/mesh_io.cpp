#include "mesh_io.h"

#include <unistd.h>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <fstream>

#include "errors.h"

namespace genusmap::io {

namespace {

std::string normalized_extension(std::string extension) {
  if (!extension.empty() && extension.front() == '.') extension.erase(0, 1);
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  return extension;
}

template <class Plugin>
const Plugin* find_plugin(const std::vector<Plugin>& plugins, const std::string& extension) {
  const std::string ext = normalized_extension(extension);
  for (const Plugin& p : plugins)
    if (std::find(p.extensions.begin(), p.extensions.end(), ext) != p.extensions.end()) return &p;
  return nullptr;
}

template <class Plugin>
std::vector<std::string> all_extensions(const std::vector<Plugin>& plugins) {
  std::vector<std::string> out;
  for (const Plugin& p : plugins) out.insert(out.end(), p.extensions.begin(), p.extensions.end());
  std::sort(out.begin(), out.end());
  return out;
}

std::string joined(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

}  // namespace

void PluginRegistry::add(MeshReader reader) { readers_.push_back(std::move(reader)); }
void PluginRegistry::add(MeshWriter writer) { writers_.push_back(std::move(writer)); }
const MeshReader* PluginRegistry::reader_for(std::string extension) const {
  return find_plugin(readers_, extension);
}
const MeshWriter* PluginRegistry::writer_for(std::string extension) const {
  return find_plugin(writers_, extension);
}
std::vector<std::string> PluginRegistry::reader_extensions() const { return all_extensions(readers_); }
std::vector<std::string> PluginRegistry::writer_extensions() const { return all_extensions(writers_); }

PluginRegistry& plugins() {
  static PluginRegistry registry;
  return registry;
}

std::string file_message(const std::filesystem::path& path, const std::string& message) {
  std::string line = path.string() + ": " + message;
  std::replace_if(
      line.begin(), line.end(), [](char c) { return c == '\n' || c == '\r'; }, ' ');
  while (!line.empty() && line.back() == ' ') line.pop_back();
  return line;
}

ImportedMesh read_mesh(const std::filesystem::path& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) throw IoError(file_message(path, "no such file"));
  if (std::filesystem::is_directory(status))
    throw IoError(file_message(path, "is a directory, not a mesh file"));
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw IoError(file_message(path, std::string("cannot open: ") + std::strerror(errno)));
    if (probe.peek() == std::ifstream::traits_type::eof())
      throw IoError(file_message(path, "the file is empty"));
  }
  const MeshReader* reader = plugins().reader_for(path.extension().string());
  if (!reader)
    throw IoError(file_message(path, "unknown mesh format '" + path.extension().string() +
                                         "' (readable: " + joined(plugins().reader_extensions()) + ")"));
  ImportedMesh imported = reader->read(path);
  imported.reader = reader->name;
  return imported;
}

void write_atomically(const std::filesystem::path& target,
                      const std::function<void(const std::filesystem::path&)>& write) {
  const auto folder = target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
  std::string name = ".";  // hidden, and beside the target so the rename stays on one file system
  name += target.filename().string();
  name += ".XXXXXX";
  std::string pattern = (folder / name).string();
  const int fd = ::mkstemp(pattern.data());
  if (fd < 0) throw IoError(file_message(target, std::string("cannot write: ") + std::strerror(errno)));
  ::close(fd);
  const std::filesystem::path temporary = pattern;
  try {
    write(temporary);
    std::filesystem::permissions(
        temporary, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write |
                       std::filesystem::perms::group_read | std::filesystem::perms::others_read);
    std::filesystem::rename(temporary, target);
  } catch (const std::filesystem::filesystem_error& e) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw IoError(file_message(target, std::string("cannot write: ") + e.code().message()));
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw;
  }
}

void write_mesh(const Mesh& mesh, const std::filesystem::path& path, Polylines polylines) {
  const MeshWriter* writer = plugins().writer_for(path.extension().string());
  if (!writer)
    throw IoError(file_message(path, "unknown output format '" + path.extension().string() +
                                         "' (writable: " + joined(plugins().writer_extensions()) + ")"));
  if (!polylines.empty() && !writer->stores_polylines)
    throw IoError(
        file_message(path, "the " + writer->name + " format cannot store loops (use obj, gltf or glb)"));
  write_atomically(
      path, [&](const std::filesystem::path& temporary) { writer->write(mesh, polylines, temporary, path); });
}

}  // namespace genusmap::io

#pragma once
/// File formats for genusmap. Readers and writers are plugins that register themselves by file
/// extension (one .cpp file each); read_mesh() and write_mesh() pick one from the path.
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "mesh.h"
#include "surface_attributes.h"

namespace genusmap::io {

/// A mesh as read from a file, with what the import did to it.
struct ImportedMesh {
  Mesh mesh;
  Index welded_vertices = 0;  ///< vertices merged because they had exactly the same position
  std::string reader;         ///< the plugin that read it
  /// UVs, colours and the material, per corner of the file's triangles (empty for a reader that
  /// does not take them or a file without them).
  SurfaceAttributes attributes;
};

struct MeshReader {
  std::string name;
  std::vector<std::string> extensions;  ///< lower case, without the dot
  std::function<ImportedMesh(const std::filesystem::path&)> read;
};

/// Closed polylines to store beside a mesh (Jacobi loops, silhouettes): vertex indices into it.
using Polylines = std::span<const std::vector<Index>>;

struct MeshWriter {
  std::string name;
  std::vector<std::string> extensions;
  bool stores_polylines = false;
  /// Writes to `temporary`; write_mesh() renames it onto the target when this returns.
  std::function<void(const Mesh&, Polylines, const std::filesystem::path& temporary,
                     const std::filesystem::path& target)>
      write;
};

class PluginRegistry {
public:
  void add(MeshReader reader);
  void add(MeshWriter writer);
  /// nullptr when no plugin takes the extension (case-insensitive, dot optional).
  const MeshReader* reader_for(std::string extension) const;
  const MeshWriter* writer_for(std::string extension) const;
  std::vector<std::string> reader_extensions() const;
  std::vector<std::string> writer_extensions() const;

private:
  std::vector<MeshReader> readers_;
  std::vector<MeshWriter> writers_;
};

/// The registry every built-in plugin adds itself to at load time.
PluginRegistry& plugins();

/// Static registration helper: `const RegisterPlugin kObj{MeshWriter{...}};` in a plugin file.
struct RegisterPlugin {
  explicit RegisterPlugin(MeshReader reader) { plugins().add(std::move(reader)); }
  explicit RegisterPlugin(MeshWriter writer) { plugins().add(std::move(writer)); }
};

/// Reads a triangle mesh (all meshes of the file, node transforms applied, polygons triangulated,
/// vertices welded by exact position).
/// \throw IoError naming the file and the defect: missing, unreadable, empty, unknown extension,
///        corrupt, no triangles, an index out of range, NaN or infinite coordinates.
ImportedMesh read_mesh(const std::filesystem::path& path);

/// Writes with the plugin for the path's extension, through a temporary file in the same folder
/// renamed onto the target, so an interrupted or failed write leaves no partial file.
/// Closed polylines, if any, are stored as OBJ `l` lines (first index repeated at the end) or glTF
/// LINE_STRIP primitives. \throw IoError on an unknown extension, polylines for a format that
/// cannot store them, or a failed write.
void write_mesh(const Mesh& mesh, const std::filesystem::path& path, Polylines polylines = {});

/// Runs write(temporary) and renames the temporary onto target; on any exception the temporary is
/// removed and the target left as it was.
void write_atomically(const std::filesystem::path& target,
                      const std::function<void(const std::filesystem::path& temporary)>& write);

/// "path: message" on one line, for errors a user reads.
std::string file_message(const std::filesystem::path& path, const std::string& message);

}  // namespace genusmap::io

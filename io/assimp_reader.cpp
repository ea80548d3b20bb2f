// Reader plugin for every format genusmap imports, through Assimp.
#include <dlfcn.h>
#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <fstream>
#include <iterator>
#include <mutex>
#include <numeric>
#include <optional>
#include <sstream>
#include <string_view>
#include <tuple>

#include <assimp/BaseImporter.h>
#include <assimp/fast_atof.h>
#include <assimp/importerdesc.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/DefaultLogger.hpp>
#include <assimp/Importer.hpp>
#include <assimp/LogStream.hpp>

#include "errors.h"
#include "import_helper.h"
#include "mesh_io.h"
#include "weld.h"

namespace genusmap::io {

namespace {

// Some Assimp loaders repair corrupt data with only a log message (the OFF loader clamps vertex
// indices that are out of range). Errors logged while a file is read are collected for the thread
// reading it, so concurrent imports (batch jobs) never see each other's messages.
thread_local std::string* tls_errors = nullptr;

class ErrorCollector : public Assimp::LogStream {
public:
  void write(const char* message) override {
    // Only messages about repaired data; a missing material file, say, is no defect of the mesh.
    // The glTF loader drops faces with out-of-range indices with only a warning.
    const std::string text = message;
    const bool repaired = text.find("out of range") != std::string::npos ||
                          text.find("out-of-range") != std::string::npos ||
                          text.find("overflow") != std::string::npos;
    if (repaired && tls_errors && tls_errors->empty()) *tls_errors = text;
  }
};

void install_error_collector() {
  static std::once_flag once;
  std::call_once(once, [] {
    Assimp::DefaultLogger::create(nullptr, Assimp::Logger::NORMAL, 0);
    Assimp::DefaultLogger::get()->attachStream(new ErrorCollector,
                                               Assimp::Logger::Err | Assimp::Logger::Warn);
  });
}

std::string strip_log_prefix(std::string message) {
  // "Error, T0: OFF: ..." -> "OFF: ..."
  if (const auto colon = message.find(": ");
      (message.rfind("Error", 0) == 0 || message.rfind("Warn", 0) == 0) && colon != std::string::npos)
    message.erase(0, colon + 2);
  while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) message.pop_back();
  return message;
}

/// Assimp's number parser throws a type whose constructor the shared library does not export.
struct NumberParseFailure : std::runtime_error {
  template <class... Parts>
  explicit NumberParseFailure(Parts&&...) : std::runtime_error("not a number") {}
};

float parse_like_assimp(const std::string& word) {
  return float(Assimp::fast_atof<NumberParseFailure>(word.c_str()));
}

/// The `v` lines of an OBJ file, parsed with the very function Assimp's OBJ parser uses, so that
/// positions compare bit for bit. Empty when a `v` line does not hold three numbers.
std::vector<std::array<float, 3>> obj_file_vertices(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::array<float, 3>> out;
  std::string word;
  for (std::size_t line = 0; line < text.size();) {
    std::size_t end = text.find('\n', line);
    if (end == std::string::npos) end = text.size();
    if (end - line > 2 && text[line] == 'v' && (text[line + 1] == ' ' || text[line + 1] == '\t')) {
      std::array<float, 3> p{};
      std::size_t at = line + 2;
      for (float& coordinate : p) {
        while (at < end && (text[at] == ' ' || text[at] == '\t')) ++at;
        const std::size_t start = at;
        while (at < end && text[at] != ' ' && text[at] != '\t' && text[at] != '\r') ++at;
        if (start == at) return {};
        word.assign(text, start, at - start);
        try {
          coordinate = parse_like_assimp(word);
        } catch (const std::exception&) {
          return {};
        }
      }
      out.push_back(p);
    }
    line = end + 1;
  }
  return out;
}

/// Assimp's OBJ loader numbers vertices in order of first use by a face. Puts them back in the
/// order of the file's `v` lines, so vertex indices mean what they mean in the file.
/// Returns how many of the file's `v` lines repeat an earlier position, or kInvalid when the
/// order could not be restored.
Index restore_obj_vertex_order(const std::filesystem::path& path, std::vector<double>& positions,
                               std::vector<Index>& triangles) {
  const auto file = obj_file_vertices(path);
  using Key = std::tuple<float, float, float, Index>;
  std::vector<Key> sorted;
  for (Index i = 0; i < file.size(); ++i) sorted.emplace_back(file[i][0], file[i][1], file[i][2], i);
  std::sort(sorted.begin(), sorted.end());
  Index repeated = 0;
  for (std::size_t i = 1; i < sorted.size(); ++i)
    repeated += std::get<0>(sorted[i]) == std::get<0>(sorted[i - 1]) &&
                std::get<1>(sorted[i]) == std::get<1>(sorted[i - 1]) &&
                std::get<2>(sorted[i]) == std::get<2>(sorted[i - 1]);
  const Index n = static_cast<Index>(positions.size() / 3);
  std::vector<Index> file_index(n);
  for (Index v = 0; v < n; ++v) {
    const Key probe{float(positions[3 * v]), float(positions[3 * v + 1]), float(positions[3 * v + 2]), 0};
    const auto it = std::lower_bound(sorted.begin(), sorted.end(), probe);
    if (it == sorted.end() || std::get<0>(*it) != std::get<0>(probe) ||
        std::get<1>(*it) != std::get<1>(probe) || std::get<2>(*it) != std::get<2>(probe))
      return kInvalid;  // not a plain OBJ vertex list: keep Assimp's order
    file_index[v] = std::get<3>(*it);
  }
  std::vector<Index> order(n);
  std::iota(order.begin(), order.end(), Index{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](Index a, Index b) { return file_index[a] < file_index[b]; });
  std::vector<double> reordered(positions.size());
  std::vector<Index> new_index(n);
  for (Index k = 0; k < n; ++k) {
    new_index[order[k]] = k;
    for (int c = 0; c < 3; ++c) reordered[3 * k + c] = positions[3 * order[k] + c];
  }
  positions = std::move(reordered);
  for (Index& v : triangles) v = new_index[v];
  return repeated;
}

// ---- Declared sizes ----------------------------------------------------------------------
// Assimp sizes its arrays from the counts a PLY or OFF header declares before it reads the data
// (and a binary STL's triangle count decides how the file is read at all). A header declaring
// 10^9 vertices in a file of a few bytes made it allocate gigabytes for minutes, or fail with a
// bare std::bad_alloc. The data is checked against the declared counts first, in time linear in
// the file's size whatever the counts say, so such a file is refused at once as truncated. The same
// scan checks what Assimp's PLY and OFF loaders get wrong on their own: a PLY header must be well
// formed (Assimp's parser reads past its buffer on broken ones), and OFF faces must have 1 to 9
// corners with indices in range (Assimp clamps them, or drops the face, with only a log message).

std::string file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::string plural(std::uint64_t n, const std::string& what) {
  if (n == 1) return "1 " + what;
  return std::to_string(n) + " " + (what == "vertex" ? std::string("vertices") : what + "s");
}

std::string truncated(std::uint64_t declared, const std::string& what, std::uint64_t held) {
  return "truncated: the header declares " + plural(declared, what) + " but the file holds " +
         (held == 0 ? "none" : "only " + std::to_string(held));
}

/// Lines as Assimp's line readers see them: maximal runs of characters other than line ends,
/// the text ending at its first NUL. Counts up to `enough` lines from `at`.
std::uint64_t count_lines(std::string_view text, std::size_t at, std::uint64_t enough) {
  auto line_end = [](char c) { return c == '\n' || c == '\r' || c == '\f'; };
  std::uint64_t lines = 0;
  while (at < text.size() && text[at] != '\0' && lines < enough) {
    if (line_end(text[at])) {
      ++at;
      continue;
    }
    while (at < text.size() && text[at] != '\0' && !line_end(text[at])) ++at;
    ++lines;
  }
  return lines;
}

struct PlyProperty {
  int size = 0;        ///< bytes of a scalar, or of a list's items
  int count_size = 0;  ///< bytes of a list's length, 0 for a scalar
  bool count_signed = false;
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

/// Bytes of a PLY scalar type as Assimp names them; 0 when unknown.
int ply_type_size(std::string_view type) {
  for (auto [name, size] : {std::pair<std::string_view, int>{"char", 1},
                            {"int8", 1},
                            {"uchar", 1},
                            {"uint8", 1},
                            {"short", 2},
                            {"int16", 2},
                            {"ushort", 2},
                            {"uint16", 2},
                            {"int", 4},
                            {"int32", 4},
                            {"uint", 4},
                            {"uint32", 4},
                            {"float", 4},
                            {"float32", 4},
                            {"double", 8},
                            {"float64", 8},
                            {"double64", 8}})
    if (type == name) return size;
  return 0;
}

/// A word from the file for a message: at most 24 characters, anything unprintable as '?'.
std::string printable(std::string_view word) {
  std::string out = "'";
  for (const char c : word.substr(0, 24)) out += std::isprint(static_cast<unsigned char>(c)) ? c : '?';
  return out + (word.size() > 24 ? "...'" : "'");
}

/// Assimp's PLY parser reads past its buffer on some broken headers, so a PLY header must be
/// well formed here before Assimp sees it: `ply`, a format, elements with their counts and
/// properties of known types, `end_header`.
std::string ply_defect(std::string_view text) {
  // Assimp takes any file starting with these three letters, in either case, for a PLY.
  auto lower = [](char c) { return char(std::tolower(static_cast<unsigned char>(c))); };
  if (text.size() < 3 || lower(text[0]) != 'p' || lower(text[1]) != 'l' || lower(text[2]) != 'y') return {};
  std::vector<PlyElement> elements;
  std::string format;
  std::size_t at = 0, data = std::string_view::npos;
  bool first = true;
  while (at < text.size() && data == std::string_view::npos) {
    std::size_t end = text.find('\n', at);
    if (end == std::string_view::npos) end = text.size();
    std::istringstream line{std::string(text.substr(at, end - at))};
    at = end + 1;
    std::string keyword;
    line >> keyword;
    if (first) {
      std::string magic = keyword;
      std::transform(magic.begin(), magic.end(), magic.begin(), lower);
      if (magic != "ply" || line >> keyword) return "corrupt: the first line of a PLY file must be 'ply'";
      first = false;
    } else if (keyword == "format") {
      line >> format;
      if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian")
        return "corrupt: unknown PLY format " + printable(format);
    } else if (keyword == "element") {
      PlyElement e;
      std::string count;
      line >> e.name >> count;
      if (count.empty() || count[0] < '0' || count[0] > '9')
        return "corrupt: the PLY element " + printable(e.name) + " has no count";
      // Leading digits, wrapping at 32 bits, as Assimp reads the count.
      std::uint32_t n = 0;
      for (std::size_t k = 0; k < count.size() && count[k] >= '0' && count[k] <= '9'; ++k)
        n = n * 10 + std::uint32_t(count[k] - '0');
      e.count = n;
      elements.push_back(std::move(e));
    } else if (keyword == "property") {
      if (elements.empty()) return "corrupt: a PLY property before any element";
      std::string type;
      line >> type;
      PlyProperty p;
      if (type == "list") {
        std::string count_type, item_type;
        line >> count_type >> item_type;
        p.count_size = ply_type_size(count_type);
        p.count_signed = count_type == "char" || count_type == "int8" || count_type == "short" ||
                         count_type == "int16" || count_type == "int" || count_type == "int32";
        p.size = ply_type_size(item_type);
        if (!p.size) return "corrupt: unknown PLY property type " + printable(item_type);
        // A list length must be an integer.
        if (!p.count_size || count_type.find("float") != std::string::npos ||
            count_type.find("double") != std::string::npos)
          return "corrupt: PLY list length type " + printable(count_type) + " is not an integer type";
      } else {
        p.size = ply_type_size(type);
        if (!p.size) return "corrupt: unknown PLY property type " + printable(type);
      }
      elements.back().properties.push_back(p);
    } else if (keyword == "end_header") {
      data = at;
    } else if (keyword != "comment" && keyword != "obj_info" && !keyword.empty()) {
      return "corrupt: unexpected PLY header line starting " + printable(keyword);
    }
  }
  if (data == std::string_view::npos) return "corrupt: the PLY header has no end_header line";
  if (format.empty()) return "corrupt: the PLY header has no format line";
  if (data > text.size()) data = text.size();

  if (format == "ascii") {
    // Assimp reads one line per element instance.
    for (const PlyElement& e : elements) {
      if (e.properties.empty()) continue;
      const std::uint64_t lines = count_lines(text, data, e.count);
      if (lines < e.count) return truncated(e.count, printable(e.name) + " element", lines);
      // Past this element's lines.
      for (std::uint64_t k = 0; k < e.count; ++k) {
        while (data < text.size() && (text[data] == '\n' || text[data] == '\r' || text[data] == '\f')) ++data;
        while (data < text.size() && text[data] != '\n' && text[data] != '\r' && text[data] != '\f') ++data;
      }
    }
    return {};
  }
  const bool big_endian = format == "binary_big_endian";
  auto read_count = [&](std::size_t pos, const PlyProperty& p) -> long long {
    std::uint64_t v = 0;
    for (int b = 0; b < p.count_size; ++b) {
      const auto byte = std::uint64_t(static_cast<unsigned char>(text[pos + b]));
      v |= byte << (8 * (big_endian ? p.count_size - 1 - b : b));
    }
    if (p.count_signed && (v >> (8 * p.count_size - 1)) & 1) return -1;
    return static_cast<long long>(v);
  };
  std::size_t pos = data;
  for (const PlyElement& e : elements) {
    if (e.properties.empty()) continue;
    const bool has_list = std::any_of(e.properties.begin(), e.properties.end(),
                                      [](const PlyProperty& p) { return p.count_size != 0; });
    if (!has_list) {
      std::uint64_t size = 0;
      for (const PlyProperty& p : e.properties) size += p.size;
      const std::uint64_t held = (text.size() - pos) / size;
      if (held < e.count) return truncated(e.count, printable(e.name) + " element", held);
      pos += e.count * size;
      continue;
    }
    // Every instance takes at least one byte, so this loop ends within the file's size.
    for (std::uint64_t i = 0; i < e.count; ++i) {
      for (const PlyProperty& p : e.properties) {
        const std::size_t left = text.size() - pos;
        if (!p.count_size) {
          if (left < std::size_t(p.size)) return truncated(e.count, printable(e.name) + " element", i);
          pos += p.size;
          continue;
        }
        if (left < std::size_t(p.count_size)) return truncated(e.count, printable(e.name) + " element", i);
        const long long n = read_count(pos, p);
        if (n < 0)
          return "corrupt: " + printable(e.name) + " element " + std::to_string(i) +
                 " has a negative list length";
        pos += p.count_size;
        if (std::uint64_t(n) > (text.size() - pos) / std::uint64_t(p.size))
          return truncated(e.count, printable(e.name) + " element", i);
        pos += std::size_t(n) * p.size;
      }
    }
  }
  return {};
}

/// The OFF header as Assimp's OFF loader reads it: an optional [ST][C][N][4][n] prefix and OFF
/// keyword, a dimension after the n prefix, then vertex, face and edge counts, comments (#)
/// between tokens. Every vertex and every face then takes one line.
std::string off_defect(std::string_view text) {
  std::size_t at = 0;
  auto next_token = [&] {
    for (;;) {
      while (at < text.size() && (text[at] == ' ' || text[at] == '\t' || text[at] == '\n' ||
                                  text[at] == '\r' || text[at] == '\f'))
        ++at;
      if (at < text.size() && text[at] == '#') {
        while (at < text.size() && text[at] != '\n' && text[at] != '\r') ++at;
        continue;
      }
      return;
    }
  };
  auto number = [&]() -> std::optional<std::uint32_t> {
    if (at >= text.size() || text[at] < '0' || text[at] > '9') return std::nullopt;
    std::uint32_t v = 0;  // wraps like Assimp's parser, so the check sees the counts Assimp will use
    while (at < text.size() && text[at] >= '0' && text[at] <= '9')
      v = v * 10 + std::uint32_t(text[at++] - '0');
    return v;
  };
  auto prefix = [&](std::string_view word) {
    if (text.substr(at, word.size()) != word) return false;
    at += word.size();
    return true;
  };
  next_token();
  prefix("ST");
  prefix("C");
  prefix("N");
  prefix("4");
  const bool has_dimension = prefix("n");
  // The keyword is optional: Assimp then reads the counts from the first number on.
  prefix("OFF");
  next_token();
  if (has_dimension) {
    if (!number()) return {};
    next_token();
  }
  const auto vertices = number();
  next_token();
  const auto faces = number();
  next_token();
  if (!vertices || !faces || !*vertices || !*faces) return {};  // Assimp names these itself
  number();                                                     // edges, unused
  next_token();
  const std::uint64_t needed = std::uint64_t(*vertices) + *faces;
  const std::uint64_t lines = count_lines(text, at, needed);
  if (lines < needed)
    return "truncated: the header declares " + plural(*vertices, "vertex") + " and " +
           plural(*faces, "face") + ", one line each, but the file holds only " + plural(lines, "line");

  // Assimp's OFF loader reads a negative index as 0, clamps one out of range and drops a face of
  // more than 9 corners, each with only a log message: the faces are checked here.
  auto line_end = [](char c) { return c == '\n' || c == '\r' || c == '\f' || c == '\0'; };
  auto next_line = [&] {
    while (at < text.size() && line_end(text[at])) ++at;
    const std::size_t start = at;
    while (at < text.size() && !line_end(text[at])) ++at;
    return text.substr(start, at - start);
  };
  auto words = [](std::string_view line) {
    std::vector<std::string_view> out;
    for (std::size_t k = 0; k < line.size();) {
      while (k < line.size() && (line[k] == ' ' || line[k] == '\t')) ++k;
      const std::size_t start = k;
      while (k < line.size() && line[k] != ' ' && line[k] != '\t') ++k;
      if (k > start) out.push_back(line.substr(start, k - start));
    }
    return out;
  };
  for (std::uint32_t v = 0; v < *vertices; ++v) {
    const std::string_view line = next_line();
    if (!has_dimension && words(line).size() < 3)
      return "corrupt: vertex " + std::to_string(v) + " has fewer than 3 coordinates";
  }
  auto digits = [](std::string_view word) {
    return !word.empty() &&
           std::all_of(word.begin(), word.end(), [](char c) { return c >= '0' && c <= '9'; });
  };
  for (std::uint32_t f = 0; f < *faces; ++f) {
    const auto w = words(next_line());
    const std::string face = "face " + std::to_string(f);
    if (w.empty() || !digits(w[0])) return "corrupt: " + face + " does not start with its number of corners";
    const std::size_t corners = w[0].size() > 2 ? 100 : std::stoul(std::string(w[0]));
    if (corners == 0 || corners > 9)
      return "corrupt: " + face + " has " + std::string(w[0]) + " corners (Assimp's OFF reader takes 1 to 9)";
    if (w.size() < 1 + corners)
      return "corrupt: " + face + " lists fewer than its " + std::string(w[0]) + " corners";
    for (std::size_t k = 1; k <= corners; ++k) {
      if (w[k][0] == '-') return "corrupt: " + face + " has a negative vertex index " + printable(w[k]);
      if (!digits(w[k]))
        return "corrupt: " + face + " has a vertex index that is not a number: " + printable(w[k]);
      if (w[k].size() > 10 || std::stoull(std::string(w[k])) >= *vertices)
        return "corrupt: " + face + " refers to vertex " + printable(w[k]) + ", out of range for " +
               plural(*vertices, "vertex");
    }
  }
  return {};
}

/// A binary STL is an 80-byte header, a triangle count and 50 bytes per triangle; Assimp reads
/// a file as binary only when its size matches, and otherwise as text only if it starts with
/// "solid".
std::string stl_defect(std::string_view text) {
  const std::size_t start = text.find_first_not_of(" \t\r\n");
  if (start != std::string_view::npos && text.substr(start, 5) == "solid") return {};
  if (text.size() < 84)
    return "corrupt: " + std::to_string(text.size()) +
           " bytes are too few for a binary STL (an 84-byte header) and it is not an ASCII STL";
  std::uint64_t declared = 0;
  for (int b = 0; b < 4; ++b) declared |= std::uint64_t(static_cast<unsigned char>(text[80 + b])) << (8 * b);
  const std::uint64_t expected = 84 + 50 * declared;
  if (expected == text.size()) return {};
  if (expected > text.size()) return truncated(declared, "triangle", (text.size() - 84) / 50);
  return "corrupt: the binary STL header declares " + plural(declared, "triangle") + " (" +
         std::to_string(expected) + " bytes) but the file has " + std::to_string(text.size()) + " bytes";
}

/// Why the file cannot hold the data its header declares, or empty.
std::string declared_size_defect(const std::filesystem::path& path, const std::string& ext) {
  if (ext != ".ply" && ext != ".off" && ext != ".stl") return {};
  const std::string bytes = file_bytes(path);
  if (ext == ".ply") return ply_defect(bytes);
  if (ext == ".off") return off_defect(bytes);
  return stl_defect(bytes);
}

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

/// The defect of the scene's non-finite vertex `v`, under the name a user finds it by in the file:
/// Assimp numbers an OBJ's and an STL's vertices per face corner.
std::string nonfinite_vertex(const std::filesystem::path& path, std::size_t v) {
  const std::string ext = lower_extension(path);
  if (ext == ".obj") {
    const auto file = obj_file_vertices(path);
    for (std::size_t k = 0; k < file.size(); ++k)
      if (!std::isfinite(file[k][0]) || !std::isfinite(file[k][1]) || !std::isfinite(file[k][2]))
        return "vertex " + std::to_string(k + 1) +
               " (counting v lines from 1) has a NaN or infinite coordinate";
  }
  if (ext == ".stl") return "triangle " + std::to_string(v / 3) + " has a NaN or infinite coordinate";
  return "vertex " + std::to_string(v) + " has a NaN or infinite coordinate";
}

/// What the reader takes from Assimp's scene: every mesh's vertices, in order, and its triangles
/// as indices into that list.
struct SceneArrays {
  std::vector<double> positions;
  std::vector<Index> triangles;
  Index skipped_primitives = 0;  ///< points, lines and polygons Assimp did not triangulate
  bool per_corner = false;       ///< one vertex per face corner (OBJ as Assimp loads it, STL)
};

/// Leaves the importer only the loaders of this file's extension. Assimp otherwise offers a file
/// that its loader refuses to every other loader by content, so an .obj holding some other format's
/// bytes could reach any of Assimp's seventy loaders, most of which genusmap never means to run.
void keep_loaders_for(Assimp::Importer& importer, const std::string& extension) {
  std::vector<Assimp::BaseImporter*> others;
  for (std::size_t i = 0; i < importer.GetImporterCount(); ++i) {
    const aiImporterDesc* desc = importer.GetImporterInfo(i);
    std::istringstream names(desc && desc->mFileExtensions ? desc->mFileExtensions : "");
    bool ours = false;
    for (std::string name; names >> name;) ours = ours || name == extension;
    if (!ours) others.push_back(importer.GetImporter(i));
  }
  for (Assimp::BaseImporter* loader : others)
    if (importer.UnregisterLoader(loader) == aiReturn_SUCCESS)
      delete loader;  // unregistering does not free it
}

/// Assimp's reason for refusing a file, in the words of genusmap's other messages where Assimp
/// speaks of its own data structures.
std::string assimp_error(const std::filesystem::path& path, std::string error) {
  // Assimp catches its own allocation failures and reports only the exception's name.
  if (error.find("bad_alloc") != std::string::npos)
    return "cannot read: out of memory (the file declares more data than it holds, or more than this machine "
           "can load)";
  if (error.find("No suitable reader found") != std::string::npos)
    return "cannot read: not a valid " + path.extension().string() +
           " file (no reader recognises its contents)";
  if (error.find("contains no faces") != std::string::npos) return "has no faces";
  if (error.find("exceeds size of actual data") != std::string::npos)
    return "truncated: the glTF buffer declares more bytes than the file holds";
  // "Validation failed: aiMesh::mFaces[3]::mIndices[2] is out of range"
  if (const auto at = error.find("aiMesh::mFaces[");
      at != std::string::npos && error.find("out of range") != std::string::npos) {
    const auto end = error.find(']', at);
    return "corrupt: face " + error.substr(at + 15, end - at - 15) + " refers to a vertex index out of range";
  }
  while (!error.empty() && (error.back() == '\n' || error.back() == ' ')) error.pop_back();
  return "cannot read: " + error;
}

/// Assimp's import of the file. \throw IoError naming the file and the defect.
SceneArrays import_scene(const std::filesystem::path& path) {
  install_error_collector();
  std::string logged_error;
  tls_errors = &logged_error;
  struct Reset {
    ~Reset() { tls_errors = nullptr; }
  } reset;

  Assimp::Importer importer;
  keep_loaders_for(importer, lower_extension(path).substr(1));
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS, aiComponent_BONEWEIGHTS | aiComponent_ANIMATIONS |
                                                          aiComponent_TEXTURES | aiComponent_LIGHTS |
                                                          aiComponent_CAMERAS | aiComponent_MATERIALS);
  const unsigned flags = aiProcess_Triangulate | aiProcess_RemoveComponent | aiProcess_PreTransformVertices |
                         aiProcess_ValidateDataStructure;
  const aiScene* scene = importer.ReadFile(path.string(), flags);
  if (!scene) throw IoError(file_message(path, assimp_error(path, importer.GetErrorString())));
  if (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE)
    throw IoError(file_message(path, "cannot read: the file is incomplete"));
  if (!logged_error.empty()) {
    // "Some faces had out-of-range indices. Those faces were dropped." (glTF)
    const bool dropped = logged_error.find("out-of-range") != std::string::npos;
    throw IoError(file_message(path, dropped ? "corrupt: some faces refer to vertex indices out of range"
                                             : "corrupt: " + strip_log_prefix(logged_error)));
  }

  SceneArrays out;
  // Formats without a shared vertex list come with one vertex per corner; the exact-position weld
  // rebuilds the shared vertices.
  out.per_corner = scene->mNumMeshes > 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m)
    out.per_corner = out.per_corner && scene->mMeshes[m]->mNumVertices == 3 * scene->mMeshes[m]->mNumFaces;

  std::vector<double>& positions = out.positions;
  std::vector<Index>& triangles = out.triangles;
  std::size_t total_vertices = 0, total_faces = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    total_vertices += scene->mMeshes[m]->mNumVertices;
    total_faces += scene->mMeshes[m]->mNumFaces;
  }
  positions.reserve(3 * total_vertices);
  triangles.reserve(3 * total_faces);
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    const Index base = static_cast<Index>(positions.size() / 3);
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
        throw IoError(file_message(path, nonfinite_vertex(path, base + v)));
      positions.insert(positions.end(), {double(p.x), double(p.y), double(p.z)});
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) {
        ++out.skipped_primitives;
        continue;
      }
      for (unsigned k = 0; k < 3; ++k) {
        if (face.mIndices[k] >= mesh->mNumVertices)
          throw IoError(file_message(path, "face " + std::to_string(f) + " refers to vertex " +
                                               std::to_string(face.mIndices[k]) + " of " +
                                               std::to_string(mesh->mNumVertices)));
        triangles.push_back(base + face.mIndices[k]);
      }
    }
  }
  return out;
}

// ---- Import in a helper process -----------------------------------------------------------
// Assimp's loaders (Debian's libassimp5 5.2.5) crash on some malformed files: a PLY with a broken
// header, for one, reads past its buffer. genusmap must refuse a bad file with one line, never die
// on it, so the import runs in a helper process, `genusmap-import` (import_worker_main.cpp), that
// sends the scene's arrays back through a pipe. A helper that dies is a file Assimp could not read.
// The helper is started with posix_spawn, a fresh program: forking this process instead would copy
// it with whatever locks its other threads hold (the allocator's, Assimp's logger's, TBB's), and the
// child could wait on them for ever.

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

// The start word carries the protocol version, so a helper from another build is noticed.
constexpr std::uint32_t kPacketStart = 0x50414D01, kPacketEnd = 0x454E4F44;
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

/// The scene's arrays, imported by the helper process; in this process when there is no helper.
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
  pid_t child = -1;
  const int spawned = ::posix_spawn(&child, program.c_str(), &actions, nullptr, argv, environ);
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
            in.get_array(scene.triangles);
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

ImportedMesh read_with_assimp(const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  if (const std::string defect = declared_size_defect(path, ext); !defect.empty())
    throw IoError(file_message(path, defect));
  SceneArrays scene = import_isolated(path);
  std::vector<double>& positions = scene.positions;
  std::vector<Index>& triangles = scene.triangles;
  if (triangles.empty())
    throw IoError(file_message(
        path, scene.skipped_primitives ? "has only points or lines, no triangles" : "has no faces"));

  const Index repeated_obj_positions =
      ext == ".obj" && scene.per_corner ? restore_obj_vertex_order(path, positions, triangles) : kInvalid;

  ImportedMesh out;
  // A file with its own vertex list may keep coincident vertices apart on purpose (a pinch); one
  // that came per corner cannot say so, and every coincident vertex is one.
  const Index merged = weld_exact_duplicates(positions, triangles, /*keep_pinches=*/!scene.per_corner);
  // Per-corner loads merge every corner; what a user wants to know is how many of the file's own
  // vertices were duplicates (for OBJ, its repeated `v` positions; for STL every corner counts).
  out.welded_vertices = repeated_obj_positions != kInvalid ? repeated_obj_positions : merged;
  out.mesh = Mesh(positions, triangles);
  return out;
}

const RegisterPlugin kAssimpReader{
    MeshReader{"assimp", {"obj", "ply", "stl", "off", "gltf", "glb", "fbx", "dae"}, read_with_assimp}};

}  // namespace

int import_helper_main(int argc, char** argv) {
  if (argc != 2) return 2;
  // Die at once on a fault: a sanitizer's handler would spend seconds symbolising Assimp's stack.
  for (const int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) std::signal(sig, SIG_DFL);
  write_all(STDOUT_FILENO, packet_of(argv[1]));
  return 0;
}

}  // namespace genusmap::io

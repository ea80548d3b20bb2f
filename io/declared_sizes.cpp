// Declared sizes (see declared_sizes.h).
//
// Assimp sizes its arrays from the counts a PLY or OFF header declares before it reads the data
// (and a binary STL's triangle count decides how the file is read at all). A header declaring
// 10^9 vertices in a file of a few bytes made it allocate gigabytes for minutes, or fail with a
// bare std::bad_alloc. The data is checked against the declared counts first, in time linear in
// the file's size whatever the counts say, so such a file is refused at once as truncated. The same
// scan checks what Assimp's PLY and OFF loaders get wrong on their own: a PLY header must be well
// formed (Assimp's parser reads past its buffer on broken ones), and OFF faces must have 1 to 9
// corners with indices in range (Assimp clamps them, or drops the face, with only a log message).
#include "declared_sizes.h"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <optional>
#include <sstream>
#include <string_view>
#include <vector>

#include "files.h"

namespace genusmap::io {

namespace {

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

}  // namespace

std::string declared_size_defect(const std::filesystem::path& path, const std::string& ext) {
  if (ext != ".ply" && ext != ".off" && ext != ".stl") return {};
  const std::string bytes = file_bytes(path);
  if (ext == ".ply") return ply_defect(bytes);
  if (ext == ".off") return off_defect(bytes);
  return stl_defect(bytes);
}

}  // namespace genusmap::io

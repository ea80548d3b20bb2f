#pragma once
/// Exceptions raised at genusmap's boundaries (files, user options, mesh validation).
/// Programmer contracts inside the engine are assertions; these carry messages a user can act on:
/// each names the file (when there is one) and the defect.
#include <stdexcept>
#include <string>

namespace genusmap {

/// The input is not something genusmap can work on: open, non-manifold, NaN, bad option value...
class InvalidInput : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// A topological operation cannot be carried out on this mesh (non-manifold edge, a cut path that
/// is not a simple closed loop, a patch that does not fit its boundary...).
class TopologyError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// One of a pair's two input meshes is beyond the loop search: its geometry is too degenerate for a
/// fair Morse function to find one loop per tunnel. `what()` says "source: ..." or "target: ...";
/// `defect()` is the reason alone, for a message that names the input's file instead.
class InputGeometryError : public TopologyError {
public:
  InputGeometryError(int input, const std::string& defect)
      : TopologyError((input == 0 ? "source: " : "target: ") + defect), input_(input), defect_(defect) {}
  int input() const { return input_; }  ///< 0 for the source, 1 for the target
  const std::string& defect() const { return defect_; }

private:
  int input_;
  std::string defect_;
};

/// A file cannot be read or written: missing, unreadable, corrupt, unknown format, disk full.
class IoError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

}  // namespace genusmap

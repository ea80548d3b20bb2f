// Uses genusmap only through its installed headers and libraries: a genus-2 surface, validated and
// written to argv[1] (the format from the extension).
#include <cstdio>
#include <exception>

#include <mesh_io.h>
#include <mesh_validation.h>
#include <procedural.h>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUTPUT_MESH\n", argv[0]);
    return 2;
  }
  try {
    const genusmap::Mesh mesh = genusmap::make_genus_surface(2, 2000);
    const genusmap::TopologyReport report = genusmap::validate_mesh(mesh);
    if (report.genus != 2) {
      std::fprintf(stderr, "expected genus 2, got %d\n", report.genus.value_or(-1));
      return 1;
    }
    genusmap::io::write_mesh(mesh, argv[1]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "genusmap_consumer: %s\n", e.what());
    return 1;
  }
  return 0;
}

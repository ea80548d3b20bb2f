// Elementary functions with the same bits on every machine (engine/core/portable_math.h): close to
// libm's over wide ranges, libm's special values, and genusmap's outputs the same bytes whichever
// implementation glibc's libm picks for the CPU (GLIBC_TUNABLES turns its FMA and AVX2 variants
// off, as a machine without them runs).
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <tuple>

#include "portable_math.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

/// |a - b| in units of the last place of b (0 when both are the same NaN or infinity).
double ulps(double a, double b) {
  if (a == b || (std::isnan(a) && std::isnan(b))) return 0;
  return std::abs(a - b) /
         std::max(std::abs(std::nextafter(b, INFINITY) - b), std::numeric_limits<double>::denorm_min());
}

}  // namespace

TEST_CASE("portable elementary functions stay within a few ulps of libm", "[portable_math]") {
  std::mt19937_64 random(7);
  auto uniform = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(random); };
  double worst_sin = 0, worst_cos = 0, worst_atan2 = 0, worst_hypot = 0, worst_log2 = 0, worst_log = 0;
  double worst_exp2 = 0, worst_pow = 0, worst_cbrt = 0;
  for (int i = 0; i < 200000; ++i) {
    const double x = uniform(-100, 100), small = uniform(-1e-3, 1e-3);
    worst_sin = std::max(
        {worst_sin, ulps(portable::sin(x), std::sin(x)), ulps(portable::sin(small), std::sin(small))});
    worst_cos = std::max(
        {worst_cos, ulps(portable::cos(x), std::cos(x)), ulps(portable::cos(small), std::cos(small))});
    const double y = uniform(-10, 10) * std::pow(10.0, uniform(-6, 6)),
                 z = uniform(-10, 10) * std::pow(10.0, uniform(-6, 6));
    worst_atan2 = std::max(worst_atan2, ulps(portable::atan2(y, z), std::atan2(y, z)));
    worst_hypot = std::max(worst_hypot, ulps(portable::hypot(y, z), std::hypot(y, z)));
    const double p = std::pow(10.0, uniform(-300, 300));
    worst_log2 = std::max(worst_log2, ulps(portable::log2(p), std::log2(p)));
    worst_log = std::max(worst_log, ulps(portable::log(p), std::log(p)));
    worst_cbrt = std::max(
        {worst_cbrt, ulps(portable::cbrt(p), std::cbrt(p)), ulps(portable::cbrt(-p), std::cbrt(-p))});
    const double e = uniform(-1000, 1000);
    worst_exp2 = std::max(worst_exp2, ulps(portable::exp2(e), std::exp2(e)));
    const double base = uniform(0.01, 10), power = uniform(-20, 20);
    worst_pow = std::max(worst_pow, ulps(portable::pow(base, power), std::pow(base, power)));
  }
  CAPTURE(worst_sin, worst_cos, worst_atan2, worst_hypot, worst_log2, worst_log, worst_exp2, worst_pow,
          worst_cbrt);
  CHECK(worst_sin <= 2);
  CHECK(worst_cos <= 2);
  CHECK(worst_atan2 <= 2);
  CHECK(worst_hypot <= 2);
  CHECK(worst_log2 <= 2);
  CHECK(worst_log <= 2);
  CHECK(worst_cbrt <= 4);  // Newton's last step rounds y^3 - x
  CHECK(worst_exp2 <= 2);
  CHECK(worst_pow <= 128);  // exp2(y log2 x): log2's rounding error times |y| (up to 20)
  // Values the callers rely on exactly.
  CHECK(portable::sin(0.0) == 0);
  CHECK(std::signbit(portable::sin(-0.0)));
  CHECK(portable::cos(0.0) == 1);
  CHECK(portable::log2(1024.0) == 10);
  CHECK(portable::log2(1.0) == 0);
  CHECK(portable::exp2(-3.0) == 0.125);
  CHECK(portable::pow(3.7, 0.0) == 1);
  CHECK(portable::cbrt(27.0) == 3);
  CHECK(portable::cbrt(-8.0) == -2);
  CHECK(portable::hypot(3.0, 4.0) == 5);
}

TEST_CASE("portable atan2 and the others take libm's special values", "[portable_math]") {
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  for (const double y : {0.0, -0.0, 1.0, -1.0, inf, -inf})
    for (const double x : {0.0, -0.0, 1.0, -1.0, inf, -inf}) {
      INFO("atan2(" << y << ", " << x << ")");
      const double a = portable::atan2(y, x), b = std::atan2(y, x);
      CHECK(ulps(a, b) <= 1);
      CHECK(std::signbit(a) == std::signbit(b));
    }
  CHECK(std::isnan(portable::atan2(nan, 1.0)));
  CHECK(std::isnan(portable::sin(inf)));
  CHECK(std::isnan(portable::cos(nan)));
  CHECK(portable::hypot(-inf, nan) == inf);
  CHECK(portable::log2(0.0) == -inf);
  CHECK(std::isnan(portable::log(-1.0)));
  CHECK(portable::exp2(2000.0) == inf);
  CHECK(portable::exp2(-2000.0) == 0);
  CHECK(portable::pow(0.0, 2.0) == 0);
  CHECK(std::isnan(portable::pow(-2.0, 0.5)));
}

TEST_CASE("outputs are the same bytes whichever libm variant the CPU selects", "[portable_math][cli]") {
  // glibc picks FMA / AVX2 versions of sin, cos, atan2, log, pow ... where the CPU has them; a farm
  // node without them (or with them turned off) must write the same file.
  const auto folder = scratch_folder("portable-math");
  const std::string off = "GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA,-AVX ";
  for (const auto& [name, genus, faces, holes] :
       {std::tuple{"a", 3, 6000, 0}, std::tuple{"b", 1, 4000, 0}, std::tuple{"c", 0, 5000, 2}}) {
    const std::string file = (folder / (std::string(name) + ".obj")).string();
    const std::string args = "generate --genus " + std::to_string(genus) + " --faces " +
                             std::to_string(faces) + " --holes " + std::to_string(holes) + " -o ";
    REQUIRE(run_tool(args + file).exit_code == 0);
    REQUIRE(run_command(off + GENUSMAP_TOOL + (" " + args) + file + ".off.obj").exit_code == 0);
    CHECK(read_text(file) == read_text(file + ".off.obj"));
  }
  const std::string a = (folder / "a.obj").string(), b = (folder / "b.obj").string(),
                    c = (folder / "c.obj").string();
  for (const std::string& pair : {a + " " + b, c + " " + b}) {
    INFO(pair);
    const auto plain = folder / "plain.glb", variant = folder / "variant.glb";
    REQUIRE(wrote_outputs(run_tool("morph " + pair + " --frames 6 --align auto -o " + plain.string())));
    REQUIRE(wrote_outputs(run_command(off + GENUSMAP_TOOL + " morph " + pair +
                                      " --frames 6 --align auto -o " + variant.string())));
    CHECK(read_text(plain) == read_text(variant));
  }
  if (shared_meshes().empty()) {
    WARN("skipped the shared meshes: ../shared/meshes is absent");
    return;
  }
  // A pair whose bytes differed between two machines before these functions.
  const std::string real =
      (shared_meshes() / "3holes.off").string() + " " + (shared_meshes() / "fertility.off").string();
  const auto plain = folder / "real.glb", variant = folder / "real-variant.glb";
  const ToolRun p = run_tool("map " + real + " -o " + plain.string() + " --json");
  const ToolRun v = run_command(off + GENUSMAP_TOOL + " map " + real + " -o " + variant.string() + " --json");
  REQUIRE(wrote_outputs(p));
  REQUIRE(wrote_outputs(v));
  CHECK(read_text(plain) == read_text(variant));
  // The reports alike but for their timings (as scripts/golden.sh compares them).
  const std::function<void(nlohmann::json&)> strip = [&](nlohmann::json& j) {
    if (j.is_object()) {
      for (const char* key : {"seconds", "stage_seconds"}) j.erase(key);
      for (auto& item : j.items()) strip(item.value());
    } else if (j.is_array()) {
      for (auto& item : j) strip(item);
    }
  };
  auto without_seconds = [&](const std::string& text) {
    nlohmann::json j = nlohmann::json::parse(text);
    strip(j);
    return j.dump();
  };
  CHECK(without_seconds(p.out) == without_seconds(v.out));
}

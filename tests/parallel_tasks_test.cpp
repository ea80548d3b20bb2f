// Side-by-side stages (engine/parallel_tasks.h): a stage that fails must not cut short the
// parallel loops inside the other one. tbb::parallel_invoke cancels its sibling's nested loops,
// which then return with iterations never run; the cross-parameterization crashed on that when
// one input was refused while the other's Reeb graph was being built.
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include "parallel_tasks.h"

namespace {

using namespace std::chrono_literals;

constexpr std::size_t kIterations = 1 << 16;

/// Waits (at most a second, for a run on one thread) until the failing task has thrown, then runs
/// a nested parallel loop and returns how many of its iterations ran.
std::size_t nested_loop_after(const std::atomic<bool>& thrown) {
  const auto deadline = std::chrono::steady_clock::now() + 1s;
  while (!thrown && std::chrono::steady_clock::now() < deadline) std::this_thread::yield();
  std::this_thread::sleep_for(20ms);  // the failure reaches the scheduler
  std::atomic<std::size_t> ran{0};
  tbb::parallel_for(std::size_t(0), kIterations, [&](std::size_t) {
    std::this_thread::sleep_for(std::chrono::nanoseconds(200));
    ++ran;
  });
  return ran;
}

}  // namespace

TEST_CASE("a failing stage leaves the other stage's nested loops whole", "[parallel]") {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
  std::atomic<bool> thrown{false};
  std::size_t ran = 0;
  auto fail = [&] {
    thrown = true;
    throw std::runtime_error("source refused");
  };
  CHECK_THROWS_WITH(genusmap::detail::invoke_both(fail, [&] { ran = nested_loop_after(thrown); }),
                    "source refused");
  CHECK(ran == kIterations);
}

TEST_CASE("when both stages fail, the first stage's error is the one reported", "[parallel]") {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
  for (int run = 0; run < 20; ++run) {
    CHECK_THROWS_WITH(genusmap::detail::invoke_both([] { throw std::runtime_error("first"); },
                                                    [] { throw std::runtime_error("second"); }),
                      "first");
  }
}

TEST_CASE("run_tasks runs every task whole and reports the lowest-numbered failure", "[parallel]") {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
  std::atomic<bool> thrown{false};
  std::vector<std::size_t> ran(4, 0);
  CHECK_THROWS_WITH(genusmap::detail::run_tasks(4,
                                                [&](std::size_t i) {
                                                  if (i == 1 || i == 3) {
                                                    thrown = true;
                                                    throw std::runtime_error("task " + std::to_string(i));
                                                  }
                                                  ran[i] = nested_loop_after(thrown);
                                                }),
                    "task 1");
  CHECK(ran[0] == kIterations);
  CHECK(ran[2] == kIterations);
}

// Independent stages of the pipeline run side by side: the source's and the target's, one task per
// loop, patch or part.
#pragma once

#include <cstddef>
#include <exception>
#include <utility>
#include <vector>

#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

namespace genusmap::detail {

/// Runs `first` and `second` in parallel and then rethrows what `first` threw, else what `second`
/// threw. Unlike tbb::parallel_invoke, an exception in one does not cancel the other: TBB's
/// cancellation would reach the parallel loops nested inside the other stage, which would return
/// with part of their iterations never run and leave that stage's arrays half written. The error a
/// user sees is also the same on every run (the source's when both fail).
template <class First, class Second>
void invoke_both(First&& first, Second&& second) {
  std::exception_ptr first_error, second_error;
  tbb::parallel_invoke(
      [&] {
        try {
          std::forward<First>(first)();
        } catch (...) {
          first_error = std::current_exception();
        }
      },
      [&] {
        try {
          std::forward<Second>(second)();
        } catch (...) {
          second_error = std::current_exception();
        }
      });
  if (first_error) std::rethrow_exception(first_error);
  if (second_error) std::rethrow_exception(second_error);
}

/// Runs task(i) for i in [0, n) in parallel, one TBB task each, and then rethrows what the
/// lowest-numbered failing task threw. As with invoke_both, a failure cancels none of the others.
template <class Task>
void run_tasks(std::size_t n, const Task& task) {
  std::vector<std::exception_ptr> errors(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    try {
      task(i);
    } catch (...) {
      errors[i] = std::current_exception();
    }
  });
  for (const std::exception_ptr& error : errors)
    if (error) std::rethrow_exception(error);
}

}  // namespace genusmap::detail

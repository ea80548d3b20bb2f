#include "csr.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>

#include "reductions.h"

namespace genusmap::numeric {

void multiply(const Csr& a, std::span<const double> x, std::span<double> y) {
  for_rows(std::size_t(a.rows), [&](std::size_t i) { y[i] = a.row_dot(i, x); });
}

void multiply_add(const Csr& a, std::span<const double> x, std::span<double> y) {
  for_rows(std::size_t(a.rows), [&](std::size_t i) { y[i] += a.row_dot(i, x); });
}

void residual(const Csr& a, std::span<const double> x, std::span<const double> b, std::span<double> r) {
  for_rows(std::size_t(a.rows), [&](std::size_t i) { r[i] = b[i] - a.row_dot(i, x); });
}

Csr transpose(const Csr& a) {
  Csr t;
  t.rows = a.cols;
  t.cols = a.rows;
  t.offset.assign(std::size_t(t.rows) + 1, 0);
  for (int k = 0; k < a.nonzeros(); ++k) ++t.offset[a.column[k] + 1];
  prefix_sum(t.offset);
  t.column.resize(a.nonzeros());
  t.value.resize(a.nonzeros());
  ScratchArray<int> fill(t.offset.begin(), t.offset.end() - 1);
  for (int i = 0; i < a.rows; ++i)
    for (int k = a.offset[i]; k < a.offset[i + 1]; ++k) {
      const int slot = fill[a.column[k]]++;
      t.column[slot] = i;
      t.value[slot] = a.value[k];
    }
  return t;
}

Csr multiply(const Csr& a, const Csr& b, bool sorted) {
  struct Scratch {
    std::vector<int> mark;  // mark[j] == tag while the row of that tag is being formed
    std::vector<double> sum;
  };
  tbb::enumerable_thread_specific<Scratch> scratch([&] {
    return Scratch{std::vector<int>(b.cols, -1), std::vector<double>(b.cols)};
  });
  const std::size_t n = std::size_t(a.rows);
  Csr c;
  c.rows = a.rows;
  c.cols = b.cols;
  c.offset.resize(n + 1);
  c.offset[0] = 0;
  // Symbolic pass: the size of every row. Tags are the row indices.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      std::vector<int>& mark = scratch.local().mark;
                      for (std::size_t i = r.begin(); i != r.end(); ++i) {
                        int count = 0;
                        for (int k = a.offset[i]; k < a.offset[i + 1]; ++k)
                          for (int m = b.offset[a.column[k]]; m < b.offset[a.column[k] + 1]; ++m)
                            if (mark[b.column[m]] != int(i)) {
                              mark[b.column[m]] = int(i);
                              ++count;
                            }
                        c.offset[i + 1] = count;
                      }
                    });
  prefix_sum(c.offset);
  c.column.resize(c.nonzeros());
  c.value.resize(c.nonzeros());
  // Numeric pass. Its tags, -(i + 2), differ from the first pass's (>= 0) and from the initial -1.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      Scratch& s = scratch.local();
                      for (std::size_t i = r.begin(); i != r.end(); ++i) {
                        const int tag = -int(i) - 2;
                        int* cols = c.column.data() + c.offset[i];
                        int count = 0;
                        for (int k = a.offset[i]; k < a.offset[i + 1]; ++k) {
                          const double aik = a.value[k];
                          for (int m = b.offset[a.column[k]]; m < b.offset[a.column[k] + 1]; ++m) {
                            const int j = b.column[m];
                            if (s.mark[j] != tag) {
                              s.mark[j] = tag;
                              s.sum[j] = aik * b.value[m];
                              cols[count++] = j;
                            } else {
                              s.sum[j] += aik * b.value[m];
                            }
                          }
                        }
                        if (sorted) std::sort(cols, cols + count);
                        for (int k = 0; k < count; ++k) c.value[c.offset[i] + k] = s.sum[cols[k]];
                      }
                    });
  return c;
}

ScratchArray<double> diagonal_of(const Csr& a) {
  ScratchArray<double> d(a.rows);
  for_rows(std::size_t(a.rows), [&](std::size_t i) {
    d[i] = 0;
    for (int k = a.offset[i]; k < a.offset[i + 1]; ++k)
      if (a.column[k] == int(i)) d[i] = a.value[k];
  });
  return d;
}

}  // namespace genusmap::numeric

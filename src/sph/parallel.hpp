#pragma once
// Loops over particles shared between threads, either as a worksharing loop of the parallel
// region the caller is in (Simulation::step opens one region for most of a step, so that its
// phases pay one thread wake-up rather than one each) or, called outside any region, in a
// region of their own. Each index writes only its own outputs and no sum runs across indices,
// so how the indices are split between threads never changes a result: the split may follow
// the work (row lengths, or the time each thread took in the last step).

#include <omp.h>

#include <algorithm>
#include <cstddef>
#include <vector>

namespace caldera::sph {

/// Calls body(i) for every i in [begin, end), one contiguous block per thread (neighbouring
/// particles share cache lines; a block keeps them on one core from phase to phase). Inside a
/// parallel region every thread of it must call this; it ends in a barrier.
template <class Body>
void parallel_for(std::size_t begin, std::size_t end, int threads, Body&& body) {
  if (omp_in_parallel()) {
#pragma omp for schedule(static)
    for (std::size_t i = begin; i < end; ++i) body(i);
  } else {
#pragma omp parallel for num_threads(threads < 1 ? 1 : threads) schedule(static)
    for (std::size_t i = begin; i < end; ++i) body(i);
  }
}

/// As parallel_for, with blocks of about equal cost where the cost of rows [begin, i) is
/// cost(i), non-decreasing (a neighbour list's offsets, say).
template <class Cost, class Body>
void parallel_rows(std::size_t begin, std::size_t end, int threads, Cost&& cost, Body&& body) {
  const auto run = [&] {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const auto nt = static_cast<std::size_t>(omp_get_num_threads());
    const double c0 = cost(begin), total = cost(end) - c0;
    const auto boundary = [&](std::size_t k) {  // first row whose cost reaches k/nt of the total
      if (k == 0) return begin;
      if (k == nt) return end;
      std::size_t lo = begin, hi = end;
      const double target = c0 + total * static_cast<double>(k) / static_cast<double>(nt);
      while (lo < hi) {
        const std::size_t mid = lo + (hi - lo) / 2;
        if (cost(mid) < target) lo = mid + 1; else hi = mid;
      }
      return lo;
    };
    const std::size_t stop = boundary(t + 1);
    for (std::size_t i = boundary(t); i < stop; ++i) body(i);
  };
  if (omp_in_parallel()) {
    run();
#pragma omp barrier
  } else {
#pragma omp parallel num_threads(threads < 1 ? 1 : threads)
    run();
  }
}

/// Blocks that follow the measured work: each step every thread times its block, and the
/// boundaries move halfway towards those that would have given every thread the same time,
/// the work taken as uniform within each block. For loops whose cost per index moves slowly in
/// space and time (the plastic particles of a shear band).
class AdaptiveBlocks {
 public:
  /// Calls body(first, last) once per thread, inside the caller's parallel region (every
  /// thread calls it), for its block [first, last) of [0, n); it ends in a barrier, after
  /// which the boundaries are updated from the time each thread took. Where a step has several
  /// timed parts on the same blocks, all but the last pass `rebalance_after = false`: the
  /// boundaries then follow the time of all of them together.
  template <class Body>
  void run_ranges(std::size_t n, Body&& body, bool rebalance_after = true) {
    const std::size_t t = own_block(n);
    const double start = omp_get_wtime();
    body(bounds_[t], bounds_[t + 1]);
    pending_[t] += omp_get_wtime() - start;
#pragma omp barrier
    if (rebalance_after) {
#pragma omp single
      {
        seconds_.swap(pending_);
        std::fill(pending_.begin(), pending_.end(), 0.0);
        rebalance();
      }
    }
  }

  /// As run_ranges, untimed and leaving the boundaries as they are: for work that should stay
  /// with the threads that own the particles in run_ranges. Ends in a barrier.
  template <class Body>
  void run_ranges_untimed(std::size_t n, Body&& body) {
    const std::size_t t = own_block(n);
    body(bounds_[t], bounds_[t + 1]);
#pragma omp barrier
  }

 private:
  /// The calling thread's number, once the boundaries are set for n indices and this team.
  std::size_t own_block(std::size_t n) {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const auto nt = static_cast<std::size_t>(omp_get_num_threads());
#pragma omp single
    reset_if_needed(n, nt);
    return t;
  }

  void reset_if_needed(std::size_t n, std::size_t nt) {
    if (bounds_.size() == nt + 1 && bounds_.back() == n) return;
    bounds_.assign(nt + 1, 0);
    for (std::size_t k = 0; k <= nt; ++k) bounds_[k] = n * k / nt;
    seconds_.assign(nt, 0.0);
    pending_.assign(nt, 0.0);
  }

  void rebalance() {
    const std::size_t nt = seconds_.size();
    double total = 0.0;
    for (double s : seconds_) total += s;
    if (nt < 2 || !(total > 0.0)) return;
    // Walk the piecewise-uniform cost to the points where it reaches k/nt of the total.
    std::vector<std::size_t>& next = next_;  // kept, so that no step allocates in the region
    next = bounds_;
    std::size_t block = 0;
    double before = 0.0;  // cost of the blocks before `block`
    for (std::size_t k = 1; k < nt; ++k) {
      const double target = total * static_cast<double>(k) / static_cast<double>(nt);
      while (block + 1 < nt && before + seconds_[block] < target) before += seconds_[block++];
      const auto width = static_cast<double>(bounds_[block + 1] - bounds_[block]);
      const double share = seconds_[block] > 0.0 ? (target - before) / seconds_[block] : 0.5;
      const double ideal = static_cast<double>(bounds_[block]) + std::clamp(share, 0.0, 1.0) * width;
      next[k] = static_cast<std::size_t>(0.5 * (static_cast<double>(bounds_[k]) + ideal));
    }
    for (std::size_t k = 1; k < nt; ++k) next[k] = std::clamp(next[k], next[k - 1], next[nt]);
    bounds_.swap(next);
  }

  std::vector<std::size_t> bounds_, next_;
  std::vector<double> seconds_, pending_;  ///< the last step's times; this step's so far
};

/// Runs fn once: inside a parallel region on one of its threads, the others waiting at the end.
template <class Fn>
void serially(Fn&& fn) {
  if (omp_in_parallel()) {
#pragma omp single
    fn();
  } else {
    fn();
  }
}

}  // namespace caldera::sph

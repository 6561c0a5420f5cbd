// sum_tree.h - sums of a fixed table's rows over subsets given as bit sets, by a tree of partial sums.
//
// The bake's projection of one vertex is the sum of the table rows of its visible samples (bake.cpp, step 1):
// a set of rows, different for every vertex, out of one fixed table of n rows. Summed row by row that costs
// one row per member (or per non-member, summed off the total, whichever is fewer). But in the order in which
// the bake stores its samples (the Morton order of their points in the unit square) visibility is coherent:
// the visible and the occluded samples come in runs, because neighbouring points of the square are
// neighbouring directions and occluders are solid. So the tree stores, beside the rows, the partial sums of
// every aligned block of 2^l consecutive rows (a complete binary tree over the rows, 2n - 1 nodes in all),
// and a set is summed as its cover by maximal blocks: a run of length r costs at most 2 log2(r) nodes
// instead of r rows. Measured on the bundled scenes (the bake's mean per vertex): 8.5-25 nodes at 256
// samples instead of 27-62 rows, 20-63 at 1024 instead of 107-248.
//
// The cover. Node (l, q) covers rows [q 2^l, (q + 1) 2^l); only nodes wholly inside [0, n) exist, so any n
// works (the rows past the last power-of-two block are covered by smaller blocks). A node is used when all
// its rows are in the set and its parent's are not, i.e. when it is full and its sibling is not (the parent
// is full exactly when both children are). The cover is computed on bit sets level by level: level l + 1's
// full bits are the ANDs of level l's adjacent pairs.
//
// Which side. When more than half the rows are in the set, the tree sums the complement's cover and
// subtracts it from the total. The two covers are about the same size, since they share their boundary;
// choosing by the count of members is within 1-3% of choosing the smaller cover (measured on the bundled
// scenes) and needs only one cover. The empty set gives exact zeros and the full set exactly total(). The sum is a pure function of the set: the nodes are read level by level, in
// row order within a level, so the result is bit-identical wherever and however often it is computed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace prt {

class SumTree {
 public:
  SumTree() = default;
  // The tree of `n` rows of `width` doubles, rows[k * width + i]; n >= 1, width >= 1. The rows are taken
  // over as level 0 (no copy); the levels above take n/2 + n/4 + ... (integer halves) < n more rows.
  SumTree(std::vector<double> rows, size_t n, int width);

  // uint64_t words of a set: bit (k & 63) of word k >> 6 is row k.
  size_t words() const { return (n_ + 63) / 64; }
  // The sum of all rows, in row order.
  const double* total() const { return total_.data(); }
  // Node (level, q)'s sum: rows [q 2^level, (q + 1) 2^level). For tests.
  const double* node(int level, size_t q) const { return levelRows(level) + q * size_t(width_); }
  int levels() const { return int(offset_.size()) - 1; }

  // Per-thread working storage for sum(), reused from call to call.
  struct Work {
    std::vector<uint64_t> full;
  };
  // acc[0 .. width) = the sum of the rows whose bit is set in set[0 .. words()); bits at k >= n are ignored.
  // Returns the number of nodes read.
  size_t sum(const uint64_t* set, double* acc, Work& work) const;

 private:
  size_t n_ = 0;
  int width_ = 0;
  const double* levelRows(int level) const {
    return level == 0 ? rows_.data() : upper_.data() + (offset_[size_t(level)] - n_) * size_t(width_);
  }
  std::vector<size_t> offset_;  // first node of each level (counting level 0's n rows), the node count at the end
  std::vector<double> rows_;    // level 0: [row][column]
  std::vector<double> upper_;   // levels 1, 2, ...: [node][column]
  std::vector<double> total_;
};

}  // namespace prt

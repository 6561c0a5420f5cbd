// SumTree (sum_tree.h): the cover of a set by tree nodes against plain row-by-row sums.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "prt/math/sum_tree.h"

using namespace prt;

namespace {

std::vector<double> randomRows(size_t n, int width, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> rows(n * size_t(width));
  for (double& x : rows) x = u(rng);
  return rows;
}

std::vector<uint64_t> bitsOf(const std::vector<bool>& in) {
  std::vector<uint64_t> bits((in.size() + 63) / 64, 0);
  for (size_t k = 0; k < in.size(); ++k)
    if (in[k]) bits[k / 64] |= 1ull << (k % 64);
  return bits;
}

// Runs of random length (1 .. maxRun) alternating in and out, as visibility in the bake's sample order is.
std::vector<bool> runs(size_t n, size_t maxRun, bool first, std::mt19937& rng) {
  std::vector<bool> in(n);
  bool on = first;
  for (size_t k = 0; k < n;) {
    const size_t len = 1 + rng() % maxRun;
    for (size_t j = 0; j < len && k < n; ++j) in[k++] = on;
    on = !on;
  }
  return in;
}

}  // namespace

TEST(SumTree, NodesArePartialSumsOfAlignedBlocks) {
  for (size_t n : {1u, 2u, 5u, 64u, 100u, 256u}) {
    const int width = 3;
    const std::vector<double> rows = randomRows(n, width, 7);
    const SumTree tree(rows, n, width);
    size_t levels = 0;
    for (size_t c = n; c >= 1; c /= 2) ++levels;
    ASSERT_EQ(size_t(tree.levels()), levels) << n;
    for (int l = 0; l < tree.levels(); ++l)
      for (size_t q = 0; q < (n >> l); ++q)
        for (int i = 0; i < width; ++i) {
          double s = 0.0;
          for (size_t k = q << l; k < (q + 1) << l; ++k) s += rows[k * width + size_t(i)];
          EXPECT_NEAR(tree.node(l, q)[i], s, 1e-12) << n << " level " << l << " node " << q;
        }
    // The total is the plain sum in row order, bit for bit.
    for (int i = 0; i < width; ++i) {
      double s = 0.0;
      for (size_t k = 0; k < n; ++k) s += rows[k * width + size_t(i)];
      EXPECT_EQ(tree.total()[i], s);
    }
  }
}

TEST(SumTree, SumsEqualRowByRowSums) {
  std::mt19937 rng(11);
  for (size_t n : {1u, 2u, 3u, 63u, 64u, 65u, 100u, 256u, 300u, 1024u, 4096u})
    for (int width : {1, 4, 9, 16, 25, 36, 64}) {
      const std::vector<double> rows = randomRows(n, width, uint32_t(n * 100 + size_t(width)));
      const SumTree tree(rows, n, width);
      SumTree::Work work;
      for (int trial = 0; trial < 12; ++trial) {
        // Independent bits (the worst case for the cover), then runs, each mostly in or mostly out.
        std::vector<bool> in(n);
        if (trial < 4) {
          const double p = 0.15 + 0.25 * trial;
          for (size_t k = 0; k < n; ++k) in[k] = std::uniform_real_distribution<double>(0, 1)(rng) < p;
        } else {
          in = runs(n, size_t(1) << (trial - 2), trial % 2 == 0, rng);
        }
        size_t members = 0;
        for (bool b : in) members += b;
        std::vector<uint64_t> bits = bitsOf(in);
        std::vector<double> acc(size_t(width), 1e300);
        const size_t used = tree.sum(bits.data(), acc.data(), work);
        // Never more nodes than rows a row-by-row sum of the smaller side would read.
        EXPECT_LE(used, std::min(members, n - members)) << n << " " << width << " trial " << trial;
        for (int i = 0; i < width; ++i) {
          double s = 0.0;
          for (size_t k = 0; k < n; ++k)
            if (in[k]) s += rows[k * size_t(width) + size_t(i)];
          ASSERT_NEAR(acc[size_t(i)], s, 1e-13 * double(n)) << n << " " << width << " trial " << trial << " i " << i;
        }
        // Bits past n are ignored, and the same set sums to the same bits (a fresh Work too).
        if (n % 64) bits.back() |= ~0ull << (n % 64);
        std::vector<double> again(acc.size());
        SumTree::Work fresh;
        EXPECT_EQ(tree.sum(bits.data(), again.data(), fresh), used);
        EXPECT_EQ(again, acc);
      }
    }
}

TEST(SumTree, EmptySetIsExactlyZeroAndFullSetExactlyTheTotal) {
  for (size_t n : {1u, 7u, 64u, 256u, 1000u}) {
    const int width = 9;
    const SumTree tree(randomRows(n, width, 3), n, width);
    SumTree::Work work;
    std::vector<uint64_t> none(tree.words(), 0), all(tree.words(), ~0ull);
    std::vector<double> acc(width, 1.0);
    EXPECT_EQ(tree.sum(none.data(), acc.data(), work), 0u);
    for (double v : acc) EXPECT_EQ(v, 0.0);
    EXPECT_EQ(tree.sum(all.data(), acc.data(), work), 0u);  // the total less an empty complement
    for (int i = 0; i < width; ++i) EXPECT_EQ(acc[size_t(i)], tree.total()[i]);
  }
}

TEST(SumTree, ARunCostsAtMostTwoNodesPerLevel) {
  const size_t n = 1024;
  const SumTree tree(randomRows(n, 1, 5), n, 1);
  SumTree::Work work;
  // An aligned block is one node; any run of length r at most 2 log2(r) + 2.
  for (size_t l = 0; (size_t(4) << l) <= n; ++l) {
    std::vector<bool> in(n);
    for (size_t k = size_t(3) << l; k < (size_t(4) << l); ++k) in[k] = true;
    std::vector<double> acc(1);
    const std::vector<uint64_t> bits = bitsOf(in);
    EXPECT_EQ(tree.sum(bits.data(), acc.data(), work), 1u) << l;
  }
  std::mt19937 rng(2);
  for (int trial = 0; trial < 200; ++trial) {
    const size_t a = rng() % n, r = 1 + rng() % (n / 2 - 1);
    std::vector<bool> in(n);
    for (size_t k = a; k < std::min(n, a + r); ++k) in[k] = true;
    const size_t len = std::min(n, a + r) - a;
    std::vector<double> acc(1);
    const std::vector<uint64_t> bits = bitsOf(in);
    EXPECT_LE(double(tree.sum(bits.data(), acc.data(), work)), 2.0 * std::log2(double(len)) + 2.0) << a << " " << r;
  }
}

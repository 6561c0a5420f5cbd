#include "prt/math/sum_tree.h"

#include <algorithm>
#include <cassert>

namespace prt {

namespace {

constexpr uint64_t kEven = 0x5555555555555555ull;  // bits 0, 2, 4, ...

// Bits 0, 2, ..., 62 of x moved to bits 0 .. 31 (the odd bits dropped).
uint64_t evenBits(uint64_t x) {
  x &= kEven;
  x = (x | (x >> 1)) & 0x3333333333333333ull;
  x = (x | (x >> 2)) & 0x0f0f0f0f0f0f0f0full;
  x = (x | (x >> 4)) & 0x00ff00ff00ff00ffull;
  x = (x | (x >> 8)) & 0x0000ffff0000ffffull;
  x = (x | (x >> 16)) & 0x00000000ffffffffull;
  return x;
}

// Bit q of the result is bit q ^ 1 of x: each node's sibling (pairs never straddle a word).
uint64_t siblings(uint64_t x) { return ((x >> 1) & kEven) | ((x & kEven) << 1); }

size_t levelWords(size_t n, int level) { return ((n >> level) + 63) / 64; }

// acc[0 .. width) += (Subtract: -=) the nodes of the cover: at each level, the full nodes whose sibling is
// not full, in node order. full holds the levels' bit sets one after another. NC > 0 is width known at
// compile time, so the sums stay in registers (bands <= 5); NC = 0 is the general loop. Returns the number of
// nodes read.
template <int NC, bool Subtract>
size_t sumCover(const double* const* levelRows, size_t n, int width, const uint64_t* full, int levels, double* acc) {
  constexpr int kStatic = NC > 0 ? NC : 1;
  double s[kStatic];
  if constexpr (NC > 0) {
    assert(width == NC);
    for (int i = 0; i < NC; ++i) s[i] = acc[i];
  }
  size_t used = 0;
  for (int l = 0; l < levels; ++l) {
    const size_t words = levelWords(n, l);
    const double* level = levelRows[l];
    for (size_t w = 0; w < words; ++w) {
      uint64_t m = full[w] & ~siblings(full[w]);
      while (m) {
        const size_t q = w * 64 + size_t(__builtin_ctzll(m));
        m &= m - 1;
        ++used;
        if constexpr (NC > 0) {
          const double* row = level + q * NC;
#pragma GCC unroll 32
          for (int i = 0; i < NC; ++i) s[i] = Subtract ? s[i] - row[i] : s[i] + row[i];
        } else {
          const double* row = level + q * size_t(width);
          for (int i = 0; i < width; ++i) acc[i] = Subtract ? acc[i] - row[i] : acc[i] + row[i];
        }
      }
    }
    full += words;
  }
  if constexpr (NC > 0)
    for (int i = 0; i < NC; ++i) acc[i] = s[i];
  return used;
}

template <bool Subtract>
size_t sumCover(const double* const* levelRows, size_t n, int width, const uint64_t* full, int levels, double* acc) {
  switch (width) {
    case 1:
      return sumCover<1, Subtract>(levelRows, n, width, full, levels, acc);
    case 4:
      return sumCover<4, Subtract>(levelRows, n, width, full, levels, acc);
    case 9:
      return sumCover<9, Subtract>(levelRows, n, width, full, levels, acc);
    case 16:
      return sumCover<16, Subtract>(levelRows, n, width, full, levels, acc);
    case 25:
      return sumCover<25, Subtract>(levelRows, n, width, full, levels, acc);
    default:
      return sumCover<0, Subtract>(levelRows, n, width, full, levels, acc);
  }
}

}  // namespace

SumTree::SumTree(std::vector<double> rows, size_t n, int width) : n_(n), width_(width) {
  assert(n >= 1 && width >= 1 && rows.size() == n * size_t(width));
  const size_t wd = size_t(width);
  total_.assign(wd, 0.0);
  for (size_t k = 0; k < n; ++k)
    for (size_t i = 0; i < wd; ++i) total_[i] += rows[k * wd + i];
  rows_ = std::move(rows);
  size_t count = n;
  offset_.push_back(0);
  for (size_t c = n; c >= 2; c /= 2) {
    offset_.push_back(count);
    count += c / 2;
  }
  offset_.push_back(count);
  upper_.resize((count - n) * wd);
  for (int l = 1; l + 1 < int(offset_.size()); ++l) {
    const double* below = levelRows(l - 1);
    double* level = upper_.data() + (offset_[size_t(l)] - n) * wd;
    for (size_t q = 0; q < (n >> l); ++q)
      for (size_t i = 0; i < wd; ++i) level[q * wd + i] = below[2 * q * wd + i] + below[(2 * q + 1) * wd + i];
  }
}

size_t SumTree::sum(const uint64_t* set, double* acc, Work& work) const {
  const size_t words = this->words();
  const uint64_t last = (n_ % 64) ? (1ull << (n_ % 64)) - 1 : ~0ull;  // the valid bits of the last word
  size_t members = 0;
  for (size_t w = 0; w < words; ++w) members += size_t(__builtin_popcountll(set[w] & (w + 1 == words ? last : ~0ull)));
  const bool complement = 2 * members > n_;

  // The full bits of every level (level 0: the side summed), until a level has none.
  const int maxLevels = levels();
  work.full.resize(offset_.back() / 64 + size_t(maxLevels) + 1);
  uint64_t* f = work.full.data();
  for (size_t w = 0; w < words; ++w) f[w] = (complement ? ~set[w] : set[w]) & (w + 1 == words ? last : ~0ull);
  int levels = 1;
  for (uint64_t* below = f; levels < maxLevels; ++levels) {
    const size_t wb = levelWords(n_, levels - 1), wa = levelWords(n_, levels);
    uint64_t* above = below + wb;
    uint64_t any = 0;
    for (size_t j = 0; j < wa; ++j) {
      const uint64_t lo = below[2 * j], hi = 2 * j + 1 < wb ? below[2 * j + 1] : 0;
      above[j] = evenBits(lo & (lo >> 1)) | (evenBits(hi & (hi >> 1)) << 32);
      any |= above[j];
    }
    if (!any) break;  // and so are all levels above
    below = above;
  }

  const size_t wd = size_t(width_);
  if (complement)
    std::copy(total_.begin(), total_.end(), acc);
  else
    std::fill(acc, acc + wd, 0.0);
  const double* bases[64];  // each level's rows (at most 64 levels: n < 2^64)
  for (int l = 0; l < levels; ++l) bases[l] = levelRows(l);
  return complement ? sumCover<true>(bases, n_, width_, f, levels, acc) : sumCover<false>(bases, n_, width_, f, levels, acc);
}

}  // namespace prt

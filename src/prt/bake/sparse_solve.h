// sparse_solve.h - the symmetric positive definite sparse systems of the least-squares fits (vertex_fit.h,
// lightmap.h), solved with Eigen's simplicial LDL^T. sparse_solve.cpp is the only file that includes Eigen.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace prt {

// One entry of the matrix; entries at the same (row, col) are summed. Give both (i, j) and (j, i).
struct SparseEntry {
  uint32_t row, col;
  double value;
};

// Solves A X = R for `columns` right-hand sides: A is n x n from entries (symmetric positive definite), R and X
// are [row][column] (n x columns). Returns false when the factorisation fails (A not positive definite).
bool solveSparseSpd(size_t n, const std::vector<SparseEntry>& entries, int columns, const std::vector<double>& rhs, std::vector<double>* x);

}  // namespace prt

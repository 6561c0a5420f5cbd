// sparse_solve.cpp - see sparse_solve.h. The only translation unit that includes Eigen.
#include "prt/bake/sparse_solve.h"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

namespace prt {

bool solveSparseSpd(size_t n, const std::vector<SparseEntry>& entries, int columns, const std::vector<double>& rhs,
                    std::vector<double>* x) {
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(entries.size());
  for (const SparseEntry& e : entries) t.emplace_back(Eigen::Index(e.row), Eigen::Index(e.col), e.value);
  Eigen::SparseMatrix<double> a{Eigen::Index(n), Eigen::Index(n)};
  a.setFromTriplets(t.begin(), t.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(a);
  if (solver.info() != Eigen::Success) return false;
  const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> r(rhs.data(), Eigen::Index(n),
                                                                                                   Eigen::Index(columns));
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> solved = solver.solve(Eigen::MatrixXd(r));
  if (solver.info() != Eigen::Success) return false;
  x->assign(solved.data(), solved.data() + n * size_t(columns));
  return true;
}

}  // namespace prt

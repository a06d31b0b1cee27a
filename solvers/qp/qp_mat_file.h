#pragma once

/// @file
/// Reading a QP from a MATLAB v5/v7.3 `.mat` file in the layout of the Maros–Meszaros
/// and MPC benchmark sets (data/README.md).

#include <filesystem>

#include "ampc/solvers/qp/qp_problem.h"

namespace ampc {

/// Reads the QP stored in `path`: fields `P` (n × n, both triangles), `q` (n), `r`
/// (scalar), `A` (m × n), `l`, `u` (m), and optionally `n`, `m` (scalars, checked
/// against the sizes). Matrices may be stored sparse or dense, vectors as rows or
/// columns, any real numeric class; a missing `r` is 0. Bounds with |v| ≥ 1e20 are
/// kept as they are (they mean "no bound", see kQpInfinity). P and A are returned
/// sparse; the problem is named after the file's stem.
/// @throws InputError naming the file, the field and the problem (missing or complex
///         field, wrong class or size, file unreadable).
QpProblem ReadQpMatFile(const std::filesystem::path& path);

/// Writes `problem` to `path` in the same layout (MATLAB v5, uncompressed): `P` and `A`
/// sparse (P with both triangles, exact zeros dropped), `q`, `l`, `u` as columns, `r`,
/// `n`, `m` as double scalars; bounds with |v| ≥ kQpInfinity (also ±∞) as ±1e20. The file
/// is written beside `path` under a temporary name and renamed into place, so a failed
/// write never leaves a partial file. ReadQpMatFile reads it back exactly.
/// @throws std::runtime_error naming the file when it cannot be written.
void WriteQpMatFile(const std::filesystem::path& path, const QpProblem& problem);

}  // namespace ampc

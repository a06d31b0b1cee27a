#include "ampc/solvers/qp_mat_file.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <matio.h>

#include "ampc/common/input_error.h"

namespace ampc {

namespace {

// matio reports corrupt files through its logger; the reader reports them itself.
void QuietMatioLog(int /*level*/, char* /*message*/) {}

struct MatCloser {
  void operator()(mat_t* mat) const { Mat_Close(mat); }
};
struct VarFreer {
  void operator()(matvar_t* var) const { Mat_VarFree(var); }
};
using MatPtr = std::unique_ptr<mat_t, MatCloser>;
using VarPtr = std::unique_ptr<matvar_t, VarFreer>;

class Reader {
 public:
  explicit Reader(const std::filesystem::path& path) : file_(path.string()) {
    static const bool log_init = [] {
      Mat_LogInitFunc("ampc", &QuietMatioLog);
      return true;
    }();
    (void)log_init;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) {
      throw InputError(file_, "", "no such file");
    }
    const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
    // What the header of one array may claim: no more elements than the file could
    // hold once decompressed (zlib expands at most ~1032:1), and at most 2^28 (2 GiB of
    // doubles), so a hostile size is refused before anything is allocated for it.
    max_elements_ =
        std::min<std::uintmax_t>(std::uintmax_t{1} << 28, (ec ? 0 : bytes) * 1100 + 1024);
    if (!ec && bytes == 0) throw InputError(file_, "", "is empty");
    mat_.reset(Mat_Open(file_.c_str(), MAT_ACC_RDONLY));
    if (!mat_) throw InputError(file_, "", "not a readable MATLAB .mat file");
  }

  // The variable `name`, or nullptr when absent. Its header is read and checked
  // first (rank, class, the sizes it claims), then its data.
  VarPtr Read(const char* name, bool required) const {
    VarPtr info(Mat_VarReadInfo(mat_.get(), name));
    if (!info) {
      if (!required) return nullptr;
      Mat_Rewind(mat_.get());
      const VarPtr any(Mat_VarReadNextInfo(mat_.get()));
      throw InputError(file_, name,
                       any ? "missing field"
                           : "missing field: the file holds no readable variable "
                             "(truncated, or not a QP file)");
    }
    CheckHeader(*info, name);
    info.reset();
    VarPtr var(Mat_VarRead(mat_.get(), name));
    if (!var) throw InputError(file_, name, "cannot be read (corrupt or truncated data)");
    CheckHeader(*var, name);
    Check(*var, name);
    return var;
  }

  // A real matrix, dense or sparse, as sparse (rows × cols checked by the caller).
  SparseMatrixd Matrix(const matvar_t& var, const char* name) const {
    const Eigen::Index rows = static_cast<Eigen::Index>(var.dims[0]);
    const Eigen::Index cols = static_cast<Eigen::Index>(var.dims[1]);
    if (var.class_type == MAT_C_SPARSE) {
      const auto* sp = static_cast<const mat_sparse_t*>(var.data);
      if (sp == nullptr || sp->jc == nullptr ||
          sp->njc != static_cast<mat_uint32_t>(cols + 1)) {
        if (sp != nullptr && sp->jc == nullptr && sp->ndata == 0 && rows * cols >= 0) {
          return SparseMatrixd(rows, cols);
        }
        throw InputError(file_, name, "corrupt sparse matrix (column pointers)");
      }
      const mat_uint32_t nnz = sp->jc[cols];
      if (nnz > sp->nir || nnz > sp->ndata) {
        throw InputError(file_, name, "corrupt sparse matrix (more entries than stored)");
      }
      const std::vector<double> values =
          Convert(sp->data, var.data_type, sp->ndata, name);
      std::vector<Eigen::Triplet<double>> triplets;
      triplets.reserve(nnz);
      for (Eigen::Index j = 0; j < cols; ++j) {
        if (sp->jc[j] > sp->jc[j + 1]) {
          throw InputError(file_, name,
                           "corrupt sparse matrix (decreasing column pointer)");
        }
        for (mat_uint32_t k = sp->jc[j]; k < sp->jc[j + 1]; ++k) {
          if (static_cast<Eigen::Index>(sp->ir[k]) >= rows) {
            throw InputError(file_, name,
                             "corrupt sparse matrix (row index out of range)");
          }
          triplets.emplace_back(static_cast<int>(sp->ir[k]), static_cast<int>(j),
                                values[k]);
        }
      }
      SparseMatrixd m(rows, cols);
      m.setFromTriplets(triplets.begin(), triplets.end());
      m.makeCompressed();
      return m;
    }
    const std::vector<double> values =
        ConvertDense(var, static_cast<size_t>(rows * cols), name);
    const Eigen::Map<const Eigen::MatrixXd> dense(values.data(), rows, cols);
    SparseMatrixd m = dense.sparseView(0.0, 0.0);
    m.makeCompressed();
    return m;
  }

  // A real vector stored as a 1 × k or k × 1 (or empty) array, dense or sparse.
  Eigen::VectorXd Vector(const matvar_t& var, const char* name) const {
    const size_t rows = var.dims[0];
    const size_t cols = var.dims[1];
    if (rows != 1 && cols != 1 && rows * cols != 0) {
      std::ostringstream s;
      s << "expected a vector, found a " << rows << "×" << cols << " matrix";
      throw InputError(file_, name, s.str());
    }
    if (var.class_type == MAT_C_SPARSE) {
      const SparseMatrixd m = Matrix(var, name);
      return Eigen::VectorXd(Eigen::MatrixXd(m).reshaped());
    }
    const std::vector<double> values = ConvertDense(var, rows * cols, name);
    return Eigen::Map<const Eigen::VectorXd>(values.data(),
                                             static_cast<Eigen::Index>(values.size()));
  }

  double Scalar(const matvar_t& var, const char* name) const {
    const Eigen::VectorXd v = Vector(var, name);
    if (v.size() != 1) {
      throw InputError(
          file_, name,
          "expected a scalar, found " + std::to_string(v.size()) + " values");
    }
    return v(0);
  }

  const std::string& file() const { return file_; }

 private:
  // What a header claims, before its data is read: a 2-D array whose sizes fit the
  // index type and, dense, hold no more elements than max_elements_.
  void CheckHeader(const matvar_t& var, const char* name) const {
    if (var.rank != 2 || var.dims == nullptr) {
      throw InputError(file_, name,
                       "expected a 2-D array, found rank " + std::to_string(var.rank));
    }
    constexpr std::uintmax_t kMaxDim = 0x7fffffff;  // Eigen's sparse index is an int
    const std::uintmax_t rows = var.dims[0], cols = var.dims[1];
    if (rows > kMaxDim || cols > kMaxDim) {
      throw InputError(file_, name,
                       "claims " + std::to_string(rows) + "×" + std::to_string(cols) +
                           ", more than 2^31 − 1 rows or columns");
    }
    // A sparse matrix stores a pointer per column; a sparse vector is made dense
    // (Vector), so its length is bounded as well.
    const bool vector = rows <= 1 || cols <= 1;
    const bool sparse = var.class_type == MAT_C_SPARSE;
    if ((!sparse || vector ? rows * cols : cols) > max_elements_) {
      throw InputError(file_, name,
                       "claims " + std::to_string(rows) + "×" + std::to_string(cols) +
                           " elements, more than the file can hold (" +
                           std::to_string(max_elements_) + ")");
    }
  }

  // The dense data of `var` (count elements of its class), checked against what matio
  // allocated.
  std::vector<double> ConvertDense(const matvar_t& var, size_t count,
                                   const char* name) const {
    const matio_types type = DataTypeOfClass(var, name);
    const size_t size = Mat_SizeOf(type);
    if (size == 0 || var.nbytes / size < count) {
      throw InputError(file_, name, "holds less data than its size claims");
    }
    return Convert(var.data, type, count, name);
  }

  void Check(const matvar_t& var, const char* name) const {
    if (var.isComplex) throw InputError(file_, name, "complex values are not supported");
    switch (var.class_type) {
      case MAT_C_SPARSE:
      case MAT_C_DOUBLE:
      case MAT_C_SINGLE:
      case MAT_C_INT8:
      case MAT_C_UINT8:
      case MAT_C_INT16:
      case MAT_C_UINT16:
      case MAT_C_INT32:
      case MAT_C_UINT32:
      case MAT_C_INT64:
      case MAT_C_UINT64:
        break;
      default:
        throw InputError(file_, name,
                         "expected a numeric array, found MATLAB class " +
                             std::to_string(static_cast<int>(var.class_type)) +
                             " (cell, struct, char, ...)");
    }
    if (var.class_type != MAT_C_SPARSE && var.dims[0] * var.dims[1] > 0 &&
        var.data == nullptr) {
      throw InputError(file_, name, "array has no data");
    }
  }

  // The element type matio stores a dense array of `var`'s class in after Mat_VarRead.
  matio_types DataTypeOfClass(const matvar_t& var, const char* name) const {
    switch (var.class_type) {
      case MAT_C_DOUBLE:
        return MAT_T_DOUBLE;
      case MAT_C_SINGLE:
        return MAT_T_SINGLE;
      case MAT_C_INT8:
        return MAT_T_INT8;
      case MAT_C_UINT8:
        return MAT_T_UINT8;
      case MAT_C_INT16:
        return MAT_T_INT16;
      case MAT_C_UINT16:
        return MAT_T_UINT16;
      case MAT_C_INT32:
        return MAT_T_INT32;
      case MAT_C_UINT32:
        return MAT_T_UINT32;
      case MAT_C_INT64:
        return MAT_T_INT64;
      case MAT_C_UINT64:
        return MAT_T_UINT64;
      default:
        throw InputError(file_, name, "unsupported MATLAB class");
    }
  }

  std::vector<double> Convert(const void* data, matio_types type, size_t count,
                              const char* name) const {
    std::vector<double> out(count);
    if (count == 0) return out;
    if (data == nullptr) throw InputError(file_, name, "array has no data");
    const auto copy = [&](auto tag) {
      using T = decltype(tag);
      const T* p = static_cast<const T*>(data);
      for (size_t i = 0; i < count; ++i) out[i] = static_cast<double>(p[i]);
    };
    switch (type) {
      case MAT_T_DOUBLE:
        copy(double{});
        break;
      case MAT_T_SINGLE:
        copy(float{});
        break;
      case MAT_T_INT8:
        copy(std::int8_t{});
        break;
      case MAT_T_UINT8:
        copy(std::uint8_t{});
        break;
      case MAT_T_INT16:
        copy(std::int16_t{});
        break;
      case MAT_T_UINT16:
        copy(std::uint16_t{});
        break;
      case MAT_T_INT32:
        copy(std::int32_t{});
        break;
      case MAT_T_UINT32:
        copy(std::uint32_t{});
        break;
      case MAT_T_INT64:
        copy(std::int64_t{});
        break;
      case MAT_T_UINT64:
        copy(std::uint64_t{});
        break;
      default:
        throw InputError(
            file_, name,
            "unsupported element type " + std::to_string(static_cast<int>(type)));
    }
    return out;
  }

  std::string file_;
  std::uintmax_t max_elements_ = 0;
  MatPtr mat_;
};

std::string SizeText(Eigen::Index rows, Eigen::Index cols) {
  std::ostringstream s;
  s << rows << "×" << cols;
  return s.str();
}

}  // namespace

QpProblem ReadQpMatFile(const std::filesystem::path& path) {
  const Reader reader(path);
  const std::string& file = reader.file();
  QpProblem p;
  p.name = path.stem().string();

  const VarPtr q = reader.Read("q", true);
  p.q = reader.Vector(*q, "q");
  const Eigen::Index n = p.q.size();

  const VarPtr P = reader.Read("P", true);
  SparseMatrixd Pm = reader.Matrix(*P, "P");
  if (Pm.rows() != n || Pm.cols() != n) {
    throw InputError(file, "P",
                     "is " + SizeText(Pm.rows(), Pm.cols()) + ", expected " +
                         SizeText(n, n) + " (from q)");
  }
  p.P = std::move(Pm);

  const VarPtr l = reader.Read("l", true);
  p.l = reader.Vector(*l, "l");
  const Eigen::Index m = p.l.size();
  const VarPtr u = reader.Read("u", true);
  p.u = reader.Vector(*u, "u");
  if (p.u.size() != m) {
    throw InputError(file, "u",
                     "has " + std::to_string(p.u.size()) + " entries, expected " +
                         std::to_string(m) + " (the size of l)");
  }

  const VarPtr A = reader.Read("A", m > 0);
  SparseMatrixd Am = A ? reader.Matrix(*A, "A") : SparseMatrixd(0, n);
  if (m == 0 && Am.rows() == 0) Am.resize(0, n);
  if (Am.rows() != m || Am.cols() != n) {
    throw InputError(file, "A",
                     "is " + SizeText(Am.rows(), Am.cols()) + ", expected " +
                         SizeText(m, n) + " (from l and q)");
  }
  p.A = std::move(Am);

  if (const VarPtr r = reader.Read("r", false)) p.r = reader.Scalar(*r, "r");
  if (const VarPtr nv = reader.Read("n", false)) {
    const double value = reader.Scalar(*nv, "n");
    if (value != static_cast<double>(n)) {
      throw InputError(
          file, "n",
          "is " + std::to_string(value) + " but q has " + std::to_string(n) + " entries");
    }
  }
  if (const VarPtr mv = reader.Read("m", false)) {
    const double value = reader.Scalar(*mv, "m");
    if (value != static_cast<double>(m)) {
      throw InputError(
          file, "m",
          "is " + std::to_string(value) + " but l has " + std::to_string(m) + " entries");
    }
  }

  const auto finite_check = [&](const Eigen::VectorXd& v, const char* name,
                                bool allow_inf) {
    for (Eigen::Index i = 0; i < v.size(); ++i) {
      if (std::isnan(v(i)) || (!allow_inf && !std::isfinite(v(i)))) {
        throw InputError(file, name,
                         "entry " + std::to_string(i) + " is NaN or infinite");
      }
    }
  };
  finite_check(p.q, "q", false);
  finite_check(p.l, "l", true);
  finite_check(p.u, "u", true);
  if (!p.P.AllFinite()) throw InputError(file, "P", "has a NaN or infinite entry");
  if (!p.A.AllFinite()) throw InputError(file, "A", "has a NaN or infinite entry");
  if (!std::isfinite(p.r)) throw InputError(file, "r", "is NaN or infinite");
  for (Eigen::Index i = 0; i < m; ++i) {
    if (p.l(i) > p.u(i)) {
      throw InputError(file, "l",
                       "l > u at row " + std::to_string(i) + " (" +
                           std::to_string(p.l(i)) + " > " + std::to_string(p.u(i)) + ")");
    }
  }
  return p;
}

}  // namespace ampc

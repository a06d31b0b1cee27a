#include "ampc/solvers/qp/qp_mat_file.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <matio.h>
#include <zlib.h>

#include "ampc/common/input_error.h"
#include "ampc/common/input_file.h"

namespace ampc {

namespace {

// --- What a MATLAB v5 file claims, checked before matio reads it ---------------------
//
// matio trusts the sizes in a file's tags: a variable name, a dimension list or a
// sparse index array that claims a gigabyte is allocated before the read finds the file
// shorter (found by fuzz/qp_mat_fuzzer). So every tag of every top-level variable is
// checked against the bytes that hold it first, compressed variables inflated (with a
// bound) to check theirs. Cells, structs and objects, which matio reads recursively and
// a QP file never holds, are refused. v7.3 files (HDF5) are left to matio.

constexpr std::uint32_t kMiMatrix = 14;
constexpr std::uint32_t kMiCompressed = 15;

class Mat5Check {
 public:
  Mat5Check(const std::string& file, bool swap) : file_(file), swap_(swap) {}

  // The top-level elements of `data` (the file after its 128-byte header).
  void TopLevel(const std::uint8_t* data, std::size_t size) const {
    std::size_t p = 0;
    while (p + 8 <= size) {
      // matio reads a top-level tag as (type, size) always, never as a small element.
      const std::uint32_t type = U32(data + p), nbytes = U32(data + p + 4);
      if (nbytes > size - p - 8) {
        Fail("a variable at byte " + std::to_string(128 + p) + " claims " +
             std::to_string(nbytes) + " bytes, more than the file holds (truncated?)");
      }
      if (type == kMiMatrix) Matrix(data + p + 8, nbytes);
      if (type == kMiCompressed) Compressed(data + p + 8, nbytes);
      p += 8 + std::size_t{nbytes};
    }
  }

 private:
  [[noreturn]] void Fail(const std::string& problem) const {
    throw InputError(file_, "", problem);
  }

  std::uint32_t U32(const std::uint8_t* b) const {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) {
      v |= static_cast<std::uint32_t>(b[swap_ ? 3 - i : i]) << (8 * i);
    }
    return v;
  }

  // The subelements of a miMATRIX element (flags, dims, name, data...): each tag within
  // the element; the class one a QP file can hold.
  void Matrix(const std::uint8_t* data, std::size_t size) const {
    std::size_t p = 0;
    int index = 0;
    bool sparse = false, complex = false;
    while (p + 8 <= size) {
      const std::uint32_t type = U32(data + p);
      std::uint32_t nbytes = U32(data + p + 4);
      std::size_t step = 0;
      if ((type >> 16) != 0) {
        nbytes = type >> 16;
        step = 8;
        if (nbytes > 4)
          Fail("corrupt variable (a small element of " + std::to_string(nbytes) +
               " bytes)");
      } else {
        if (nbytes > size - p - 8) {
          Fail("corrupt variable: a part claims " + std::to_string(nbytes) +
               " bytes, more than the variable holds (" + std::to_string(size - p - 8) +
               ")");
        }
        step = 8 + nbytes + (8 - nbytes % 8) % 8;
      }
      // The layout every writer uses (and matio assumes): array flags (miUINT32, 8
      // bytes), dimensions (miINT32, 4 bytes each, at least 2), name (miINT8).
      const bool small = (type >> 16) != 0;
      if (index == 0 && (small || type != 6 || nbytes != 8)) {
        Fail("corrupt variable (array flags)");
      }
      if (index == 1 && (small || type != 5 || nbytes % 4 != 0 || nbytes < 8)) {
        Fail("corrupt variable (dimensions)");
      }
      if (index == 2 && (type & 0xffff) != 1) Fail("corrupt variable (name)");
      // A sparse array then holds its row indices and column pointers (miINT32 or
      // miUINT32, a small data element when they fit in 4 bytes: the one row index of
      // a matrix with one nonzero, as scipy and MATLAB write it): matio reads past the
      // variable for ones it lacks.
      if (sparse && (index == 3 || index == 4) && (type & 0xffff) != 5 &&
          (type & 0xffff) != 6) {
        Fail("corrupt sparse variable (row indices or column pointers)");
      }
      if (index == 0) {  // the class in the low byte of the first word
        const std::uint32_t flags = U32(data + p + 8);
        const std::uint32_t cls = flags & 0xff;
        sparse = cls == 5;
        complex = (flags & 0x0800) != 0;
        // mxCELL, mxSTRUCT, mxOBJECT, mxFUNCTION, mxOPAQUE: read recursively by matio.
        if (cls == 1 || cls == 2 || cls == 3 || cls >= 16) {
          Fail("holds a cell, struct or object array (MATLAB class " +
               std::to_string(cls) + "), which a QP file does not");
        }
      }
      ++index;
      p += step;
    }
    // Flags, dimensions, name, [ir, jc,] real part [, imaginary part].
    const int expected = 4 + (sparse ? 2 : 0) + (complex ? 1 : 0);
    if (index < expected) {
      Fail("corrupt variable: " + std::to_string(index) + " parts, expected " +
           std::to_string(expected));
    }
  }

  // A miCOMPRESSED element: inflated, at most 1100 bytes per compressed byte (zlib
  // expands at most ~1032:1) and 256 MiB, then checked as an uncompressed one.
  void Compressed(const std::uint8_t* data, std::size_t size) const {
    const std::size_t cap =
        std::min<std::size_t>(std::size_t{256} << 20, size * 1100 + 4096);
    std::vector<std::uint8_t> out(std::min<std::size_t>(cap, std::size_t{1} << 16));
    z_stream z{};
    if (inflateInit(&z) != Z_OK) Fail("cannot inflate a compressed variable");
    z.next_in = const_cast<Bytef*>(data);
    z.avail_in = static_cast<uInt>(size);
    int status = Z_OK;
    std::size_t have = 0;
    while (status == Z_OK) {
      if (have == out.size()) {
        if (out.size() >= cap) {
          inflateEnd(&z);
          Fail("a compressed variable inflates to more than " + std::to_string(cap) +
               " bytes");
        }
        out.resize(std::min(cap, out.size() * 2));
      }
      z.next_out = out.data() + have;
      z.avail_out = static_cast<uInt>(out.size() - have);
      status = inflate(&z, Z_NO_FLUSH);
      have = out.size() - z.avail_out;
      if (status == Z_BUF_ERROR && z.avail_in == 0) break;  // truncated stream
      if (status == Z_BUF_ERROR) status = Z_OK;             // more room needed
    }
    inflateEnd(&z);
    if (status != Z_STREAM_END && status != Z_BUF_ERROR) {
      Fail("a compressed variable is corrupt (zlib: " + std::to_string(status) + ")");
    }
    if (have < 8) return;  // matio finds nothing in it either
    const std::uint32_t type = U32(out.data()), nbytes = U32(out.data() + 4);
    if (type != kMiMatrix) return;
    if (nbytes > have - 8) {
      Fail("a compressed variable claims " + std::to_string(nbytes) +
           " bytes, more than it inflates to (" + std::to_string(have - 8) + ")");
    }
    Matrix(out.data() + 8, nbytes);
  }

  const std::string& file_;
  bool swap_;
};

// Checks the tags of a v5 file before matio reads it (Mat5Check).
void CheckMatStructure(const std::string& file, std::uintmax_t bytes) {
  // Only v5 and v7.3 files (a 128-byte header ending in the endian mark): matio's v4
  // reader, its fallback for anything else, trusts sizes it reads from the first bytes
  // (fuzz/regressions/qp_mat/not_v5_matio_v4_dims.mat: seconds of memset).
  constexpr const char* kNotMat =
      "not a readable MATLAB .mat file (no v5 or v7.3 header)";
  if (bytes < 128) throw InputError(file, "", kNotMat);
  if (bytes > (std::uintmax_t{1} << 30)) {
    throw InputError(file, "", "is larger than 1 GiB: not a QP problem file");
  }
  std::vector<std::uint8_t> data(static_cast<std::size_t>(bytes));
  std::ifstream in(file, std::ios::binary);
  if (!in.read(reinterpret_cast<char*>(data.data()),
               static_cast<std::streamsize>(bytes))) {
    throw InputError(file, "", "cannot be read");
  }
  const bool little = data[126] == 'I' && data[127] == 'M';
  const bool big = data[126] == 'M' && data[127] == 'I';
  if (!little && !big) throw InputError(file, "", kNotMat);
  const unsigned version =
      little ? data[124] | (data[125] << 8) : (data[124] << 8) | data[125];
  if (version == 0x0200) return;  // v7.3, HDF5
  // Any other version than v5's sends matio to its v4 reader too
  // (fuzz/regressions/qp_mat/v5_header_bad_version.mat: a 1.7 GB malloc).
  if (version != 0x0100) throw InputError(file, "", kNotMat);
  Mat5Check(file, big).TopLevel(data.data() + 128, data.size() - 128);
}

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
    if (std::filesystem::exists(path, ec)) CheckInputFile(path, std::size_t{1} << 30);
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
    if (!ec) CheckMatStructure(file_, bytes);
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
      // The compressed-column structure itself: pointers from 0, monotone, ending at
      // no more entries than stored (a writer may store more, MATLAB's nzmax), row
      // indices in range and none repeated within a column. Their order within a
      // column is free: 29 files of the Maros–Meszaros set store some unsorted.
      if (sp->jc[0] != 0) {
        throw InputError(file_, name,
                         "corrupt sparse matrix (the first column pointer is " +
                             std::to_string(sp->jc[0]) + ", not 0)");
      }
      for (Eigen::Index j = 0; j < cols; ++j) {
        if (sp->jc[j] > sp->jc[j + 1]) {
          throw InputError(file_, name,
                           "corrupt sparse matrix (decreasing column pointer at column " +
                               std::to_string(j + 1) + ")");
        }
      }
      const mat_uint32_t nnz = sp->jc[cols];
      if (nnz > sp->nir || nnz > sp->ndata) {
        throw InputError(file_, name, "corrupt sparse matrix (more entries than stored)");
      }
      const std::vector<double> values =
          Convert(sp->data, var.data_type, sp->ndata, name);
      std::vector<Eigen::Triplet<double>> triplets;
      triplets.reserve(nnz);
      std::vector<mat_uint32_t> column;  // An unsorted column's indices, sorted.
      for (Eigen::Index j = 0; j < cols; ++j) {
        bool sorted = true;
        for (mat_uint32_t k = sp->jc[j]; k < sp->jc[j + 1]; ++k) {
          if (static_cast<Eigen::Index>(sp->ir[k]) >= rows) {
            throw InputError(file_, name,
                             "corrupt sparse matrix (row index out of range)");
          }
          if (k > sp->jc[j] && sp->ir[k] <= sp->ir[k - 1]) sorted = false;
          triplets.emplace_back(static_cast<int>(sp->ir[k]), static_cast<int>(j),
                                values[k]);
        }
        if (sorted) continue;
        // setFromTriplets would sum a repeated entry: refuse it instead.
        column.assign(sp->ir + sp->jc[j], sp->ir + sp->jc[j + 1]);
        std::sort(column.begin(), column.end());
        const auto repeat = std::adjacent_find(column.begin(), column.end());
        if (repeat != column.end()) {
          throw InputError(file_, name,
                           "corrupt sparse matrix (row index " + std::to_string(*repeat) +
                               " repeated in column " + std::to_string(j) + ")");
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
    // Each dimension is bounded too: a 0 × 2^31 dense array holds nothing but becomes a
    // sparse matrix of 2^31 columns (empty_by_huge_dense.mat: a 14 s loop).
    if ((!sparse || vector ? rows * cols : cols) > max_elements_ ||
        (!sparse && std::max(rows, cols) > max_elements_)) {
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

  // A matrix's size is checked against q's and l's before it is built: a sparse matrix
  // claiming 10^9 rows with a few entries stored would otherwise allocate gigabytes.
  const auto require_size = [&file](const matvar_t& var, const char* name,
                                    Eigen::Index rows, Eigen::Index cols,
                                    const char* from) {
    const auto r = static_cast<Eigen::Index>(var.dims[0]);
    const auto c = static_cast<Eigen::Index>(var.dims[1]);
    if (r != rows || c != cols) {
      throw InputError(file, name,
                       "is " + SizeText(r, c) + ", expected " + SizeText(rows, cols) +
                           " (" + from + ")");
    }
  };
  const VarPtr P = reader.Read("P", true);
  require_size(*P, "P", n, n, "from q");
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
  if (A && !(m == 0 && A->dims[0] == 0)) require_size(*A, "A", m, n, "from l and q");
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

namespace {

// One variable of a file being written; matio copies nothing (MAT_F_DONT_COPY_DATA), so
// the data must outlive the write.
void WriteVariable(mat_t* mat, const std::string& file, matvar_t* var) {
  if (var == nullptr) throw std::runtime_error(file + ": cannot create a variable");
  const int failed = Mat_VarWrite(mat, var, MAT_COMPRESSION_NONE);
  Mat_VarFree(var);
  if (failed != 0) throw std::runtime_error(file + ": write failed");
}

void WriteSparse(mat_t* mat, const std::string& file, const char* name,
                 const QpMatrix& m) {
  const SparseMatrixd s = m.ToSparse();
  std::vector<mat_uint32_t> ir(s.innerIndexPtr(), s.innerIndexPtr() + s.nonZeros());
  std::vector<mat_uint32_t> jc(s.outerIndexPtr(), s.outerIndexPtr() + s.cols() + 1);
  std::vector<double> values(s.valuePtr(), s.valuePtr() + s.nonZeros());
  // matio wants non-null arrays even for an empty matrix.
  if (ir.empty()) ir.push_back(0);
  if (values.empty()) values.push_back(0.0);
  mat_sparse_t sparse{};
  sparse.nzmax = static_cast<mat_uint32_t>(s.nonZeros());
  sparse.ir = ir.data();
  sparse.nir = static_cast<mat_uint32_t>(s.nonZeros());
  sparse.jc = jc.data();
  sparse.njc = static_cast<mat_uint32_t>(jc.size());
  sparse.ndata = static_cast<mat_uint32_t>(s.nonZeros());
  sparse.data = values.data();
  size_t dims[2] = {static_cast<size_t>(s.rows()), static_cast<size_t>(s.cols())};
  WriteVariable(mat, file,
                Mat_VarCreate(name, MAT_C_SPARSE, MAT_T_DOUBLE, 2, dims, &sparse,
                              MAT_F_DONT_COPY_DATA));
}

void WriteColumn(mat_t* mat, const std::string& file, const char* name,
                 std::vector<double> values) {
  size_t dims[2] = {values.size(), 1};
  if (values.empty()) values.push_back(0.0);  // a 0 × 1 array still needs a pointer
  WriteVariable(mat, file,
                Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, values.data(),
                              MAT_F_DONT_COPY_DATA));
}

std::vector<double> Bounds(const Eigen::VectorXd& v) {
  std::vector<double> out(v.data(), v.data() + v.size());
  for (double& x : out) {
    if (x >= kQpInfinity) x = kQpInfinity;
    if (x <= -kQpInfinity) x = -kQpInfinity;
  }
  return out;
}

}  // namespace

void WriteQpMatFile(const std::filesystem::path& path, const QpProblem& problem) {
  const std::string file = path.string();
  const std::filesystem::path tmp = path.string() + ".partial";
  {
    const MatPtr mat(Mat_CreateVer(tmp.string().c_str(), nullptr, MAT_FT_MAT5));
    if (!mat) throw std::runtime_error(file + ": cannot be created");
    try {
      WriteSparse(mat.get(), file, "P", problem.P);
      WriteColumn(mat.get(), file, "q",
                  std::vector<double>(problem.q.data(), problem.q.data() + problem.n()));
      WriteColumn(mat.get(), file, "r", {problem.r});
      QpMatrix a = problem.A;
      if (problem.m() == 0) a = QpMatrix(SparseMatrixd(0, problem.n()));
      WriteSparse(mat.get(), file, "A", a);
      WriteColumn(mat.get(), file, "l", Bounds(problem.l));
      WriteColumn(mat.get(), file, "u", Bounds(problem.u));
      WriteColumn(mat.get(), file, "n", {static_cast<double>(problem.n())});
      WriteColumn(mat.get(), file, "m", {static_cast<double>(problem.m())});
    } catch (...) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw;
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error(file + ": cannot be written (" + ec.message() + ")");
  }
}

}  // namespace ampc

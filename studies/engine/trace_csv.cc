#include "ampc/studies/engine/trace_csv.h"

#include <stdexcept>

#include "ampc/common/csv.h"
#include "ampc/common/number_text.h"

namespace ampc {
namespace {

void Put(std::vector<std::string>* fields, double v) {
  fields->push_back(RoundTripText(v));
}

}  // namespace

std::vector<std::string> Trace::Columns() const {
  std::vector<std::string> c{"t", "x"};
  for (int i = 0; i < num_links; ++i) c.push_back("theta" + std::to_string(i));
  c.push_back("x_dot");
  for (int i = 0; i < num_links; ++i) c.push_back("theta" + std::to_string(i) + "_dot");
  c.insert(c.end(), {"theta_cog", "payload", "u"});
  c.insert(c.end(), extra_columns.begin(), extra_columns.end());
  return c;
}

void WriteTraceCsv(std::ostream& out, const Trace& trace) {
  const std::vector<std::string> columns = trace.Columns();
  out << CsvLine(columns) << '\n';
  std::vector<std::string> f;
  for (size_t r = 0; r < trace.rows.size(); ++r) {
    const TraceRow& row = trace.rows[r];
    if (row.q.size() != trace.num_links + 1 || row.qd.size() != trace.num_links + 1 ||
        row.extra.size() != trace.extra_columns.size()) {
      throw std::invalid_argument("WriteTraceCsv: row " + std::to_string(r) +
                                  " does not match the columns");
    }
    f.assign(1, SignificantText(row.t, 10));
    for (Eigen::Index i = 0; i < row.q.size(); ++i) Put(&f, row.q(i));
    for (Eigen::Index i = 0; i < row.qd.size(); ++i) Put(&f, row.qd(i));
    Put(&f, row.theta_cog);
    Put(&f, row.payload);
    Put(&f, row.u);
    for (double v : row.extra) Put(&f, v);
    out << CsvLine(f) << '\n';
  }
}

}  // namespace ampc

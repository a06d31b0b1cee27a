#include "ampc/common/csv.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

#include "ampc/common/input_error.h"

namespace ampc {
namespace {

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r'; }

// Drops spaces, tabs and CRs from both ends.
void Trim(std::string* s) {
  std::size_t end = s->size();
  while (end > 0 && IsSpace((*s)[end - 1])) --end;
  std::size_t begin = 0;
  while (begin < end && IsSpace((*s)[begin])) ++begin;
  *s = s->substr(begin, end - begin);
}

}  // namespace

std::string CsvField(const std::string& text) {
  const bool edge_space = !text.empty() && (text.front() == ' ' || text.front() == '\t' ||
                                            text.back() == ' ' || text.back() == '\t');
  if (!edge_space && text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string q = "\"";
  for (char c : text) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

std::string CsvLine(const std::vector<std::string>& fields) {
  std::string line;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i > 0) line += ',';
    line += CsvField(fields[i]);
  }
  return line;
}

std::vector<std::string> SplitCsvLine(const std::string& record,
                                      const std::string& file) {
  std::istringstream in(record);
  CsvReader reader(in, file);
  std::vector<std::string> fields;
  reader.Next(&fields);
  return fields;
}

std::optional<double> ParseFiniteNumber(const std::string& text) {
  if (text.empty() || IsSpace(text.front())) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

double CsvNumber(const std::string& field, const std::string& file,
                 const std::string& column, const std::string& where) {
  const std::optional<double> v = ParseFiniteNumber(field);
  if (!v) {
    throw InputError(file, column, "'" + field + "' is not a finite number at " + where);
  }
  return *v;
}

CsvReader::CsvReader(std::istream& in, std::string file)
    : in_(in), file_(std::move(file)) {}

bool CsvReader::Next(std::vector<std::string>* fields) {
  fields->clear();
  while (true) {
    std::vector<std::string> f(1);
    line_ = next_line_;
    ended_ = false;
    bool quoted = false;      // inside quotes
    bool was_quoted = false;  // the current field began with a quote
    bool had_quote = false;   // a quoted field was read
    const std::size_t start = offset_;
    std::string tail;  // text after a closing quote
    int c;
    const auto finish_field = [&] {
      if (was_quoted) {
        Trim(&tail);
        f.back() += tail;
      } else {
        Trim(&f.back());
      }
      tail.clear();
      was_quoted = false;
    };
    while ((c = in_.get()) != std::char_traits<char>::eof()) {
      ++offset_;
      const char ch = static_cast<char>(c);
      if (ch == '\n') ++next_line_;
      if (quoted) {
        if (ch == '"') {
          if (in_.peek() == '"') {
            in_.get();
            ++offset_;
            f.back() += '"';
          } else {
            quoted = false;
          }
        } else {
          f.back() += ch;
        }
        continue;
      }
      if (ch == '\n') {
        ended_ = true;
        break;
      }
      if (ch == ',') {
        finish_field();
        f.emplace_back();
      } else if (was_quoted) {
        tail += ch;
      } else if (ch == '"' && f.back().find_first_not_of(" \t\r") == std::string::npos) {
        f.back().clear();
        quoted = was_quoted = had_quote = true;
      } else {
        f.back() += ch;
      }
    }
    if (quoted) throw InputError(file_, where(), "a quoted field is not closed");
    finish_field();
    if (offset_ == start) return false;                 // the end of the input
    if (!had_quote && f.size() == 1 && f[0].empty()) {  // a blank line
      if (!ended_) return false;
      continue;
    }
    *fields = std::move(f);
    return true;
  }
}

double CsvReader::Number(const std::string& field, const std::string& column) const {
  return CsvNumber(field, file_, column, where());
}

}  // namespace ampc

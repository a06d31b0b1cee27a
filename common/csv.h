#pragma once

/// @file
/// CSV, the one reader and writer the toolkit has. One quoting rule (RFC 4180): a field
/// that holds a comma, a quote, a line break, or a space or tab at either end is written
/// in quotes with its quotes doubled; a quoted field may span lines. Spaces and tabs
/// around an unquoted field are not part of it; lines end in LF or CRLF; blank lines are
/// skipped. A number field must be a whole finite number, else an InputError names the
/// file, the line and the column.

#include <cstddef>
#include <istream>
#include <optional>
#include <string>
#include <vector>

namespace ampc {

/// `text` as one CSV field: as it is, or quoted (quotes doubled) when it must be.
std::string CsvField(const std::string& text);

/// The fields as one CSV record, without its line end.
std::string CsvLine(const std::vector<std::string>& fields);

/// The fields of one record's text, as CsvLine writes it; `file` names it in errors.
std::vector<std::string> SplitCsvLine(const std::string& record,
                                      const std::string& file = "");

/// `text` as a number if the whole of it is a finite number, else nullopt.
std::optional<double> ParseFiniteNumber(const std::string& text);

/// `field` as a number: InputError(file, column, "'FIELD' is not a finite number at
/// WHERE") unless the whole field is a finite number; `where` is e.g. "line 3".
double CsvNumber(const std::string& field, const std::string& file,
                 const std::string& column, const std::string& where);

/// Reads the records of a CSV stream one after the other.
class CsvReader {
 public:
  /// Reads `in`; `file` names it in errors.
  CsvReader(std::istream& in, std::string file);

  /// Reads the next record into `fields`; false (and `fields` empty) at the end. A quote
  /// still open at the end of the input is an InputError naming the record's line.
  bool Next(std::vector<std::string>* fields);

  /// The line (from 1) on which the last record read begins.
  int line() const { return line_; }

  /// "line N" of the last record read, for messages.
  std::string where() const { return "line " + std::to_string(line_); }

  /// Whether the last record read ended with a line break (false: the input stopped in
  /// it).
  bool ended() const { return ended_; }

  /// The bytes read up to the end of the last record and its line break.
  std::size_t offset() const { return offset_; }

  /// The file named in errors.
  const std::string& file() const { return file_; }

  /// `field` of the last record as a number (CsvNumber), naming `column` and its line.
  double Number(const std::string& field, const std::string& column) const;

 private:
  std::istream& in_;
  std::string file_;
  int next_line_ = 1;
  int line_ = 0;
  bool ended_ = true;
  std::size_t offset_ = 0;
};

}  // namespace ampc

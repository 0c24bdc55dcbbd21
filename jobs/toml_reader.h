// Strict, typed reading of TOML tables for scenario, job and campaign files: every value is read
// through a TableReader, which knows the table's path; finish() refuses keys nobody read.
// Every error names the file with the line and column of the value (or of the table when the key
// is missing): "FILE:LINE:COLUMN: key = value is not allowed: expected ...", the key path, the
// value, and what is allowed; an unknown key also the nearest allowed one ("did you mean").
//
// Thread safety: a TableReader is a short-lived view used by one thread.
#pragma once

#include <toml++/toml.h>

#include <cstdint>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace autogyro::jobs {

// A spec that cannot be accepted; what() is the whole message for the user.
class SpecError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

class TableReader {
 public:
  // `path` is the dotted table name ("" for the root), `source` the file name for messages.
  TableReader(const toml::table& table, std::string path, std::string source);

  // Numbers (integers are accepted where a real is asked). Range checks name the allowed range.
  double real(const std::string& key, double fallback, double lower, double upper, bool lower_open = false);
  std::optional<double> optional_real(const std::string& key, double lower, double upper, bool lower_open = false);
  std::int64_t integer(const std::string& key, std::int64_t fallback, std::int64_t lower, std::int64_t upper);
  bool boolean(const std::string& key, bool fallback);
  std::string choice(const std::string& key, const std::string& fallback, const std::vector<std::string>& allowed);
  std::optional<std::string> optional_text(const std::string& key);
  std::vector<double> reals(const std::string& key, double lower, double upper);  // empty when absent
  // A sub-table, or nullopt when absent; an error when the key holds something else.
  std::optional<TableReader> table(const std::string& key);
  // Keys present in this table (for tables of free-form names such as model parameters).
  std::vector<std::string> keys() const;
  // The raw node of a key (nullptr when absent), marking it read.
  const toml::node* node(const std::string& key);
  bool has(const std::string& key) const;

  // Refuses every key not read. @throws SpecError listing the unknown key and the allowed ones.
  void finish(const std::vector<std::string>& also_allowed = {});

  [[noreturn]] void refuse(const std::string& key, const std::string& value, const std::string& allowed) const;
  std::string key_path(const std::string& key) const;
  // "FILE:LINE:COLUMN" of a key's value ("name[k]" addresses an array element), or of this table
  // when the key is absent; "FILE" alone when toml++ knows no position.
  std::string where(const std::string& key) const;
  // A one-line warning on stderr at the key's position: "FILE:LINE:COLUMN: warning: <text>".
  void warn(const std::string& key, const std::string& text) const;
  const std::string& source() const { return source_; }

 private:
  const toml::table* table_;
  std::string path_;
  std::string source_;
  std::set<std::string> read_;
};

// "FILE:LINE:COLUMN" of a node (its source position), "FILE" without one.
std::string where(const std::string& source, const toml::node& node);

// The text of a TOML value as the user wrote it (for messages).
std::string describe(const toml::node& node);
// The kind of a TOML value for messages: "a string", "an integer", "a number", ...
std::string type_name(const toml::node& node);

}  // namespace autogyro::jobs

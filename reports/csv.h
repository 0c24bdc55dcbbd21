// The one CSV format of every table the program writes: the report pages' tables, `autogyro
// export` and `autogyro simulate`'s timeseries.csv. Comma-separated, one record per line ending in
// "\n", fields quoted as RFC 4180 asks (when they hold a comma, a quote or a line break), numbers
// in their shortest form that reads back to the same double, NaN (and a missing value) as an empty
// field, infinities as "inf" / "-inf".
//
// Thread safety: pure.
#pragma once

#include <string>
#include <vector>

namespace autogyro::reports {

// A text field, quoted when it must be.
std::string csv_field(const std::string& text);
// A number: shortest round-trip digits, "" for NaN, "inf" / "-inf".
std::string csv_number(double value);
// One record: the cells as fields (each through csv_field), comma-separated, with its "\n".
std::string csv_row(const std::vector<std::string>& cells);

}  // namespace autogyro::reports

// Comparison of two runs: two log.csv files column by column, or two summary.json files leaf by
// leaf (timings and the list of written outputs ignored).
#pragma once

#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace hyperfit {

/// Unreadable or mismatched inputs (exit code 2); the message names the file.
class CompareInputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A CSV table with a header line of column names and numeric rows.
struct CsvTable {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  int Column(const std::string& name) const;
};

/// Reads a numeric CSV file with a header; throws CompareInputError "<path>:<line>: ...".
CsvTable ReadCsvTable(const std::string& path);

/// True if a JSON key is timing information that compare ignores: "time", "timings", any key
/// containing "seconds", and "steps_per_second".
bool IsTimingKey(const std::string& key);

/// Compares files `a` and `b` (both .csv logs or both .json summaries, told apart by content;
/// summaries without their timings and their top-level "outputs")
/// with absolute tolerance `tol`, printing a table to `out`. `plot` (logs only, may be empty):
/// a PNG overlaying both runs' tip, junction and shape errors. Returns 0 if every compared value
/// is within tol, 1 otherwise. Throws CompareInputError for unreadable, different-kind or
/// mismatched (different columns / different numeric leaves) inputs, and std::runtime_error
/// if the plot cannot be written.
int CompareFiles(const std::string& a, const std::string& b, double tol, const std::string& plot, std::ostream& out);

}  // namespace hyperfit

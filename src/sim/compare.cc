#include "hyperfit/sim/compare.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "hyperfit/sim/plot_script.h"

namespace hyperfit {

namespace {

std::string ReadAll(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw CompareInputError(path + ": cannot read: " + std::strerror(errno));
  std::ostringstream ss;
  ss << f.rdbuf();
  if (f.bad()) throw CompareInputError(path + ": cannot read");
  return ss.str();
}

bool LooksLikeJson(const std::string& text) {
  for (char c : text) {
    if (c == ' ' || c == '\t' || c == '\r' || c == '\n') continue;
    return c == '{' || c == '[';
  }
  return false;
}

std::string Trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\t' || s[a] == '\r')) ++a;
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t' || s[b - 1] == '\r')) --b;
  return s.substr(a, b - a);
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      out.push_back(Trim(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(Trim(cur));
  return out;
}

CsvTable ParseCsv(const std::string& path, const std::string& text) {
  CsvTable t;
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  bool header = false;
  while (std::getline(in, line)) {
    ++lineno;
    if (Trim(line).empty()) continue;
    const std::vector<std::string> cells = Split(line);
    if (!header) {
      t.columns = cells;
      for (size_t i = 0; i < cells.size(); ++i) {
        if (cells[i].empty()) throw CompareInputError(path + ":" + std::to_string(lineno) + ": empty column name");
        for (size_t k = 0; k < i; ++k)
          if (cells[k] == cells[i])
            throw CompareInputError(path + ":" + std::to_string(lineno) + ": duplicate column " + cells[i]);
      }
      header = true;
      continue;
    }
    if (cells.size() != t.columns.size())
      throw CompareInputError(path + ":" + std::to_string(lineno) + ": " + std::to_string(cells.size()) +
                              " values for " + std::to_string(t.columns.size()) + " columns");
    std::vector<double> row(cells.size());
    for (size_t i = 0; i < cells.size(); ++i) {
      char* end = nullptr;
      row[i] = std::strtod(cells[i].c_str(), &end);
      if (cells[i].empty() || end != cells[i].c_str() + cells[i].size())
        throw CompareInputError(path + ":" + std::to_string(lineno) + ": " + t.columns[i] + ": not a number: '" +
                                cells[i] + "'");
    }
    t.rows.push_back(std::move(row));
  }
  if (!header) throw CompareInputError(path + ": empty file (expected a CSV header)");
  return t;
}

// |a - b| with NaN == NaN (two missing values agree) and NaN vs number = infinity.
double AbsDiff(double a, double b) {
  const bool na = std::isnan(a), nb = std::isnan(b);
  if (na || nb) return na && nb ? 0.0 : INFINITY;
  if (a == b) return 0.0;  // also equal infinities
  return std::abs(a - b);
}

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string Pad(const std::string& s, size_t w) { return s.size() >= w ? s + " " : s + std::string(w - s.size(), ' '); }

int CompareLogs(const std::string& pa, const std::string& pb, const CsvTable& a, const CsvTable& b, double tol,
                std::ostream& out) {
  for (const std::string& c : a.columns)
    if (b.Column(c) < 0) throw CompareInputError(pb + ": has no column " + c + " (present in " + pa + ")");
  for (const std::string& c : b.columns)
    if (a.Column(c) < 0) throw CompareInputError(pa + ": has no column " + c + " (present in " + pb + ")");
  bool ok = true;
  const size_t n = std::min(a.rows.size(), b.rows.size());
  if (a.rows.size() != b.rows.size()) {
    out << "rows differ: " << pa << " has " << a.rows.size() << ", " << pb << " has " << b.rows.size()
        << " (compared the first " << n << ")\n";
    ok = false;
  }
  const int time_col = a.Column("time");
  size_t w = 6;
  for (const std::string& c : a.columns) w = std::max(w, c.size() + 2);
  out << Pad("column", w) << Pad("max_abs_diff", 15) << Pad("mean_abs_diff", 15) << "first_time_over_tol\n";
  for (size_t ca = 0; ca < a.columns.size(); ++ca) {
    const int cb = b.Column(a.columns[ca]);
    double mx = 0, sum = 0;
    long first = -1;
    for (size_t r = 0; r < n; ++r) {
      const double d = AbsDiff(a.rows[r][ca], b.rows[r][cb]);
      mx = std::max(mx, d);
      sum += d;
      if (first < 0 && d > tol) first = static_cast<long>(r);
    }
    std::string when = "-";
    if (first >= 0) {
      when = time_col >= 0 ? Fmt(a.rows[first][time_col]) : "row " + std::to_string(first + 1);
      ok = false;
    }
    out << Pad(a.columns[ca], w) << Pad(Fmt(mx), 15) << Pad(Fmt(n ? sum / n : 0.0), 15) << when << "\n";
  }
  out << (ok ? "within" : "NOT within") << " tolerance " << Fmt(tol) << "\n";
  return ok ? 0 : 1;
}

// A JSON leaf: numbers and booleans compare by value, null stands for a missing number
// (e.g. a settling time never reached); other leaves (strings) are not compared.
struct Leaf {
  enum Kind { kNumber, kNull, kOther } kind = kOther;
  double value = NAN;
};

// Leaves by JSON path, skipping timing subtrees and the top-level "outputs" (which files a run
// wrote, e.g. frame counts: a run without rendering tracks the same as one with).
void Flatten(const nlohmann::ordered_json& j, const std::string& path, std::map<std::string, Leaf>* out,
             std::vector<std::string>* order) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (IsTimingKey(it.key()) || (path.empty() && it.key() == "outputs")) continue;
      Flatten(it.value(), path + "/" + it.key(), out, order);
    }
  } else if (j.is_array()) {
    for (size_t i = 0; i < j.size(); ++i) Flatten(j[i], path + "/" + std::to_string(i), out, order);
  } else {
    Leaf leaf;
    if (j.is_boolean()) {
      leaf.kind = Leaf::kNumber;
      leaf.value = j.get<bool>() ? 1.0 : 0.0;
    } else if (j.is_number()) {
      leaf.kind = Leaf::kNumber;
      leaf.value = j.get<double>();
    } else if (j.is_null()) {
      leaf.kind = Leaf::kNull;
    }
    if (out->emplace(path, leaf).second) order->push_back(path);
  }
}

nlohmann::ordered_json ParseJson(const std::string& path, const std::string& text) {
  try {
    return nlohmann::ordered_json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw CompareInputError(path + ": not valid JSON: " + e.what());
  }
}

int CompareSummaries(const std::string& pa, const std::string& pb, const nlohmann::ordered_json& ja, const nlohmann::ordered_json& jb,
                     double tol, std::ostream& out) {
  std::map<std::string, Leaf> a, b;
  std::vector<std::string> order_a, order_b;
  Flatten(ja, "", &a, &order_a);
  Flatten(jb, "", &b, &order_b);
  for (const std::string& p : order_a)
    if (a[p].kind == Leaf::kNumber && !b.count(p))
      throw CompareInputError(pb + ": has no value " + p + " (present in " + pa + ")");
  for (const std::string& p : order_b)
    if (b[p].kind == Leaf::kNumber && !a.count(p))
      throw CompareInputError(pa + ": has no value " + p + " (present in " + pb + ")");
  std::vector<std::string> paths;
  for (const std::string& p : order_a) {
    auto it = b.find(p);
    if (it == b.end()) continue;
    const Leaf &la = a[p], &lb = it->second;
    if (la.kind == Leaf::kOther || lb.kind == Leaf::kOther) {
      if (la.kind == Leaf::kNumber || lb.kind == Leaf::kNumber)
        throw CompareInputError(p + ": a number in " + (la.kind == Leaf::kNumber ? pa : pb) + " but not in " +
                                (la.kind == Leaf::kNumber ? pb : pa));
      continue;
    }
    if (la.kind == Leaf::kNull && lb.kind == Leaf::kNull) continue;
    paths.push_back(p);
  }
  size_t w = 6;
  for (const std::string& p : paths) w = std::max(w, p.size() + 2);
  out << Pad("path", w) << Pad("a", 15) << Pad("b", 15) << "abs_diff\n";
  int bad = 0;
  for (const std::string& p : paths) {
    const double va = a[p].value, vb = b[p].value;
    const double d = AbsDiff(va, vb);
    const bool over = d > tol;
    bad += over;
    out << Pad(p, w) << Pad(std::isnan(va) ? "null" : Fmt(va), 15) << Pad(std::isnan(vb) ? "null" : Fmt(vb), 15)
        << Fmt(d) << (over ? "  > tol" : "") << "\n";
  }
  out << paths.size() << " values compared, ";
  if (bad == 0) {
    out << "all within tolerance " << Fmt(tol) << "\n";
  } else {
    out << bad << " NOT within tolerance " << Fmt(tol) << "\n";
  }
  return bad == 0 ? 0 : 1;
}

void PlotLogs(const std::string& pa, const std::string& pb, const std::string& plot) {
  try {
    PlotCompareErrors(pa, pb, plot);
  } catch (const std::exception& e) {
    throw std::runtime_error("--plot: " + plot + ": cannot plot: " + e.what());
  }
}

}  // namespace

int CsvTable::Column(const std::string& name) const {
  for (size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return static_cast<int>(i);
  return -1;
}

CsvTable ReadCsvTable(const std::string& path) { return ParseCsv(path, ReadAll(path)); }

bool IsTimingKey(const std::string& key) {
  return key == "time" || key == "timings" || key.find("seconds") != std::string::npos || key == "steps_per_second";
}

int CompareFiles(const std::string& a, const std::string& b, double tol, const std::string& plot, std::ostream& out) {
  if (!(tol >= 0)) throw CompareInputError("--tol: must be >= 0");
  const std::string ta = ReadAll(a), tb = ReadAll(b);
  const bool ja = LooksLikeJson(ta), jb = LooksLikeJson(tb);
  if (ja != jb)
    throw CompareInputError(a + " is " + (ja ? "a JSON summary" : "a CSV log") + " but " + b + " is " +
                            (jb ? "a JSON summary" : "a CSV log"));
  if (ja) {
    if (!plot.empty()) throw CompareInputError("--plot: needs two log.csv files, not summaries");
    return CompareSummaries(a, b, ParseJson(a, ta), ParseJson(b, tb), tol, out);
  }
  const CsvTable ca = ParseCsv(a, ta), cb = ParseCsv(b, tb);
  const int rc = CompareLogs(a, b, ca, cb, tol, out);
  if (!plot.empty()) PlotLogs(a, b, plot);
  return rc;
}

}  // namespace hyperfit

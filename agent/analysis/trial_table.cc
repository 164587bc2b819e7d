#include "agent/analysis/trial_table.h"

#include <charconv>

#include <fmt/format.h>

namespace bootstrap::analysis {
namespace {

constexpr std::string_view kHeader =
    "agent,trial,episode,hits,steps,return,reached_cap,variables,world_seed,agent_seed";
constexpr size_t kColumns = 10;

std::string Join(const std::vector<std::string>& parts, char sep) {
  std::string out;
  for (size_t i = 0; i < parts.size(); ++i) {
    if (i > 0) out += sep;
    out += parts[i];
  }
  return out;
}

// Splits one CSV line into fields; double-quoted fields may hold commas and "" for a quote.
bool SplitLine(std::string_view line, std::vector<std::string>& fields) {
  fields.clear();
  size_t i = 0;
  while (true) {
    std::string field;
    if (i < line.size() && line[i] == '"') {
      ++i;
      while (true) {
        if (i >= line.size()) return false;  // unterminated quote
        if (line[i] == '"') {
          if (i + 1 < line.size() && line[i + 1] == '"') {
            field += '"';
            i += 2;
            continue;
          }
          ++i;
          break;
        }
        field += line[i++];
      }
      if (i < line.size() && line[i] != ',') return false;
    } else {
      const size_t comma = line.find(',', i);
      const size_t end = comma == std::string_view::npos ? line.size() : comma;
      field.assign(line.substr(i, end - i));
      i = end;
    }
    fields.push_back(std::move(field));
    if (i >= line.size()) return true;
    ++i;  // the comma
  }
}

std::string Quote(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + '"';
}

template <typename T>
bool ParseNumber(const std::string& text, T& out) {
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, out);
  return !text.empty() && ec == std::errc() && ptr == end;
}

}  // namespace

std::string CsvHeader() { return std::string(kHeader) + "\n"; }

std::string FormatCsvRow(const TrialRow& row) {
  const EpisodeRecord& r = row.record;
  return fmt::format("{},{},{},{},{},{},{},{},{},{}\n", Quote(row.agent), row.trial, r.episode,
                     r.hits, r.steps, r.episode_return, r.reached_cap ? 1 : 0,
                     Quote(Join(r.variables, ';')), row.world_seed, row.agent_seed);
}

std::string FormatCsv(const std::vector<TrialRow>& rows) {
  std::string out = CsvHeader();
  for (const TrialRow& row : rows) out += FormatCsvRow(row);
  return out;
}

p2p::Result<std::vector<TrialRow>> ParseCsv(std::string_view text) {
  if (!text.empty() && text.back() != '\n') {
    return p2p::Status(p2p::StatusCode::kDataLoss,
                       "the CSV does not end with a newline (a torn write?)");
  }
  std::vector<TrialRow> rows;
  std::vector<std::string> fields;
  size_t pos = 0;
  int line_number = 0;
  while (pos < text.size()) {
    const size_t nl = text.find('\n', pos);
    const std::string_view line = text.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_number;
    const auto bad = [&](std::string_view what) {
      return p2p::Status(p2p::StatusCode::kDataLoss,
                         fmt::format("CSV line {}: {}: '{}'", line_number, what, line));
    };
    if (line_number == 1) {
      if (line != kHeader) return bad("not the trials.csv header");
      continue;
    }
    if (!SplitLine(line, fields) || fields.size() != kColumns) {
      return bad(fmt::format("expected {} columns", kColumns));
    }
    TrialRow row;
    EpisodeRecord& r = row.record;
    row.agent = fields[0];
    int cap = 0;
    if (!ParseNumber(fields[1], row.trial) || !ParseNumber(fields[2], r.episode) ||
        !ParseNumber(fields[3], r.hits) || !ParseNumber(fields[4], r.steps) ||
        !ParseNumber(fields[5], r.episode_return) || !ParseNumber(fields[6], cap) ||
        (cap != 0 && cap != 1) || !ParseNumber(fields[8], row.world_seed) ||
        !ParseNumber(fields[9], row.agent_seed)) {
      return bad("a value does not parse");
    }
    r.reached_cap = cap == 1;
    const std::string& vars = fields[7];
    size_t start = 0;
    while (start < vars.size()) {
      const size_t semi = vars.find(';', start);
      const size_t end = semi == std::string::npos ? vars.size() : semi;
      r.variables.push_back(vars.substr(start, end - start));
      start = end + 1;
    }
    rows.push_back(std::move(row));
  }
  if (line_number == 0) return p2p::Status(p2p::StatusCode::kDataLoss, "the CSV is empty");
  return rows;
}

}  // namespace bootstrap::analysis

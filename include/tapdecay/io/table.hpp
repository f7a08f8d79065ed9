// Records described as data: a record type's fields (name, type, unit, meaning, where each one
// appears) in one table, from which every output is written and read: HDF5 attributes (a run's
// /summary), HDF5 column tables (a sweep's /runs, /points, /fits), CSV, JSON, and the Markdown
// and Python descriptions of docs/output.md and postprocess/tdschema.py (docs/architecture.md,
// "The output schema").
#pragma once

#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <fmt/format.h>

#include "tapdecay/io/hdf5.hpp"

namespace tapdecay::io {

// Where a field appears (bit flags).
enum Output : unsigned {
  attrs = 1,   // HDF5 attributes of one record (a run's /summary)
  json = 2,    // the JSON summary
  column = 4,  // a column of the HDF5 table of many records
  csv = 8,     // a column of the CSV table
};

template <class Row>
struct Field {
  std::string_view name;
  std::variant<double Row::*, std::int64_t Row::*, std::string Row::*> member;
  unsigned outputs = attrs | column;
  std::string_view unit = "";
  std::string_view doc = "";
  // Written only for records of this engine ("dem", "bsr"); empty: for every record.
  std::string_view engine = "";

  bool in(unsigned output) const { return (outputs & output) != 0; }
  std::string_view type_name() const {
    return member.index() == 0 ? "float" : member.index() == 1 ? "int" : "str";
  }
};

// The field's value as text: reals with `digits` significant digits, non-finite as `missing`.
template <class Row>
std::string format_field(const Field<Row>& f, const Row& r, std::string_view missing,
                         int digits = 17) {
  return std::visit(
      [&](auto m) -> std::string {
        using T = std::decay_t<decltype(r.*m)>;
        if constexpr (std::is_same_v<T, double>)
          return std::isfinite(r.*m) ? fmt::format("{:.{}g}", r.*m, digits) : std::string(missing);
        else if constexpr (std::is_same_v<T, std::int64_t>)
          return std::to_string(r.*m);
        else
          return r.*m;
      },
      f.member);
}

template <class Row>
void write_attrs(Location& where, const Row& r, std::span<const Field<Row>> fields,
                 std::string_view engine = "") {
  for (const auto& f : fields)
    if (f.in(attrs) && (f.engine.empty() || f.engine == engine))
      std::visit([&](auto m) { where.attr(std::string(f.name), r.*m); }, f.member);
}

// Reads the attributes that exist; the others keep the row's defaults (older files).
template <class Row>
void read_attrs(const Location& where, Row& r, std::span<const Field<Row>> fields) {
  for (const auto& f : fields) {
    const std::string name(f.name);
    if (!f.in(attrs) || !where.has_attr(name)) continue;
    std::visit(
        [&](auto m) {
          using T = std::decay_t<decltype(r.*m)>;
          if constexpr (std::is_same_v<T, double>)
            r.*m = where.attr_real(name);
          else if constexpr (std::is_same_v<T, std::int64_t>)
            r.*m = where.attr_integer(name);
          else
            r.*m = where.attr_string(name);
        },
        f.member);
  }
}

// One dataset per field of `rows` (each a pointer to the record).
template <class Row>
void write_columns(Location& where, const std::vector<const Row*>& rows,
                   std::span<const Field<Row>> fields) {
  for (const auto& f : fields) {
    if (!f.in(column)) continue;
    std::visit(
        [&](auto m) {
          using T = std::decay_t<decltype(rows.front()->*m)>;
          std::vector<T> v;
          v.reserve(rows.size());
          for (const Row* r : rows) v.push_back(r->*m);
          where.write(std::string(f.name), v);
        },
        f.member);
  }
}

// The header and one line of a CSV table's columns of these fields.
template <class Row>
std::string csv_header(std::span<const Field<Row>> fields) {
  std::string s;
  for (const auto& f : fields)
    if (f.in(csv)) s += (s.empty() ? "" : ",") + std::string(f.name);
  return s;
}
template <class Row>
std::string csv_line(const Row& r, std::span<const Field<Row>> fields) {
  std::string s;
  bool first = true;
  for (const auto& f : fields) {
    if (!f.in(csv)) continue;
    std::string v = format_field(f, r, "nan", 10);
    if (f.member.index() == 2) v = "\"" + v + "\"";
    s += (first ? "" : ",") + v;
    first = false;
  }
  return s;
}

// A JSON object of the fields marked json (non-finite numbers as null).
template <class Row>
std::string json_object(const Row& r, std::span<const Field<Row>> fields) {
  std::string s = "{\n";
  bool first = true;
  for (const auto& f : fields) {
    if (!f.in(json)) continue;
    std::string v = format_field(f, r, "null");
    if (f.member.index() == 2) v = "\"" + v + "\"";
    s += (first ? "" : ",\n") + fmt::format("  \"{}\": {}", f.name, v);
    first = false;
  }
  return s + "\n}\n";
}

// The Markdown table of the fields (docs/output.md).
template <class Row>
std::string markdown_table(std::span<const Field<Row>> fields) {
  std::string s = "| field | type | unit | in | engine | meaning |\n|---|---|---|---|---|---|\n";
  for (const auto& f : fields) {
    std::string in;
    for (auto [bit, word] :
         {std::pair{attrs, "attr"}, {json, "json"}, {column, "table"}, {csv, "csv"}})
      if (f.in(bit)) in += (in.empty() ? "" : ", ") + std::string(word);
    s += fmt::format("| `{}` | {} | {} | {} | {} | {} |\n", f.name, f.type_name(), f.unit, in,
                     f.engine.empty() ? "all" : f.engine, f.doc);
  }
  return s;
}

// The fields as a Python list of (name, type, unit, outputs, engine) tuples (postprocess/).
template <class Row>
std::string python_fields(std::string_view variable, std::span<const Field<Row>> fields) {
  std::string s = std::string(variable) + " = [\n";
  for (const auto& f : fields) {
    std::string in;
    for (auto [bit, word] :
         {std::pair{attrs, "attr"}, {json, "json"}, {column, "table"}, {csv, "csv"}})
      if (f.in(bit)) in += fmt::format("\"{}\", ", word);
    s += fmt::format("    (\"{}\", \"{}\", \"{}\", ({}), \"{}\"),\n", f.name, f.type_name(), f.unit,
                     in, f.engine);
  }
  return s + "]\n";
}

}  // namespace tapdecay::io

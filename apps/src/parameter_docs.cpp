#include "aero/app/parameter_docs.hpp"

#include "aero/app/config.hpp"
#include "aero/models/vehicle_parameters.hpp"

#include <fmt/format.h>

#include <stdexcept>

namespace aero::app {

namespace {

constexpr const char* kBegin = "<!-- BEGIN GENERATED TABLE ";
constexpr const char* kEnd = "<!-- END GENERATED TABLE ";

std::string escape_cell(const std::string& text) {
  std::string out;
  for (const char c : text) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

std::string code(const std::string& text) { return "`" + text + "`"; }

std::string allowed_text(ParameterKind kind, const Bounds& bounds, const std::vector<std::string>& choices) {
  switch (kind) {
    case ParameterKind::kNumber: return bounds.interval();
    case ParameterKind::kInteger: return "integer in " + bounds.interval();
    case ParameterKind::kBool: return "`true`, `false`";
    case ParameterKind::kChoice: {
      std::string out;
      for (const auto& c : choices) out += (out.empty() ? "" : ", ") + code(c);
      return out;
    }
    case ParameterKind::kNumberOrAuto: return bounds.interval() + " or `\"auto\"`";
    case ParameterKind::kNamedNumbers: return "state name = number in " + bounds.interval();
    case ParameterKind::kMatrix: return "matrix `[[a, b], [c, d]]` of finite numbers";
  }
  return "";
}

template <class Owner>
DocTableRow row_of(const ParameterDescriptor<Owner>& d) {
  return {code(d.key),
          code(toml_text(d.default_value())),
          d.unit.empty() ? "" : d.unit,
          allowed_text(d.kind, d.bounds, d.choices),
          escape_cell(d.doc),
          escape_cell(d.source)};
}

}  // namespace

std::vector<std::string> doc_table_names() { return {"config-keys", "seed-parameters", "extension-parameters"}; }

std::vector<DocTableRow> doc_table_rows(const std::string& name) {
  std::vector<DocTableRow> rows;
  if (name == "config-keys") {
    for (const auto& d : config_descriptors()) rows.push_back(row_of(d));
  } else if (name == "seed-parameters") {
    for (const auto& d : models::seed_parameter_descriptors()) rows.push_back(row_of(d));
  } else if (name == "extension-parameters") {
    for (const auto& d : models::vehicle_extension_parameter_descriptors()) rows.push_back(row_of(d));
  } else {
    throw std::invalid_argument(fmt::format("unknown generated table '{}' (known: {})", name,
                                            fmt::join(doc_table_names(), ", ")));
  }
  return rows;
}

std::string doc_table_markdown(const std::string& name) {
  std::string out = "| key | default | unit | allowed | meaning | source of the default |\n|---|---|---|---|---|---|\n";
  for (const DocTableRow& r : doc_table_rows(name)) {
    out += fmt::format("| {} | {} | {} | {} | {} | {} |\n", r.key, r.default_value, r.unit, r.allowed, r.meaning,
                       r.source);
  }
  return out;
}

std::optional<std::string> generated_block(const std::string& document, const std::string& name) {
  const std::string begin = kBegin + name + " ";
  const auto b = document.find(begin);
  if (b == std::string::npos) return std::nullopt;
  const auto body = document.find('\n', b);
  const auto e = document.find(kEnd + name + " -->", b);
  if (body == std::string::npos || e == std::string::npos) {
    throw std::invalid_argument(fmt::format("generated table '{}' has no end marker '{}{} -->'", name, kEnd, name));
  }
  return document.substr(body + 1, e - body - 1);
}

std::string update_generated_tables(const std::string& document) {
  std::string out;
  std::size_t pos = 0;
  while (true) {
    const auto b = document.find(kBegin, pos);
    if (b == std::string::npos) break;
    const auto name_start = b + std::string(kBegin).size();
    const std::string name = document.substr(name_start, document.find_first_of(" \n", name_start) - name_start);
    const std::string table = doc_table_markdown(name);  // throws for an unknown name
    const auto body = document.find('\n', b);
    const auto e = document.find(kEnd + name + " -->", b);
    if (body == std::string::npos || e == std::string::npos) {
      throw std::invalid_argument(fmt::format("generated table '{}' has no end marker '{}{} -->'", name, kEnd, name));
    }
    out += document.substr(pos, body + 1 - pos) + table;
    pos = e;
  }
  return out + document.substr(pos);
}

std::vector<std::string> markdown_cells(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  bool started = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (c == '\\' && i + 1 < line.size() && line[i + 1] == '|') {
      cell += "\\|";
      ++i;
    } else if (c == '|') {
      if (started) {
        const auto first = cell.find_first_not_of(' ');
        const auto last = cell.find_last_not_of(' ');
        cells.push_back(first == std::string::npos ? "" : cell.substr(first, last - first + 1));
      }
      started = true;
      cell.clear();
    } else {
      cell += c;
    }
  }
  return cells;
}

}  // namespace aero::app

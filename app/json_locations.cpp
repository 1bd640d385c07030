#include "app/json_locations.h"

#include <cctype>
#include <set>
#include <vector>

#include <fmt/format.h>

#include "geometry/file_io.h"

namespace facewarp {
namespace {

// A tolerant scanner: it only runs on text that nlohmann::json already parsed.
class Scanner {
 public:
  Scanner(std::string_view text, std::map<std::string, int>& lines,
          std::vector<std::pair<std::string, int>>& duplicates)
      : text_(text), lines_(lines), duplicates_(duplicates) {}
  void value(const std::string& pointer, int depth = 0) {
    skip_space();
    lines_[pointer] = line_;
    if (depth > max_json_depth) {  // not located deeper (scenes refuse such text: line_nested_deeper)
      skip_value();
      return;
    }
    if (at_end()) return;
    char c = text_[pos_];
    if (c == '{') {
      ++pos_;
      std::set<std::string> keys;
      for (;;) {
        skip_space();
        if (at_end() || text_[pos_] == '}') break;
        int key_line = line_;
        std::string key = string();
        if (!keys.insert(key).second) duplicates_.emplace_back(pointer + "/" + escape(key), key_line);
        skip_space();
        if (!at_end() && text_[pos_] == ':') ++pos_;
        value(pointer + "/" + escape(key), depth + 1);
        skip_space();
        if (!at_end() && text_[pos_] == ',') ++pos_;
      }
      if (!at_end()) ++pos_;
    } else if (c == '[') {
      ++pos_;
      for (int index = 0;; ++index) {
        skip_space();
        if (at_end() || text_[pos_] == ']') break;
        value(pointer + "/" + std::to_string(index), depth + 1);
        skip_space();
        if (!at_end() && text_[pos_] == ',') ++pos_;
      }
      if (!at_end()) ++pos_;
    } else if (c == '"') {
      string();
    } else {
      while (!at_end() && text_[pos_] != ',' && text_[pos_] != '}' && text_[pos_] != ']' &&
             !std::isspace(static_cast<unsigned char>(text_[pos_])))
        ++pos_;
    }
  }

 private:
  bool at_end() const { return pos_ >= text_.size(); }
  // Past one value, without recursion.
  void skip_value() {
    if (at_end()) return;
    char c = text_[pos_];
    if (c == '"') {
      string();
      return;
    }
    if (c != '[' && c != '{') {
      while (!at_end() && text_[pos_] != ',' && text_[pos_] != '}' && text_[pos_] != ']' &&
             !std::isspace(static_cast<unsigned char>(text_[pos_])))
        ++pos_;
      return;
    }
    int depth = 0;
    while (!at_end()) {
      char d = text_[pos_];
      if (d == '"') {
        string();
        continue;
      }
      if (d == '\n') ++line_;
      if (d == '[' || d == '{') {
        ++depth;
      } else if ((d == ']' || d == '}') && --depth == 0) {
        ++pos_;
        return;
      }
      ++pos_;
    }
  }
  void skip_space() {
    while (!at_end() && std::isspace(static_cast<unsigned char>(text_[pos_]))) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }
  std::string string() {
    std::string result;
    if (at_end() || text_[pos_] != '"') return result;
    ++pos_;
    while (!at_end() && text_[pos_] != '"') {
      if (text_[pos_] == '\\' && pos_ + 1 < text_.size()) ++pos_;
      result += text_[pos_++];
    }
    if (!at_end()) ++pos_;
    return result;
  }
  static std::string escape(const std::string& key) {  // RFC 6901
    std::string result;
    for (char c : key) {
      if (c == '~')
        result += "~0";
      else if (c == '/')
        result += "~1";
      else
        result += c;
    }
    return result;
  }

  std::string_view text_;
  std::map<std::string, int>& lines_;
  std::vector<std::pair<std::string, int>>& duplicates_;
  size_t pos_ = 0;
  int line_ = 1;
};

}  // namespace

int line_nested_deeper(std::string_view text, int limit) {
  int depth = 0, line = 1;
  for (size_t i = 0; i < text.size(); ++i) {
    char c = text[i];
    if (c == '\n') {
      ++line;
    } else if (c == '"') {
      for (++i; i < text.size() && text[i] != '"'; ++i) {
        if (text[i] == '\\')
          ++i;
        else if (text[i] == '\n')
          ++line;
      }
    } else if (c == '[' || c == '{') {
      if (++depth > limit) return line;
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return 0;
}

JsonLocations::JsonLocations(std::string_view text) {
  Scanner(text, lines_, duplicates_).value("");
}

int JsonLocations::line(const std::string& pointer) const {
  std::string p = pointer;
  for (;;) {
    auto found = lines_.find(p);
    if (found != lines_.end()) return found->second;
    if (p.empty()) return 0;
    p = p.substr(0, p.rfind('/'));
  }
}

Error LocatedJson::error(const std::string& pointer, const std::string& what) const {
  const int line = locations.line(pointer);
  return Error{line > 0 ? fmt::format("{}:{}: {}", path.string(), line, what)
                        : fmt::format("{}: {}", path.string(), what)};
}

Expected<LocatedJson> read_located_json(const std::filesystem::path& path) {
  auto text = read_file(path);
  if (!text) return text.error();
  LocatedJson file;
  file.path = path;
  try {
    file.document = nlohmann::ordered_json::parse(*text);
  } catch (const nlohmann::ordered_json::parse_error& e) {
    return Error{fmt::format("{}: not JSON: {}", path.string(), e.what())};
  }
  file.locations = JsonLocations(*text);
  return file;
}

}  // namespace facewarp

#include "app/usda_reader.h"

#include <cctype>
#include <charconv>
#include <set>
#include <stdexcept>

#include <fmt/format.h>

namespace facewarp::usda {
namespace {

// USD's value type names (Sdf's value types, roles included).
const std::set<std::string, std::less<>>& value_types() {
  static const std::set<std::string, std::less<>> types = [] {
    std::set<std::string, std::less<>> out = {"bool",  "uchar",  "int",      "uint",           "int64",     "uint64",
                                              "half",  "float",  "double",   "timecode",       "string",    "token",
                                              "asset", "opaque", "matrix2d", "matrix3d",       "matrix4d",  "frame4d",
                                              "quatd", "quatf",  "quath",    "pathExpression", "dictionary"};
    for (const char* base : {"int", "half", "float", "double"})
      for (int n = 2; n <= 4; ++n) out.insert(fmt::format("{}{}", base, n));
    for (const char* role : {"point", "normal", "vector", "color"})
      for (const char* scalar : {"h", "f", "d"}) out.insert(fmt::format("{}3{}", role, scalar));
    for (const char* scalar : {"h", "f", "d"}) {
      out.insert(fmt::format("color4{}", scalar));
      for (int n = 2; n <= 3; ++n) out.insert(fmt::format("texCoord{}{}", n, scalar));
    }
    return out;
  }();
  return types;
}

struct Token {
  enum class Kind { identifier, number, string, asset, path, punctuation, end };
  Kind kind = Kind::end;
  std::string text;
  double number = 0.0;
  int line = 0;
};

struct ParseError : std::runtime_error {
  int line;
  ParseError(int at, const std::string& message) : std::runtime_error(message), line(at) {}
};

class Lexer {
 public:
  Lexer(std::string_view text, int line) : text_(text), line_(line) {}

  std::vector<Token> tokens() {
    std::vector<Token> out;
    for (;;) {
      skip_space();
      Token token;
      token.line = line_;
      if (at_ >= text_.size()) {
        out.push_back(token);
        return out;
      }
      char c = text_[at_];
      if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
        size_t begin = at_;
        while (at_ < text_.size() && (std::isalnum(static_cast<unsigned char>(text_[at_])) || text_[at_] == '_')) ++at_;
        token.kind = Token::Kind::identifier;
        token.text = std::string(text_.substr(begin, at_ - begin));
      } else if (std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '+' ||
                 (c == '.' && at_ + 1 < text_.size() && std::isdigit(static_cast<unsigned char>(text_[at_ + 1])))) {
        lex_number(token);
      } else if (c == '"' || c == '\'') {
        lex_string(token);
      } else if (c == '@') {
        lex_asset(token);
      } else if (c == '<') {
        size_t end = text_.find('>', at_);
        size_t newline = text_.find('\n', at_);
        if (end == std::string_view::npos || (newline != std::string_view::npos && newline < end))
          throw ParseError(line_, "a path '<' without its '>'");
        token.kind = Token::Kind::path;
        token.text = std::string(text_.substr(at_ + 1, end - at_ - 1));
        at_ = end + 1;
      } else if (std::string_view("()[]{}=,:.;").find(c) != std::string_view::npos) {
        token.kind = Token::Kind::punctuation;
        token.text = std::string(1, c);
        ++at_;
      } else {
        throw ParseError(line_, fmt::format("unexpected character '{}'", c));
      }
      out.push_back(std::move(token));
    }
  }

 private:
  void skip_space() {
    while (at_ < text_.size()) {
      char c = text_[at_];
      if (c == '\n') {
        ++line_;
        ++at_;
      } else if (std::isspace(static_cast<unsigned char>(c))) {
        ++at_;
      } else if (c == '#') {
        while (at_ < text_.size() && text_[at_] != '\n') ++at_;
      } else {
        return;
      }
    }
  }

  void lex_number(Token& token) {
    size_t begin = at_;
    if (text_[at_] == '-' || text_[at_] == '+') ++at_;
    // inf and nan, signed or not.
    for (std::string_view word : {"inf", "nan"})
      if (text_.substr(at_, word.size()) == word) {
        at_ += word.size();
        token.kind = Token::Kind::number;
        token.text = std::string(text_.substr(begin, at_ - begin));
        token.number = std::stod(token.text);
        return;
      }
    size_t digits = 0;
    while (at_ < text_.size() && std::isdigit(static_cast<unsigned char>(text_[at_]))) ++at_, ++digits;
    if (at_ < text_.size() && text_[at_] == '.') {
      ++at_;
      while (at_ < text_.size() && std::isdigit(static_cast<unsigned char>(text_[at_]))) ++at_, ++digits;
    }
    if (digits == 0) throw ParseError(line_, fmt::format("'{}' is not a number", text_.substr(begin, at_ - begin + 1)));
    if (at_ < text_.size() && (text_[at_] == 'e' || text_[at_] == 'E')) {
      ++at_;
      if (at_ < text_.size() && (text_[at_] == '-' || text_[at_] == '+')) ++at_;
      size_t exponent = 0;
      while (at_ < text_.size() && std::isdigit(static_cast<unsigned char>(text_[at_]))) ++at_, ++exponent;
      if (exponent == 0) throw ParseError(line_, "a number's exponent has no digits");
    }
    if (at_ < text_.size() &&
        (std::isalnum(static_cast<unsigned char>(text_[at_])) || text_[at_] == '_' || text_[at_] == '.'))
      throw ParseError(line_, fmt::format("'{}' is not a number", text_.substr(begin, at_ - begin + 1)));
    token.kind = Token::Kind::number;
    token.text = std::string(text_.substr(begin, at_ - begin));
    const char* first = token.text.data() + (token.text[0] == '+' ? 1 : 0);
    auto [end, error] = std::from_chars(first, token.text.data() + token.text.size(), token.number);
    if (error != std::errc() || end != token.text.data() + token.text.size())
      throw ParseError(line_, fmt::format("'{}' is not a number", token.text));
  }

  void lex_string(Token& token) {
    char quote = text_[at_];
    bool triple = text_.substr(at_, 3) == std::string(3, quote);
    at_ += triple ? 3 : 1;
    int start_line = line_;
    std::string value;
    for (;;) {
      if (at_ >= text_.size()) throw ParseError(start_line, "a string without its closing quote");
      char c = text_[at_];
      if (triple ? text_.substr(at_, 3) == std::string(3, quote) : c == quote) {
        at_ += triple ? 3 : 1;
        break;
      }
      if (c == '\n') {
        if (!triple) throw ParseError(start_line, "a string without its closing quote");
        ++line_;
      }
      if (c == '\\' && at_ + 1 < text_.size()) {
        char escaped = text_[++at_];
        value += escaped == 'n' ? '\n' : escaped == 't' ? '\t' : escaped;
        ++at_;
        continue;
      }
      value += c;
      ++at_;
    }
    token.kind = Token::Kind::string;
    token.text = std::move(value);
  }

  void lex_asset(Token& token) {
    bool triple = text_.substr(at_, 3) == "@@@";
    size_t begin = at_ + (triple ? 3 : 1);
    size_t end = text_.find(triple ? "@@@" : "@", begin);
    size_t newline = text_.find('\n', begin);
    if (end == std::string_view::npos || (newline != std::string_view::npos && newline < end))
      throw ParseError(line_, "an asset path without its closing '@'");
    token.kind = Token::Kind::asset;
    token.text = std::string(text_.substr(begin, end - begin));
    at_ = end + (triple ? 3 : 1);
  }

  std::string_view text_;
  size_t at_ = 0;
  int line_;
};

class Parser {
 public:
  explicit Parser(std::vector<Token> tokens) : tokens_(std::move(tokens)) {}

  void layer(Layer& out) {
    if (is("(")) out.metadata = metadata_block("doc");
    while (!at_end()) out.prims.push_back(prim());
  }

 private:
  const Token& peek(size_t ahead = 0) const { return tokens_[std::min(at_ + ahead, tokens_.size() - 1)]; }
  bool at_end() const { return peek().kind == Token::Kind::end; }
  bool is(std::string_view punctuation, size_t ahead = 0) const {
    return peek(ahead).kind == Token::Kind::punctuation && peek(ahead).text == punctuation;
  }
  bool is_word(std::string_view word) const { return peek().kind == Token::Kind::identifier && peek().text == word; }
  [[noreturn]] void fail(const std::string& message) const { throw ParseError(peek().line, message); }
  std::string describe(const Token& token) const {
    if (token.kind == Token::Kind::end) return "the end of the file";
    if (token.kind == Token::Kind::string) return "a string";
    return "'" + token.text + "'";
  }
  void expect(std::string_view punctuation, std::string_view where) {
    if (!is(punctuation)) fail(fmt::format("expected '{}' {}, found {}", punctuation, where, describe(peek())));
    ++at_;
  }
  std::string identifier(std::string_view what) {
    if (peek().kind != Token::Kind::identifier) fail(fmt::format("expected {}, found {}", what, describe(peek())));
    return tokens_[at_++].text;
  }
  // NAME[:NAMESPACE...]
  std::string namespaced(std::string_view what) {
    std::string name = identifier(what);
    while (is(":") && peek(1).kind == Token::Kind::identifier) {
      at_ += 1;
      name += ":" + identifier(what);
    }
    return name;
  }

  // '(' { string | [listop] KEY = VALUE } ')', entries separated by line breaks or ';'. A bare string is
  // the layer's documentation, a prim's or property's comment: it is kept under `string_key`.
  std::map<std::string, Value> metadata_block(const char* string_key = "comment") {
    expect("(", "to open metadata");
    std::map<std::string, Value> out;
    while (!is(")")) {
      if (at_end()) fail("metadata without its closing ')'");
      if (peek().kind == Token::Kind::string) {
        out[string_key] = value();
      } else {
        std::string key = identifier("a metadata key");
        if ((key == "prepend" || key == "append" || key == "delete" || key == "add" || key == "reorder") &&
            peek().kind == Token::Kind::identifier)
          key = identifier("a metadata key");
        if (is(":")) {
          --at_;
          key = namespaced("a metadata key");
        }
        expect("=", "after the metadata key '" + key + "'");
        out[key] = value();
      }
      if (is(";")) ++at_;
    }
    ++at_;
    return out;
  }

  Prim prim() {
    Prim out;
    out.line = peek().line;
    out.specifier = identifier("def, over or class");
    if (out.specifier != "def" && out.specifier != "over" && out.specifier != "class")
      throw ParseError(out.line, fmt::format("expected def, over or class, found '{}'", out.specifier));
    if (peek().kind == Token::Kind::identifier) {
      out.type = identifier("a prim type");
      while (is(".") && peek(1).kind == Token::Kind::identifier) {  // a schema's qualified name
        ++at_;
        out.type += "." + identifier("a prim type");
      }
    }
    if (peek().kind != Token::Kind::string)
      fail(fmt::format("expected the prim's name (a string), found {}", describe(peek())));
    const int name_line = peek().line;
    out.name = tokens_[at_++].text;
    if (out.name.empty()) throw ParseError(name_line, "a prim's name is empty");
    for (char c : out.name)
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_')
        throw ParseError(name_line, fmt::format("'{}' is not a prim name", out.name));
    if (is("(")) out.metadata = metadata_block();
    expect("{", "to open the prim '" + out.name + "'");
    while (!is("}")) {
      if (at_end()) throw ParseError(out.line, fmt::format("the prim '{}' has no closing '}}'", out.name));
      if (is_word("def") || is_word("over") || is_word("class")) {
        out.children.push_back(prim());
      } else {
        property(out);
      }
      if (is(";")) ++at_;
    }
    ++at_;
    return out;
  }

  // [custom] [uniform|varying|config] TYPE[[]] NAME[:NS...][.timeSamples|.connect] [= VALUE] [(metadata)],
  // or [custom] rel NAME [= VALUE] [(metadata)].
  void property(Prim& prim) {
    Attribute attribute;
    attribute.line = peek().line;
    if (is_word("reorder") && peek(1).kind == Token::Kind::identifier &&
        (peek(1).text == "nameChildren" || peek(1).text == "properties")) {
      at_ += 2;
      expect("=", "after reorder " + tokens_[at_ - 1].text);
      value();
      return;
    }
    // A list edit of a relationship's targets or an attribute's connections.
    if (is_word("add") || is_word("prepend") || is_word("append") || is_word("delete") || is_word("reorder")) ++at_;
    if (is_word("custom")) {
      attribute.custom = true;
      ++at_;
    }
    if (is_word("uniform") || is_word("varying") || is_word("config")) {
      attribute.uniform = peek().text == "uniform";
      ++at_;
    }
    attribute.type = identifier("an attribute's type");
    if (attribute.type != "rel" && !value_types().contains(attribute.type))
      throw ParseError(attribute.line, fmt::format("'{}' is not a USD value type", attribute.type));
    if (is("[")) {
      ++at_;
      expect("]", "after '[' in an array type");
      attribute.array = true;
    }
    attribute.name = namespaced("an attribute's name");
    std::string field;
    if (is(".")) {
      ++at_;
      field = identifier("timeSamples or connect");
      if (field != "timeSamples" && field != "connect")
        throw ParseError(attribute.line, fmt::format("'.{}' is not an attribute field", field));
    }
    if (is("=")) {
      ++at_;
      if (field == "timeSamples") {
        attribute.time_samples = time_samples();
      } else {
        attribute.value = value();
      }
    } else if (field == "timeSamples") {
      fail("time samples without '='");
    }
    if (is("(")) attribute.metadata = metadata_block();
    if (field == "connect") return;

    // One attribute for its default value and its time samples.
    for (auto& existing : prim.attributes)
      if (existing.name == attribute.name) {
        if (existing.type != attribute.type || existing.array != attribute.array)
          throw ParseError(attribute.line, fmt::format("'{}' was declared with another type on line {}", attribute.name,
                                                       existing.line));
        if (attribute.value) {
          if (existing.value)
            throw ParseError(attribute.line, fmt::format("'{}' has a second default value", attribute.name));
          existing.value = attribute.value;
        }
        if (!attribute.time_samples.empty()) {
          if (!existing.time_samples.empty())
            throw ParseError(attribute.line, fmt::format("'{}' has a second set of time samples", attribute.name));
          existing.time_samples = std::move(attribute.time_samples);
        }
        existing.metadata.merge(attribute.metadata);
        return;
      }
    prim.attributes.push_back(std::move(attribute));
  }

  // '{' { TIME ':' VALUE ',' } '}' (the last comma optional).
  std::vector<std::pair<double, Value>> time_samples() {
    expect("{", "to open time samples");
    std::vector<std::pair<double, Value>> out;
    while (!is("}")) {
      if (peek().kind != Token::Kind::number) fail(fmt::format("expected a time code, found {}", describe(peek())));
      double time = tokens_[at_++].number;
      if (!out.empty() && !(time > out.back().first)) fail(fmt::format("time code {} does not increase", time));
      expect(":", "after a time code");
      out.emplace_back(time, value());
      if (is(",")) {
        ++at_;
      } else if (!is("}")) {
        fail(fmt::format("expected ',' or '}}' after a time sample, found {}", describe(peek())));
      }
    }
    ++at_;
    return out;
  }

  Value value() {
    Value out;
    const Token& token = peek();
    switch (token.kind) {
      case Token::Kind::number:
        out.kind = Value::Kind::number;
        out.number = token.number;
        out.text = token.text;
        ++at_;
        return out;
      case Token::Kind::string:
        out.kind = Value::Kind::string;
        out.text = token.text;
        ++at_;
        return out;
      case Token::Kind::asset:
        out.kind = Value::Kind::asset;
        out.text = token.text;
        ++at_;
        return out;
      case Token::Kind::path:
        out.kind = Value::Kind::path;
        out.text = token.text;
        ++at_;
        return out;
      case Token::Kind::identifier:  // None, true, false, a token
        out.kind = Value::Kind::token;
        out.text = token.text;
        ++at_;
        return out;
      case Token::Kind::end:
        fail("expected a value, found the end of the file");
      case Token::Kind::punctuation:
        break;
    }
    if (is("(") || is("[")) {
      bool tuple = is("(");
      std::string close = tuple ? ")" : "]";
      out.kind = tuple ? Value::Kind::tuple : Value::Kind::array;
      ++at_;
      while (!is(close)) {
        out.items.push_back(value());
        if (is(",")) {
          ++at_;
        } else if (!is(close)) {
          fail(fmt::format("expected ',' or '{}' in {}, found {}", close, tuple ? "a tuple" : "an array",
                           describe(peek())));
        }
      }
      ++at_;
      if (tuple && out.items.empty()) fail("an empty tuple");
      return out;
    }
    if (is("{")) {  // a dictionary: { TYPE[[]] KEY = VALUE ... }
      out.kind = Value::Kind::dictionary;
      ++at_;
      while (!is("}")) {
        if (at_end()) fail("a dictionary without its closing '}'");
        std::string type = identifier("a dictionary entry's type");
        if (!value_types().contains(type)) fail(fmt::format("'{}' is not a USD value type", type));
        if (is("[")) {
          ++at_;
          expect("]", "after '[' in an array type");
        }
        std::string key;
        if (peek().kind == Token::Kind::string) {
          key = tokens_[at_++].text;
        } else {
          key = namespaced("a dictionary key");
        }
        expect("=", "after the dictionary key '" + key + "'");
        out.entries.emplace_back(key, value());
        if (is(";")) ++at_;
      }
      ++at_;
      return out;
    }
    fail(fmt::format("expected a value, found {}", describe(token)));
  }

  std::vector<Token> tokens_;
  size_t at_ = 0;
};

}  // namespace

const Attribute* Prim::attribute(std::string_view attribute_name) const {
  for (const auto& a : attributes)
    if (a.name == attribute_name) return &a;
  return nullptr;
}

const Prim* Prim::child(std::string_view child_name) const {
  for (const auto& c : children)
    if (c.name == child_name) return &c;
  return nullptr;
}

const Prim* Layer::prim(std::string_view path) const {
  if (path.empty() || path[0] != '/') return nullptr;
  const std::vector<Prim>* level = &prims;
  const Prim* found = nullptr;
  while (!path.empty()) {
    path.remove_prefix(1);
    size_t slash = path.find('/');
    std::string_view name = path.substr(0, slash);
    found = nullptr;
    for (const auto& p : *level)
      if (p.name == name) found = &p;
    if (!found) return nullptr;
    level = &found->children;
    path = slash == std::string_view::npos ? std::string_view() : path.substr(slash);
  }
  return found;
}

Expected<Layer> parse_usda(std::string_view text, const std::string& name) {
  Layer layer;
  size_t newline = text.find('\n');
  std::string_view header = text.substr(0, newline);
  if (!header.empty() && header.back() == '\r') header.remove_suffix(1);
  if (!header.starts_with("#usda "))
    return Error{fmt::format("{}:1: not a USD text layer (the first line is not '#usda VERSION')", name)};
  layer.version = std::string(header.substr(6));
  if (layer.version != "1.0") return Error{fmt::format("{}:1: USD text version '{}' is not 1.0", name, layer.version)};
  try {
    Lexer lexer(newline == std::string_view::npos ? std::string_view() : text.substr(newline + 1), 2);
    Parser(lexer.tokens()).layer(layer);
  } catch (const ParseError& error) {
    return Error{fmt::format("{}:{}: {}", name, error.line, error.what())};
  }
  return layer;
}

}  // namespace facewarp::usda

// Where a value stands in a JSON text (asv/json_position.hpp).
#include "asv/json_position.hpp"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <iterator>
#include <vector>

#include "asv/number_text.hpp"

namespace asv::json_position {

namespace {

bool is_identifier(const std::string& k) {
  if (k.empty()) return false;
  for (unsigned char c : k)
    if (!(std::isalnum(c) || c == '_')) return false;
  return true;
}

// Index of the last character of the token that ends before `consumed` bytes: the lexer reads one byte
// past a number, so step back over a delimiter or whitespace it may have read.
std::size_t token_end(const std::string& text, std::size_t consumed) {
  std::size_t i = std::min(consumed, text.size());
  while (i > 0) {
    char c = text[i - 1];
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == ',' || c == ']' || c == '}') {
      --i;
      continue;
    }
    break;
  }
  return i == 0 ? 0 : i - 1;
}

// Input iterator over the text that reports how many bytes the lexer has taken.
struct CountingIterator {
  using iterator_category = std::input_iterator_tag;
  using value_type = char;
  using difference_type = std::ptrdiff_t;
  using pointer = const char*;
  using reference = const char&;
  const char* p = nullptr;
  const char* base = nullptr;
  std::size_t* consumed = nullptr;
  reference operator*() const { return *p; }
  CountingIterator& operator++() {
    ++p;
    if (consumed) *consumed = static_cast<std::size_t>(p - base);
    return *this;
  }
  CountingIterator operator++(int) {
    CountingIterator old = *this;
    ++*this;
    return old;
  }
  bool operator==(const CountingIterator& o) const { return p == o.p; }
  bool operator!=(const CountingIterator& o) const { return p != o.p; }
};

// SAX handler: builds the ordered document and the line of each field; stops at the first problem.
class LocatingSax {
 public:
  using number_integer_t = ojson::number_integer_t;
  using number_unsigned_t = ojson::number_unsigned_t;
  using number_float_t = ojson::number_float_t;
  using string_t = ojson::string_t;
  using binary_t = ojson::binary_t;

  LocatingSax(const std::string& text, const std::string& file, const std::size_t& consumed)
      : text_(text), file_(file), consumed_(consumed) {}

  ojson root;
  std::map<std::string, int> lines;  // field path -> line of its key (members) or its first byte (elements)
  std::string error;

  bool null() { return put(nullptr); }
  bool boolean(bool v) { return put(v); }
  bool number_integer(number_integer_t v) { return put(v); }
  bool number_unsigned(number_unsigned_t v) { return put(v); }
  bool number_float(number_float_t v, const string_t&) { return put(v); }
  bool string(string_t& v) { return put(v); }
  bool binary(binary_t& v) { return put(ojson::binary(v)); }
  bool start_object(std::size_t) { return open(ojson::object()); }
  bool start_array(std::size_t) { return open(ojson::array()); }
  bool end_object() { return close(); }
  bool end_array() { return close(); }

  bool key(string_t& k) {
    Frame& f = stack_.back();
    std::string path = member_path(f.path, k);
    int line = line_of(text_, token_end(text_, consumed_));
    if (f.value->contains(k)) {
      error = file_ + ":" + std::to_string(line) + ": " + path + ": duplicate key (first at line " +
              std::to_string(lines[path]) + "); each key may appear once in an object";
      return false;
    }
    lines[path] = line;
    key_ = k;
    return true;
  }

  bool parse_error(std::size_t position, const std::string& last_token, const nlohmann::detail::exception& ex) {
    if (ex.id == 406) {  // out_of_range: a number that overflows a double (e.g. 1e999)
      std::size_t end = token_end(text_, position);
      std::size_t begin = end;
      while (begin > 0 && std::strchr("0123456789+-.eE", text_[begin - 1]) != nullptr) --begin;
      std::string field = next_path();
      error = file_ + ":" + std::to_string(line_of(text_, begin)) + ":" + std::to_string(column_of(text_, begin)) +
              ": " + (field.empty() ? std::string("top level") : field) + ": number " + last_token +
              " is out of range (it overflows a double to infinity); numbers must be finite";
      return false;
    }
    // The byte at `position - 1` is the one the lexer stopped at.
    std::size_t at = position == 0 ? 0 : position - 1;
    std::string what = ex.what();
    std::size_t c = what.find("column ");
    std::size_t colon = c == std::string::npos ? std::string::npos : what.find(": ", c);
    std::string detail = colon == std::string::npos ? what : what.substr(colon + 2);
    const std::string prefix = "syntax error ";
    if (detail.compare(0, prefix.size(), prefix) == 0) detail = detail.substr(prefix.size());
    // The word the lexer stopped in: NaN, Infinity, -inf ... are not JSON.
    std::size_t wb = std::min(at, text_.size()), we = wb;
    while (wb > 0 &&
           (std::isalpha(static_cast<unsigned char>(text_[wb - 1])) || text_[wb - 1] == '-' || text_[wb - 1] == '+'))
      --wb;
    while (we < text_.size() && std::isalpha(static_cast<unsigned char>(text_[we]))) ++we;
    std::string word = text_.substr(wb, we - wb);
    std::transform(word.begin(), word.end(), word.begin(), [](unsigned char ch) { return std::tolower(ch); });
    std::string hint;
    if (word.find("nan") != std::string::npos || word.find("inf") != std::string::npos)
      hint = " (JSON has no NaN or Infinity: every number must be finite)";
    else if (at < text_.size() && text_[at] == '/')
      hint = " (JSON has no comments: put remarks in \"description\")";
    else if (at < text_.size() && (text_[at] == '}' || text_[at] == ']') && prev_significant(at) == ',')
      hint = " (JSON allows no ',' after the last member or element)";
    else if (detail.find("; expected '}'") != std::string::npos || detail.find("; expected ']'") != std::string::npos)
      hint = " (is a ',' missing before it?)";
    error = file_ + ":" + std::to_string(line_of(text_, at)) + ":" + std::to_string(column_of(text_, at)) +
            ": syntax error: " + detail + hint;
    return false;
  }

 private:
  struct Frame {
    ojson* value;
    std::string path;
  };

  // The last character before index i that is not whitespace (0 if none).
  char prev_significant(std::size_t i) const {
    while (i > 0) {
      char ch = text_[--i];
      if (ch != ' ' && ch != '\t' && ch != '\n' && ch != '\r') return ch;
    }
    return 0;
  }

  // Path of the value about to be stored.
  std::string next_path() const {
    if (stack_.empty()) return "";
    const Frame& f = stack_.back();
    if (f.value->is_array()) return element_path(f.path, f.value->size());
    return member_path(f.path, key_);
  }

  // Stores v where the parser is; returns its slot. Pointers to open containers stay valid: only the
  // innermost open container grows.
  ojson* store(ojson v, std::string* path_out) {
    std::string path = next_path();
    if (stack_.empty()) {
      lines[path] = line_of(text_, token_end(text_, consumed_));
      root = std::move(v);
      if (path_out) *path_out = path;
      return &root;
    }
    ojson& parent = *stack_.back().value;
    ojson* slot;
    if (parent.is_array()) {
      lines[path] = line_of(text_, token_end(text_, consumed_));
      parent.push_back(std::move(v));
      slot = &parent.back();
    } else {
      slot = &parent[key_];
      *slot = std::move(v);
    }
    if (path_out) *path_out = path;
    return slot;
  }
  bool put(ojson v) {
    store(std::move(v), nullptr);
    return true;
  }
  bool open(ojson v) {
    std::string path;
    ojson* slot = store(std::move(v), &path);
    stack_.push_back({slot, path});
    return true;
  }
  bool close() {
    stack_.pop_back();
    return true;
  }

  const std::string& text_;
  const std::string& file_;
  const std::size_t& consumed_;
  std::vector<Frame> stack_;
  std::string key_;
};

}  // namespace

// Field paths: "dt", "commands[2].vx"; odd keys are quoted: commands[0]["two words"].
std::string member_path(const std::string& parent, const std::string& key) {
  std::string seg = is_identifier(key) ? key : "[" + ojson(key).dump(-1, ' ', true) + "]";
  if (parent.empty()) return seg;
  return is_identifier(key) ? parent + "." + seg : parent + seg;
}
std::string element_path(const std::string& parent, std::size_t i) { return parent + "[" + std::to_string(i) + "]"; }

// Line (1-based) of the byte at index i.
int line_of(const std::string& text, std::size_t i) {
  i = std::min(i, text.size());
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(i), '\n'));
}
int column_of(const std::string& text, std::size_t i) {
  i = std::min(i, text.size());
  std::size_t nl = i == 0 ? std::string::npos : text.rfind('\n', i - 1);
  return static_cast<int>(nl == std::string::npos ? i + 1 : i - nl);
}

int line_for(const std::map<std::string, int>& lines, std::string field) {
  while (true) {
    auto it = lines.find(field);
    if (it != lines.end()) return it->second;
    if (field.empty()) return 0;
    std::size_t cut = field.find_last_of(".[");
    field = cut == std::string::npos ? std::string() : field.substr(0, cut);
  }
}

LocatedJson parse(const std::string& text, const std::string& file) {
  std::size_t consumed = 0;
  LocatingSax sax(text, file, consumed);
  CountingIterator first{text.data(), text.data(), &consumed};
  CountingIterator last{text.data() + text.size(), text.data(), nullptr};
  LocatedJson out;
  if (!ojson::sax_parse(first, last, &sax))
    out.error = sax.error.empty() ? file + ": the file could not be parsed as JSON" : sax.error;
  out.root = std::move(sax.root);
  out.lines = std::move(sax.lines);
  return out;
}

const char* type_name(const ojson& v) {
  switch (v.type()) {
    case ojson::value_t::object:
      return "an object";
    case ojson::value_t::array:
      return "an array";
    case ojson::value_t::string:
      return "a string";
    case ojson::value_t::boolean:
      return "a boolean";
    case ojson::value_t::null:
      return "null";
    case ojson::value_t::number_integer:
    case ojson::value_t::number_unsigned:
    case ojson::value_t::number_float:
      return "a number";
    default:
      return "a value";
  }
}

// "a string \"fast\"", "an array", "a number 3"
std::string describe(const ojson& v) {
  std::string s = type_name(v);
  if (v.is_primitive() && !v.is_null()) {
    std::string d = v.is_number() ? number_text(v.get<double>()) : v.dump(-1, ' ', true);
    if (d.size() > 40) d = d.substr(0, 37) + "...";
    s += " " + d;
  }
  return s;
}

}  // namespace asv::json_position

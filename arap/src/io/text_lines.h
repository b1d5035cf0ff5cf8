#pragma once
// A strict line-by-line tokenizer for the text formats (OBJ, OFF, ASCII PLY and STL). Every failure
// throws arap::Error as "FILE: line N: what".
#include <cstddef>
#include <string>
#include <string_view>
#include <type_traits>

namespace arap::io {

class TextLines {
 public:
  // `comment` starts a comment that runs to the end of the line ('\0' for none).
  // `first_line` numbers the text's first line (a PLY body follows its header).
  TextLines(std::string_view text, std::string name, char comment = '#', std::size_t first_line = 1);

  // Moves to the next line holding a token; false at the end of the text.
  bool next_line();
  // The next whitespace-separated token of the current line; false when the line has no more.
  bool next_token(std::string_view& token);
  bool line_has_more();
  // The unread rest of the current line, without its comment.
  std::string_view rest_of_line() const;

  // Number parsing. `what` names the value in a failure: a string, or a callable that returns one (so
  // that the hot loops format a message only when something is wrong).
  enum class Parse { ok, not_a_number, out_of_range, not_finite };
  static Parse to_double(std::string_view token, double& value);
  static Parse to_integer(std::string_view token, long long& value);

  template <class What>
  double parse_double(std::string_view token, const What& what) const {
    double value = 0.0;
    if (const Parse p = to_double(token, value); p != Parse::ok) fail_parse(p, token, describe(what), false);
    return value;
  }
  template <class What>
  long long parse_integer(std::string_view token, const What& what) const {
    long long value = 0;
    if (const Parse p = to_integer(token, value); p != Parse::ok) fail_parse(p, token, describe(what), true);
    return value;
  }
  template <class What>
  std::string_view expect_token(const What& what) {
    std::string_view token;
    if (!next_token(token)) fail_missing(describe(what));
    return token;
  }
  template <class What>
  double expect_double(const What& what) {
    return parse_double(expect_token(what), what);
  }
  template <class What>
  long long expect_integer(const What& what) {
    return parse_integer(expect_token(what), what);
  }

  template <class What>
  static std::string describe(const What& what) {
    if constexpr (std::is_invocable_v<const What&>) return what();
    else return std::string(what);
  }

  std::size_t line_number() const { return line_number_; }
  // Bytes not yet read, from the start of the next line on.
  std::size_t bytes_left() const { return text_.size() - next_; }
  const std::string& name() const { return name_; }

  [[noreturn]] void fail(std::string_view what) const;
  [[noreturn]] void fail_parse(Parse p, std::string_view token, const std::string& what, bool integer) const;
  [[noreturn]] void fail_missing(const std::string& what) const;

 private:
  std::string_view text_;
  std::string name_;
  char comment_;
  std::size_t next_ = 0;         // start of the line after the current one
  std::string_view line_;        // the current line, comment removed
  std::size_t cursor_ = 0;       // position within line_
  std::size_t line_number_ = 0;  // 1-based number of the current line
};

// Fails on bytes that no text mesh file holds (NUL and other control characters), so that a binary file
// under a text extension gets "binary data" instead of a confusing parse error.
void require_text(std::string_view text, const std::string& name, std::size_t limit = std::string_view::npos);

}  // namespace arap::io

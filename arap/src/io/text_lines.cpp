#include "text_lines.h"

#include <fmt/format.h>
#include <charconv>
#include <cmath>

#include "arap/error.h"

namespace arap::io {

namespace {
bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }
}  // namespace

TextLines::TextLines(std::string_view text, std::string name, char comment, std::size_t first_line)
    : text_(text), name_(std::move(name)), comment_(comment), line_number_(first_line - 1) {}

bool TextLines::next_line() {
  while (next_ < text_.size()) {
    const std::size_t end = text_.find('\n', next_);
    const std::size_t stop = end == std::string_view::npos ? text_.size() : end;
    line_ = text_.substr(next_, stop - next_);
    next_ = end == std::string_view::npos ? text_.size() : end + 1;
    ++line_number_;
    if (comment_ != '\0') {
      const std::size_t hash = line_.find(comment_);
      if (hash != std::string_view::npos) line_ = line_.substr(0, hash);
    }
    cursor_ = 0;
    if (line_has_more()) return true;
  }
  line_ = {};
  cursor_ = 0;
  return false;
}

bool TextLines::line_has_more() {
  while (cursor_ < line_.size() && is_space(line_[cursor_])) ++cursor_;
  return cursor_ < line_.size();
}

bool TextLines::next_token(std::string_view& token) {
  if (!line_has_more()) return false;
  const std::size_t start = cursor_;
  while (cursor_ < line_.size() && !is_space(line_[cursor_])) ++cursor_;
  token = line_.substr(start, cursor_ - start);
  return true;
}

std::string_view TextLines::rest_of_line() const { return line_.substr(std::min(cursor_, line_.size())); }

TextLines::Parse TextLines::to_double(std::string_view token, double& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec == std::errc::result_out_of_range) return Parse::out_of_range;
  if (ec != std::errc() || ptr != token.data() + token.size() || token.empty()) return Parse::not_a_number;
  return std::isfinite(value) ? Parse::ok : Parse::not_finite;
}

TextLines::Parse TextLines::to_integer(std::string_view token, long long& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec == std::errc::result_out_of_range) return Parse::out_of_range;
  if (ec != std::errc() || ptr != token.data() + token.size() || token.empty()) return Parse::not_a_number;
  return Parse::ok;
}

void TextLines::fail_parse(Parse p, std::string_view token, const std::string& what, bool integer) const {
  switch (p) {
    case Parse::out_of_range: fail(fmt::format("{} '{}' is out of range", what, token));
    case Parse::not_finite: fail(fmt::format("{} is '{}' (values must be finite)", what, token));
    default: fail(fmt::format("{} '{}' is not {}", what, token, integer ? "an integer" : "a number"));
  }
}

void TextLines::fail_missing(const std::string& what) const { fail(fmt::format("expected {}, found the end of the line", what)); }

void TextLines::fail(std::string_view what) const { throw Error(fmt::format("{}: line {}: {}", name_, line_number_, what)); }

void require_text(std::string_view text, const std::string& name, std::size_t limit) {
  const std::size_t n = std::min(limit, text.size());
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 && c != '\n' && c != '\r' && c != '\t' && c != '\f' && c != '\v')
      throw Error(fmt::format("{}: byte {}: binary data (control byte 0x{:02x}) in a text file", name, i, c));
  }
}

}  // namespace arap::io

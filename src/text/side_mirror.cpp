#include "text/side_mirror.h"

#include <cctype>
#include <string_view>

namespace stmc::text {
namespace {

bool is_letter(char c) {
  return std::isalpha(static_cast<unsigned char>(c)) != 0;
}

std::string lower(std::string_view w) {
  std::string s(w);
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// `to` in the case pattern of `like`.
std::string recase(const std::string& to, std::string_view like) {
  bool all_upper = like.size() > 1, first_upper = false;
  for (size_t i = 0; i < like.size(); ++i) {
    const bool up = std::isupper(static_cast<unsigned char>(like[i])) != 0;
    if (i == 0) first_upper = up;
    if (!up) all_upper = false;
  }
  std::string out = to;
  if (all_upper) {
    for (char& c : out) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  } else if (first_upper && !out.empty()) {
    out[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(out[0])));
  }
  return out;
}

const char* swap_word(const std::string& w) {
  if (w == "left") return "right";
  if (w == "right") return "left";
  if (w == "leftward") return "rightward";
  if (w == "rightward") return "leftward";
  if (w == "leftwards") return "rightwards";
  if (w == "rightwards") return "leftwards";
  if (w == "clockwise") return "counterclockwise";
  if (w == "counterclockwise" || w == "anticlockwise") return "clockwise";
  return nullptr;
}

}  // namespace

std::string mirror_side_words(const std::string& text) {
  std::string out;
  out.reserve(text.size() + 8);
  size_t i = 0;
  while (i < text.size()) {
    if (!is_letter(text[i])) {
      out += text[i++];
      continue;
    }
    size_t j = i;
    while (j < text.size() && is_letter(text[j])) ++j;
    const std::string_view word(text.data() + i, j - i);
    const std::string w = lower(word);
    // "counter-clockwise", "counter clockwise", "anti-clockwise": one word with its separator.
    if ((w == "counter" || w == "anti") && j < text.size() && (text[j] == '-' || text[j] == ' ')) {
      size_t k = j + 1;
      size_t e = k;
      while (e < text.size() && is_letter(text[e])) ++e;
      if (lower(std::string_view(text.data() + k, e - k)) == "clockwise") {
        out += recase("clockwise", word);
        i = e;
        continue;
      }
    }
    const char* swapped = swap_word(w);
    out += swapped ? recase(swapped, word) : std::string(word);
    i = j;
  }
  return out;
}

}  // namespace stmc::text

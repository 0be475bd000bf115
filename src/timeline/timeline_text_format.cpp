// Reader and writer of the reference's text format (spec §1). The reader accepts exactly what
// read_timelines accepts and rejects the rest with a reason; see docs/timeline-format.md.
#include "timeline/timeline_text_format.h"

#include <algorithm>
#include <cmath>

#include "core/json_input.h"
#include "core/py_text.h"
#include "stmc/error.h"
#include "timeline/timeline_messages.h"

namespace stmc::timeline {

namespace {

struct Line {
  std::string_view text;  // without its line ending
  bool has_newline = false;
  int number = 0;     // 1-based
  size_t offset = 0;  // byte offset of the line in the file
};

// Python's universal newlines: "\r\n", "\r" and "\n" all end a line.
std::vector<Line> split_lines(std::string_view s) {
  std::vector<Line> lines;
  size_t begin = 0;
  int number = 1;
  size_t i = 0;
  while (i < s.size()) {
    if (s[i] == '\n' || s[i] == '\r') {
      lines.push_back(Line{s.substr(begin, i - begin), true, number++, begin});
      i += (s[i] == '\r' && i + 1 < s.size() && s[i + 1] == '\n') ? 2 : 1;
      begin = i;
    } else {
      ++i;
    }
  }
  if (begin < s.size()) lines.push_back(Line{s.substr(begin), false, number, begin});
  return lines;
}

std::vector<std::string_view> split_hash(std::string_view s) {
  std::vector<std::string_view> out;
  size_t begin = 0;
  for (size_t i = 0; i <= s.size(); ++i) {
    if (i == s.size() || s[i] == '#') {
      out.push_back(core::py_strip(s.substr(begin, i - begin)));
      begin = i + 1;
    }
  }
  return out;
}

std::string lower_ascii(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return out;
}

double parse_time(std::string_view field, const char* name, const std::string& at) {
  double v = 0.0;
  switch (core::py_parse_float(field, &v)) {
    case core::FloatParse::kOk:
      return v;
    case core::FloatParse::kNotFinite:
      throw_invalid(at + name + " time \"" + core::excerpt(field) +
                    "\" is not a finite number; write seconds, e.g. 2.5");
    case core::FloatParse::kNotANumber:
      break;
  }
  if (field.empty()) {
    throw_invalid(at + "the " + name +
                  " time is empty; write seconds, e.g. `walk # 0 # 2.5 # legs`");
  }
  throw_invalid(at + name + " time \"" + core::excerpt(field) +
                "\" is not a number; write seconds, e.g. 2.5");
}

}  // namespace

std::string unknown_body_part_message(const std::string& name) {
  std::string msg;
  if (name.empty()) {
    msg = "empty body-part name (a trailing '#' or two '#' in a row); remove the extra '#'";
  } else {
    msg = "body part \"" + core::excerpt(name, 60) + "\" is unknown";
    const std::string lower = lower_ascii(name);
    if (lower != name && body_part_from_name(lower)) {
      msg += "; names are case-sensitive: write \"" + lower + "\"";
      return msg;
    }
  }
  msg +=
      "; use one of: left arm, right arm, legs, head, spine "
      "(aliases: torso, neck, left hand, right hand, left leg, right leg)";
  return msg;
}

std::vector<Timeline> parse_text_timelines(std::string_view content, const std::string& label) {
  if (content.size() >= 3 && content.substr(0, 3) == "\xEF\xBB\xBF") content.remove_prefix(3);
  const std::vector<Line> lines = split_lines(content);
  std::vector<Timeline> out;
  Timeline cur;
  const auto flush = [&] {
    if (cur.intervals.empty()) return;
    if (static_cast<int>(out.size()) >= kMaxTimelinesPerFile) {
      throw_invalid(label + ": more than " + std::to_string(kMaxTimelinesPerFile) +
                    " timelines in one file; split the file");
    }
    cur.source = label;
    cur.index = static_cast<int>(out.size());
    cur.first_line = cur.intervals[0].line;
    assign_tracks_greedy(cur);
    out.push_back(std::move(cur));
    cur = Timeline{};
  };
  for (const Line& line : lines) {
    const std::string at = label + ":" + std::to_string(line.number) + ": ";
    if (auto bad = core::find_invalid_utf8(line.text)) {
      throw_invalid(at + "invalid UTF-8 at byte " + std::to_string(*bad + 1) +
                    " of the line (file offset " + std::to_string(line.offset + *bad) +
                    "); save the file as UTF-8");
    }
    // The reference: `if line == "\n"` separates timelines (repeated ones are skipped).
    if (line.text.empty()) {
      if (line.has_newline) flush();
      continue;
    }
    const std::string_view stripped = core::py_strip(line.text);
    if (stripped.empty()) {
      throw_invalid(at +
                    "the line contains only whitespace; a separator between timelines must "
                    "be an empty line: remove the spaces or tabs");
    }
    const std::vector<std::string_view> f = split_hash(stripped);
    if (f.size() < 3) {
      throw_invalid(
          at + "the line has " + std::to_string(f.size()) + (f.size() == 1 ? " field" : " fields") +
          " but needs at least `text # start_seconds # end_seconds` (then its body parts); "
          "`text # duration` lines are not timelines");
    }
    TimelineInterval it;
    it.text = std::string(f[0]);
    it.start = parse_time(f[1], "start", at);
    it.end = parse_time(f[2], "end", at);
    for (size_t k = 3; k < f.size(); ++k) {
      const auto bp = body_part_from_name(f[k]);
      if (!bp) throw_invalid(at + unknown_body_part_message(std::string(f[k])));
      it.bodyparts |= body_part_bit(*bp);
    }
    it.line = line.number;
    it.location = label + ":" + std::to_string(line.number);
    cur.intervals.push_back(std::move(it));
  }
  flush();
  return out;
}

}  // namespace stmc::timeline

namespace stmc {

std::string write_timelines_text(const std::vector<Timeline>& timelines,
                                 const TextWriteOptions& options) {
  const auto time = [&](double x) {
    if (options.truncate_to_centiseconds) x = std::trunc(x * 100) / 100;
    return core::py_float_repr(x);
  };
  std::string out;
  for (const Timeline& tl : timelines) {
    for (const TimelineInterval& it : tl.intervals) {
      if (it.text.find_first_of("#\r\n") != std::string::npos) {
        throw_invalid(timeline::where(tl, static_cast<size_t>(&it - tl.intervals.data())) +
                      ": the text contains '#' or a line break, which the text format cannot hold; "
                      "save as JSON instead");
      }
      out += it.text + " # " + time(it.start) + " # " + time(it.end);
      for (const std::string& name : body_part_names(it.bodyparts, /*alphabetical=*/true)) {
        out += " # " + name;
      }
      out += "\n";
    }
    out += "\n";
  }
  return out;
}

}  // namespace stmc

#include "reports/failure_reasons.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <map>

namespace autogyro::reports {
namespace {

// A reason cut into text and numbers: text[0] num[0] text[1] num[1] ... text[n].
struct Parsed {
  std::vector<std::string> text;
  std::vector<std::string> numbers;  // as written
};

bool starts_number(const std::string& s, std::size_t at) {
  if (std::isdigit(static_cast<unsigned char>(s[at]))) {
    // Not a digit inside a word (rotor_2, e1): only after a non-alphanumeric character.
    return at == 0 || !(std::isalnum(static_cast<unsigned char>(s[at - 1])) || s[at - 1] == '_');
  }
  return s[at] == '-' && at + 1 < s.size() && std::isdigit(static_cast<unsigned char>(s[at + 1])) &&
         (at == 0 || s[at - 1] == ' ' || s[at - 1] == '(' || s[at - 1] == '[');
}

Parsed parse(const std::string& reason) {
  Parsed parsed;
  std::string text;
  std::size_t at = 0;
  while (at < reason.size()) {
    if (!starts_number(reason, at)) {
      text += reason[at++];
      continue;
    }
    char* end = nullptr;
    std::strtod(reason.c_str() + at, &end);
    const std::size_t length = static_cast<std::size_t>(end - (reason.c_str() + at));
    if (length == 0) {
      text += reason[at++];
      continue;
    }
    parsed.text.push_back(text);
    text.clear();
    parsed.numbers.push_back(reason.substr(at, length));
    at += length;
  }
  parsed.text.push_back(text);
  return parsed;
}

std::string skeleton(const Parsed& parsed) {
  std::string key;
  for (std::size_t k = 0; k < parsed.text.size(); ++k) {
    key += parsed.text[k];
    if (k < parsed.numbers.size()) key += '\x1f';
  }
  return key;
}

}  // namespace

std::vector<FailureReasonGroup> group_failure_reasons(const std::vector<std::pair<std::string, std::int64_t>>& reasons) {
  struct Group {
    Parsed first;
    std::vector<std::vector<std::string>> numbers;  // per reason
    std::vector<std::int64_t> runs;
    std::size_t order;
  };
  std::map<std::string, Group> groups;
  for (const auto& [reason, run] : reasons) {
    Parsed parsed = parse(reason);
    const std::string key = skeleton(parsed);
    auto [found, inserted] = groups.try_emplace(key);
    Group& group = found->second;
    if (inserted) {
      group.first = parsed;
      group.order = groups.size();
    }
    group.numbers.push_back(parsed.numbers);
    group.runs.push_back(run);
  }
  std::vector<const Group*> sorted;
  for (const auto& [key, group] : groups) sorted.push_back(&group);
  std::stable_sort(sorted.begin(), sorted.end(), [](const Group* a, const Group* b) {
    return a->runs.size() != b->runs.size() ? a->runs.size() > b->runs.size() : a->order < b->order;
  });
  std::vector<FailureReasonGroup> out;
  for (const Group* group : sorted) {
    FailureReasonGroup result;
    result.runs = group->runs;
    const Parsed& first = group->first;
    for (std::size_t k = 0; k < first.text.size(); ++k) {
      result.text += first.text[k];
      if (k >= first.numbers.size()) continue;
      double low = 0.0, high = 0.0;
      std::string low_text, high_text;
      bool same = true;
      for (std::size_t r = 0; r < group->numbers.size(); ++r) {
        const std::string& written = group->numbers[r][k];
        const double value = std::strtod(written.c_str(), nullptr);
        if (r == 0 || value < low) low = value, low_text = written;
        if (r == 0 || value > high) high = value, high_text = written;
        same = same && written == first.numbers[k];
      }
      result.text += same || low == high ? first.numbers[k] : low_text + "\u2013" + high_text;
    }
    out.push_back(std::move(result));
  }
  return out;
}

}  // namespace autogyro::reports

#include "sim/faultlink/fault_schedule.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace gaitlab::faultlink {
namespace {

constexpr double kUsPerS = 1e6;
// Times beyond a year are a typo, and they must stay far from int64 overflow once in microseconds.
constexpr double kMaxSeconds = 365.0 * 24 * 3600;

bool rate_like(FaultKind kind) { return kind != FaultKind::Pause && kind != FaultKind::Unplug; }

std::string quote_cut(std::string_view s) {
  // A schedule line is short; a huge one is cut so the message stays readable.
  constexpr size_t kShown = 80;
  return "'" + std::string(s.substr(0, kShown)) + (s.size() > kShown ? "...'" : "'");
}

double parse_number(std::string_view text, std::string_view what, std::string_view spec) {
  double v = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v)) {
    throw std::invalid_argument("fault " + quote_cut(spec) + ": " + std::string(what) + " " + quote_cut(text) +
                                " is not a number");
  }
  return v;
}

int64_t seconds_to_us(double s, std::string_view what, std::string_view spec) {
  if (s < 0.0 || s > kMaxSeconds) {
    throw std::invalid_argument("fault " + quote_cut(spec) + ": " + std::string(what) + " " + std::to_string(s) +
                                " s is outside 0.." + std::to_string(static_cast<int64_t>(kMaxSeconds)) + " s");
  }
  return static_cast<int64_t>(std::llround(s * kUsPerS));
}

FaultKind parse_kind(std::string_view name, std::string_view spec) {
  static constexpr FaultKind kAll[] = {FaultKind::Drop,  FaultKind::Flip,  FaultKind::Dup,
                                       FaultKind::Delay, FaultKind::Pause, FaultKind::Unplug};
  for (FaultKind k : kAll) {
    if (name == fault_name(k)) return k;
  }
  throw std::invalid_argument("fault " + quote_cut(spec) + ": unknown fault " + quote_cut(name) +
                              " (drop, flip, dup, delay, pause, unplug)");
}

}  // namespace

const char* fault_name(FaultKind kind) {
  switch (kind) {
    case FaultKind::Drop: return "drop";
    case FaultKind::Flip: return "flip";
    case FaultKind::Dup: return "dup";
    case FaultKind::Delay: return "delay";
    case FaultKind::Pause: return "pause";
    case FaultKind::Unplug: return "unplug";
  }
  return "?";
}

const char* direction_name(Direction dir) { return dir == Direction::ToNode ? "to_node" : "to_host"; }

const char* scope_name(Scope scope) {
  switch (scope) {
    case Scope::Both: return "both";
    case Scope::ToNode: return "to_node";
    case Scope::ToHost: return "to_host";
  }
  return "?";
}

bool Fault::applies_to(Direction dir) const {
  return scope == Scope::Both || (scope == Scope::ToNode) == (dir == Direction::ToNode);
}

void FaultSchedule::add(const Fault& f) {
  const std::string what = std::string(fault_name(f.kind));
  const bool probability = f.kind == FaultKind::Drop || f.kind == FaultKind::Flip || f.kind == FaultKind::Dup;
  if (probability && !(f.value >= 0.0 && f.value <= 1.0)) {
    throw std::invalid_argument(what + " probability " + std::to_string(f.value) + " is outside 0..1");
  }
  if (f.kind == FaultKind::Delay && !(f.value >= 0.0 && f.value <= kMaxDelayMs)) {
    throw std::invalid_argument("delay " + std::to_string(f.value) + " ms is outside 0.." +
                                std::to_string(static_cast<int>(kMaxDelayMs)) + " ms");
  }
  if (f.start_us < 0) throw std::invalid_argument(what + " starts at a negative time");
  if (f.duration_us <= 0) throw std::invalid_argument(what + " needs a duration > 0");
  if (!rate_like(f.kind) && f.duration_us == kForever) {
    throw std::invalid_argument(what + " needs a duration (for=SECONDS): a " + what + " for ever is a dead link");
  }
  if (f.kind == FaultKind::Unplug && f.scope != Scope::Both) {
    throw std::invalid_argument("unplug takes no direction: a cable is unplugged both ways");
  }
  faults_.push_back(f);
}

double FaultSchedule::value_at(FaultKind kind, Direction dir, int64_t t_us) const {
  const Fault* best = nullptr;
  for (const Fault& f : faults_) {
    if (f.kind != kind || !f.applies_to(dir) || !f.active_at(t_us)) continue;
    if (best == nullptr || f.start_us >= best->start_us) best = &f;
  }
  return best ? best->value : 0.0;
}

int64_t FaultSchedule::window_end(FaultKind kind, Direction dir, int64_t t_us) const {
  int64_t end = -1;
  // Each pass extends the window by the faults active at its current end, so chained windows
  // (one starting where another ends, or overlapping) are one.
  for (bool grew = true; grew;) {
    grew = false;
    const int64_t at = end < 0 ? t_us : end;
    for (const Fault& f : faults_) {
      if (f.kind == kind && f.applies_to(dir) && f.active_at(at) && f.end_us() > end) {
        end = f.end_us();
        grew = end != kForever;
      }
    }
  }
  return end;
}

std::vector<FaultTransition> FaultSchedule::transitions(int64_t from_us, int64_t to_us) const {
  std::vector<FaultTransition> out;
  for (size_t i = 0; i < faults_.size(); ++i) {
    const Fault& f = faults_[i];
    if (f.start_us > from_us && f.start_us <= to_us) out.push_back({f.start_us, true, i});
    if (f.end_us() != kForever && f.end_us() > from_us && f.end_us() <= to_us) out.push_back({f.end_us(), false, i});
  }
  // Ends before starts at the same instant: a window that ends where the next begins replugs
  // and unplugs again in that order.
  std::stable_sort(out.begin(), out.end(), [](const FaultTransition& a, const FaultTransition& b) {
    return a.at_us != b.at_us ? a.at_us < b.at_us : (!a.starts && b.starts);
  });
  return out;
}

int64_t FaultSchedule::next_transition_after(int64_t t_us) const {
  int64_t next = kForever;
  for (const Fault& f : faults_) {
    if (f.start_us > t_us) next = std::min(next, f.start_us);
    if (f.end_us() > t_us) next = std::min(next, f.end_us());
  }
  return next;
}

Fault parse_fault_spec(std::string_view spec) {
  const size_t colon = spec.find(':');
  if (colon == std::string_view::npos) {
    throw std::invalid_argument("fault " + quote_cut(spec) + ": expected T:KIND[=VALUE][,for=D][,dir=to-node|to-host]");
  }
  Fault f;
  f.start_us = seconds_to_us(parse_number(spec.substr(0, colon), "start time", spec), "start time", spec);
  std::string_view rest = spec.substr(colon + 1);
  bool first = true;
  bool has_value = false;
  while (!rest.empty() || first) {
    const size_t comma = rest.find(',');
    const std::string_view part = rest.substr(0, comma);
    rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
    const size_t eq = part.find('=');
    const std::string_view key = part.substr(0, eq);
    const std::string_view value = eq == std::string_view::npos ? std::string_view() : part.substr(eq + 1);
    if (first) {
      f.kind = parse_kind(key, spec);
      has_value = eq != std::string_view::npos;
      if (has_value) f.value = parse_number(value, fault_name(f.kind), spec);
      first = false;
    } else if (key == "for") {
      f.duration_us = seconds_to_us(parse_number(value, "for", spec), "for", spec);
    } else if (key == "dir") {
      if (value == "to-node") {
        f.scope = Scope::ToNode;
      } else if (value == "to-host") {
        f.scope = Scope::ToHost;
      } else {
        throw std::invalid_argument("fault " + quote_cut(spec) + ": dir " + quote_cut(value) + " is not to-node or to-host");
      }
    } else {
      throw std::invalid_argument("fault " + quote_cut(spec) + ": unknown field " + quote_cut(part) + " (for=, dir=)");
    }
  }
  if (rate_like(f.kind) && !has_value) {
    throw std::invalid_argument("fault " + quote_cut(spec) + ": " + fault_name(f.kind) + " needs a value (" +
                                fault_name(f.kind) + "=" + (f.kind == FaultKind::Delay ? "MS)" : "PROBABILITY)"));
  }
  if (!rate_like(f.kind) && has_value) {
    throw std::invalid_argument("fault " + quote_cut(spec) + ": " + fault_name(f.kind) +
                                " takes no value, only for=SECONDS");
  }
  try {
    FaultSchedule check;
    check.add(f);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("fault " + quote_cut(spec) + ": " + e.what());
  }
  return f;
}

std::vector<Fault> read_schedule_file(const std::string& path) {
  std::ifstream in(path);
  if (!std::filesystem::is_regular_file(path) || !in) throw std::invalid_argument("--schedule " + quote_cut(path) + ": cannot be read");
  std::vector<Fault> faults;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const size_t begin = line.find_first_not_of(" \t\r");
    if (begin == std::string::npos || line[begin] == '#') continue;
    const size_t end = line.find_last_not_of(" \t\r");
    try {
      faults.push_back(parse_fault_spec(std::string_view(line).substr(begin, end - begin + 1)));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(path + ":" + std::to_string(number) + ": " + e.what());
    }
  }
  return faults;
}

}  // namespace gaitlab::faultlink

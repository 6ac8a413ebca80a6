#include "kiwi/ident/capture.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <istream>
#include <ostream>
#include <sstream>

namespace kiwi::ident {

namespace {

constexpr const char* kHeader =
    "phase,period_s,voltage_1_v,voltage_2_v,voltage_3_v,current_1_a,current_2_a,current_3_a,"
    "encoder_1_counts,encoder_2_counts,encoder_3_counts";

constexpr std::array<Phase, 5> kPhases{Phase::commissioning, Phase::electrical, Phase::blocks, Phase::floor,
                                       Phase::validation};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream stream(line);
  while (std::getline(stream, field, ',')) {
    fields.push_back(field);
  }
  if (!line.empty() && line.back() == ',') {
    fields.emplace_back();
  }
  return fields;
}

}  // namespace

const char* phase_name(Phase phase) {
  switch (phase) {
    case Phase::commissioning:
      return "commissioning";
    case Phase::electrical:
      return "electrical";
    case Phase::blocks:
      return "blocks";
    case Phase::floor:
      return "floor";
    case Phase::validation:
      return "validation";
  }
  return "?";
}

std::vector<CaptureSample> Capture::phase(Phase which) const {
  std::vector<CaptureSample> out;
  for (const auto& sample : samples) {
    if (sample.phase == which) {
      out.push_back(sample);
    }
  }
  return out;
}

bool Capture::has_phase(Phase which) const {
  for (const auto& sample : samples) {
    if (sample.phase == which) {
      return true;
    }
  }
  return false;
}

void write_capture(std::ostream& out, const Capture& capture) {
  for (const auto& comment : capture.comments) {
    out << "# " << comment << '\n';
  }
  out << kHeader << '\n';
  out.precision(9);
  for (const auto& s : capture.samples) {
    out << phase_name(s.phase) << ',' << s.period_s;
    for (double v : s.voltage_v) {
      out << ',' << v;
    }
    for (double i : s.current_a) {
      out << ',' << i;
    }
    for (std::int32_t n : s.encoder_increment) {
      out << ',' << n;
    }
    out << '\n';
  }
}

Capture read_capture(std::istream& in, const std::string& name_for_messages) {
  Capture capture;
  std::string line;
  std::size_t line_number = 0;
  bool header_seen = false;
  const auto fail = [&](const std::string& reason) {
    throw CaptureError(name_for_messages + ":" + std::to_string(line_number) + ": " + reason);
  };
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') {
      line.pop_back();
    }
    if (line.empty()) {
      continue;
    }
    if (line.front() == '#') {
      capture.comments.push_back(line.size() > 2 ? line.substr(2) : std::string());
      continue;
    }
    if (!header_seen) {
      if (line != kHeader) {
        fail(std::string("expected the header '") + kHeader + "'");
      }
      header_seen = true;
      continue;
    }
    const auto fields = split(line);
    if (fields.size() != 11) {
      fail("expected 11 fields, found " + std::to_string(fields.size()));
    }
    CaptureSample sample;
    bool known = false;
    for (Phase p : kPhases) {
      if (fields[0] == phase_name(p)) {
        sample.phase = p;
        known = true;
      }
    }
    if (!known) {
      fail("unknown phase '" + fields[0] + "' (commissioning, electrical, blocks, floor or validation)");
    }
    const auto real = [&](const std::string& text, const char* what) {
      double value = 0.0;
      const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
      if (error != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) {
        fail(std::string(what) + " '" + text + "' is not a number");
      }
      return value;
    };
    sample.period_s = real(fields[1], "period_s");
    if (!(sample.period_s > 0.0)) {
      fail("period_s must be positive");
    }
    for (std::size_t w = 0; w < 3; ++w) {
      sample.voltage_v[w] = real(fields[2 + w], "voltage");
      sample.current_a[w] = real(fields[5 + w], "current");
      const std::string& text = fields[8 + w];
      std::int32_t count = 0;
      const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), count);
      if (error != std::errc() || end != text.data() + text.size()) {
        fail("encoder increment '" + text + "' is not a whole number");
      }
      sample.encoder_increment[w] = count;
    }
    capture.samples.push_back(sample);
  }
  if (!header_seen) {
    fail("no header: not a capture file");
  }
  return capture;
}

Capture load_capture(const std::string& path) {
  std::ifstream file(path);
  if (!file) {
    throw CaptureError(path + ": cannot open the capture file");
  }
  return read_capture(file, path);
}

void save_capture(const std::string& path, const Capture& capture) {
  std::ofstream file(path);
  if (!file) {
    throw CaptureError(path + ": cannot write the capture file");
  }
  write_capture(file, capture);
}

}  // namespace kiwi::ident

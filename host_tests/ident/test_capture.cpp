// Eigen and the standard headers before CppUTest (its leak checker redefines new).
#include <Eigen/Dense>
#include <array>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "CppUTest/TestHarness.h"
#include "kiwi/ident/capture.hpp"

TEST_GROUP(Capture){};

TEST(Capture, RoundTripsThroughCsv) {
  kiwi::ident::Capture capture;
  capture.comments.push_back("bench run");
  kiwi::ident::CaptureSample s;
  s.phase = kiwi::ident::Phase::floor;
  s.period_s = 1e-3;
  s.voltage_v = {1.25, -2.5, 0.0};
  s.current_a = {0.125, -0.25, 0.0625};
  s.encoder_increment = {12, -7, 0};
  capture.samples.push_back(s);
  std::stringstream file;
  kiwi::ident::write_capture(file, capture);
  const kiwi::ident::Capture back = kiwi::ident::read_capture(file, "test");
  CHECK_EQUAL(1U, back.comments.size());
  STRCMP_EQUAL("bench run", back.comments[0].c_str());
  CHECK_EQUAL(1U, back.samples.size());
  CHECK(back.samples[0].phase == kiwi::ident::Phase::floor);
  DOUBLES_EQUAL(-2.5, back.samples[0].voltage_v[1], 0.0);
  DOUBLES_EQUAL(0.0625, back.samples[0].current_a[2], 0.0);
  CHECK_EQUAL(-7, back.samples[0].encoder_increment[1]);
}

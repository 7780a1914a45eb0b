// Unit tests of fix tap's pure logic: argument parsing, energy-to-lift conversion,
// the tap cycle with its jam detection, and its restart state.

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tap_logic.h"

using tapcell::TapArgumentError;
using tapcell::TapCycle;
using tapcell::TapEvent;
using tapcell::TapPhase;
using tapcell::TapSettings;
using tapcell::parse_tap_arguments;

namespace {

std::vector<std::string> words(const std::string &text)
{
  std::vector<std::string> out;
  std::string word;
  for (char c : text) {
    if (c == ' ') {
      if (!word.empty()) out.push_back(word);
      word.clear();
    } else {
      word += c;
    }
  }
  if (!word.empty()) out.push_back(word);
  return out;
}

// The message of the error that parsing `text` raises ("" if none).
std::string parse_error(const std::string &text)
{
  try {
    parse_tap_arguments(words(text));
  } catch (const TapArgumentError &e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ParseTapArguments, RequiredAndDefaults)
{
  TapSettings s = parse_tap_arguments(words("energy 3 taps 10"));
  EXPECT_DOUBLE_EQ(s.energy, 3.0);
  EXPECT_EQ(s.taps, 10);
  EXPECT_GT(s.threshold, 0.0);
  EXPECT_GT(s.hold, 0);
  EXPECT_GT(s.max_steps, s.hold);
  EXPECT_EQ(s.gravity, 0.0);
  EXPECT_EQ(s.every, 10);
  EXPECT_TRUE(s.settle_first);
  EXPECT_TRUE(s.file.empty());
  EXPECT_TRUE(s.computes.empty());
}

TEST(ParseTapArguments, AllKeywords)
{
  TapSettings s = parse_tap_arguments(
      words("taps 5 energy 2.5 threshold 1e-6 hold 200 every 5 max_steps 90000 gravity 19.62 "
            "settle no file out/taps.txt compute cg compute ke dump d1 restart 10 out/r.*"));
  EXPECT_EQ(s.taps, 5);
  EXPECT_DOUBLE_EQ(s.energy, 2.5);
  EXPECT_DOUBLE_EQ(s.threshold, 1e-6);
  EXPECT_EQ(s.hold, 200);
  EXPECT_EQ(s.every, 5);
  EXPECT_EQ(s.max_steps, 90000);
  EXPECT_DOUBLE_EQ(s.gravity, 19.62);
  EXPECT_FALSE(s.settle_first);
  EXPECT_EQ(s.file, "out/taps.txt");
  ASSERT_EQ(s.computes.size(), 2u);
  EXPECT_EQ(s.computes[1], "ke");
  EXPECT_EQ(s.dump_id, "d1");
  EXPECT_EQ(s.restart_every, 10);
  EXPECT_EQ(s.restart_file, "out/r.*");
}

TEST(ParseTapArguments, ErrorsNameTheArgument)
{
  EXPECT_NE(parse_error("taps 10").find("'energy'"), std::string::npos);
  EXPECT_NE(parse_error("energy 3").find("'taps'"), std::string::npos);
  EXPECT_NE(parse_error("energy -3 taps 10").find("'energy'"), std::string::npos);
  EXPECT_NE(parse_error("energy 0 taps 10").find("'energy'"), std::string::npos);
  EXPECT_NE(parse_error("energy abc taps 10").find("'energy'"), std::string::npos);
  EXPECT_NE(parse_error("energy 3 taps 0").find("'taps'"), std::string::npos);
  EXPECT_NE(parse_error("energy 3 taps 2.5").find("'taps'"), std::string::npos);
  EXPECT_NE(parse_error("energy 3 taps 10 threshold -1").find("'threshold'"),
            std::string::npos);
  EXPECT_NE(parse_error("energy 3 taps 10 hold 0").find("'hold'"), std::string::npos);
  EXPECT_NE(parse_error("energy 3 taps 10 every 0").find("'every'"), std::string::npos);
  EXPECT_NE(parse_error("energy 3 taps 10 gravity -9.81").find("'gravity'"),
            std::string::npos);
  EXPECT_NE(parse_error("energy 3 taps 10 settle maybe").find("'settle'"), std::string::npos);
  EXPECT_NE(parse_error("energy 3 taps 10 bogus 1").find("'bogus'"), std::string::npos);
  EXPECT_NE(parse_error("energy 3 taps 10 file").find("'file'"), std::string::npos);
  EXPECT_NE(parse_error("energy 3 taps 10 restart 5").find("'restart'"), std::string::npos);
  EXPECT_NE(parse_error("energy 3 taps 10 restart -1 f").find("'restart'"), std::string::npos);
  EXPECT_EQ(parse_tap_arguments(words("energy 3 taps 1 restart 0 f")).restart_every, 0);
  EXPECT_NE(parse_error("energy 3 taps 10 hold 100 max_steps 50").find("'max_steps'"),
            std::string::npos);
  EXPECT_NE(parse_error("energy inf taps 10").find("'energy'"), std::string::npos);
  EXPECT_EQ(parse_error("energy 3 taps 10"), "");
}

TEST(LiftPhysics, EnergyToSpeedAndFlight)
{
  const double g = 9.81, d = 0.002;
  // E m g d_p of potential energy at the apex: h = E d_p, v0 = sqrt(2 g h).
  const double v0 = tapcell::lift_speed(3.0, g, d);
  EXPECT_NEAR(v0, std::sqrt(2.0 * g * 3.0 * d), 1e-15);
  EXPECT_NEAR(0.5 * v0 * v0, 3.0 * g * d, 1e-15);  // kinetic = potential at apex
  EXPECT_NEAR(tapcell::flight_time(v0, g), 2.0 * v0 / g, 1e-15);
  // Tenfold gravity at the same energy in m g d_p: sqrt(10) times faster, shorter flight.
  EXPECT_NEAR(tapcell::lift_speed(3.0, 10 * g, d) / v0, std::sqrt(10.0), 1e-12);
  EXPECT_NEAR(tapcell::energy_in_mgd(3.0 * 0.01 * g * d, 0.01, g, d), 3.0, 1e-12);
}

namespace {

// Drives a cycle through a trace of kinetic energies; returns the events.
std::vector<TapEvent> drive(TapCycle &cycle, const std::vector<double> &trace)
{
  std::vector<TapEvent> events;
  for (double ke : trace) {
    TapEvent e = cycle.advance(ke);
    events.push_back(e);
    if (e != TapEvent::None && !cycle.finished()) cycle.start_flight();
  }
  return events;
}

}  // namespace

TEST(TapCycle, JamNeedsHoldConsecutiveStepsBelowThreshold)
{
  TapCycle cycle(3, 1e-3, 4, 1000, true);
  // 3 quiet steps, one loud, then 4 quiet: only the 4th quiet step of the run jams.
  std::vector<double> trace = {1e-4, 1e-4, 1e-4, 1.0, 1e-4, 1e-4, 1e-4};
  for (double ke : trace) EXPECT_EQ(cycle.advance(ke), TapEvent::None);
  EXPECT_EQ(cycle.advance(1e-4), TapEvent::Record);
  EXPECT_EQ(cycle.recorded_tap(), 0);  // the settled initial pile
  EXPECT_EQ(cycle.taps_done(), 0);
  EXPECT_FALSE(cycle.finished());
}

TEST(TapCycle, FlightIgnoresTheRestAtTheApex)
{
  TapCycle cycle(1, 1e-3, 2, 1000, true);
  cycle.set_flight_steps(10);
  EXPECT_EQ(cycle.advance(0.0), TapEvent::None);
  EXPECT_EQ(cycle.advance(0.0), TapEvent::Record);
  cycle.start_flight();
  EXPECT_EQ(cycle.phase(), TapPhase::Flight);
  // All-zero energy during the flight (the apex) must not count as jammed.
  for (int i = 1; i < 10; ++i) {
    EXPECT_EQ(cycle.advance(0.0), TapEvent::None);
    EXPECT_EQ(cycle.phase(), TapPhase::Flight);
  }
  // Step 10 ends the flight and is the first step of the jam test.
  EXPECT_EQ(cycle.advance(0.0), TapEvent::None);
  EXPECT_EQ(cycle.phase(), TapPhase::Settling);
  EXPECT_EQ(cycle.advance(0.0), TapEvent::Record);
  EXPECT_EQ(cycle.recorded_tap(), 1);
  EXPECT_TRUE(cycle.finished());
  EXPECT_EQ(cycle.phase(), TapPhase::Done);
  EXPECT_EQ(cycle.advance(0.0), TapEvent::None);  // nothing after the last tap
}

TEST(TapCycle, RecordsExactlyTheRequestedTaps)
{
  TapCycle cycle(5, 1e-3, 3, 1000, true);
  cycle.set_flight_steps(4);
  std::vector<TapEvent> events = drive(cycle, std::vector<double>(200, 0.0));
  int records = 0;
  for (TapEvent e : events) records += e == TapEvent::Record;
  EXPECT_EQ(records, 6);  // tap 0 (settled pile) plus taps 1..5
  EXPECT_TRUE(cycle.finished());
  EXPECT_EQ(cycle.taps_done(), 5);
}

TEST(TapCycle, WithoutSettleTheFirstRecordIsTapOne)
{
  TapCycle cycle(2, 1e-3, 3, 1000, false);
  EXPECT_TRUE(cycle.wants_lift_now());
  cycle.start_flight();
  EXPECT_FALSE(cycle.wants_lift_now());
  drive(cycle, std::vector<double>(3, 0.0));
  EXPECT_EQ(cycle.recorded_tap(), 1);
}

TEST(TapCycle, TimeOutRecordsAndGoesOn)
{
  TapCycle cycle(2, 1e-3, 3, 20, true);
  std::vector<TapEvent> events = drive(cycle, std::vector<double>(20, 1.0));
  EXPECT_EQ(events.back(), TapEvent::RecordTimedOut);
  EXPECT_EQ(cycle.phase(), TapPhase::Flight);  // the next tap started
  for (size_t i = 0; i + 1 < events.size(); ++i) EXPECT_EQ(events[i], TapEvent::None);
}

TEST(TapCycle, RestartStateRoundTripsMidFlight)
{
  TapCycle cycle(10, 1e-3, 3, 1000, true);
  cycle.set_flight_steps(50);
  drive(cycle, std::vector<double>(3 + 50 + 3 + 7, 0.0));  // tap 0, tap 1, 7 flight steps
  double state[TapCycle::kStateSize];
  cycle.save(state);
  TapCycle resumed(10, 1e-3, 3, 1000, true);
  resumed.set_flight_steps(50);
  resumed.load(state);
  EXPECT_EQ(resumed.phase(), cycle.phase());
  EXPECT_EQ(resumed.taps_done(), cycle.taps_done());
  EXPECT_EQ(resumed.recorded_tap(), cycle.recorded_tap());
  EXPECT_EQ(resumed.steps_in_tap(), cycle.steps_in_tap());
  EXPECT_FALSE(resumed.wants_lift_now());
  // Both continue identically.
  std::vector<double> rest(500, 0.0);
  EXPECT_EQ(drive(resumed, rest), drive(cycle, rest));
  EXPECT_EQ(resumed.taps_done(), cycle.taps_done());
}

TEST(TapCycle, ResumingAFinishedRunWithMoreTapsLiftsWithoutRepeating)
{
  TapCycle cycle(2, 1e-3, 3, 1000, true);
  drive(cycle, std::vector<double>(100, 0.0));
  ASSERT_TRUE(cycle.finished());
  double state[TapCycle::kStateSize];
  cycle.save(state);

  TapCycle longer(4, 1e-3, 3, 1000, true);
  longer.load(state);
  EXPECT_FALSE(longer.finished());
  EXPECT_TRUE(longer.wants_lift_now());  // tap 2 is recorded already: lift, don't re-record
  longer.start_flight();
  std::vector<TapEvent> events = drive(longer, std::vector<double>(3, 0.0));
  EXPECT_EQ(events.back(), TapEvent::Record);
  EXPECT_EQ(longer.recorded_tap(), 3);

  TapCycle same(2, 1e-3, 3, 1000, true);
  same.load(state);
  EXPECT_TRUE(same.finished());
}

TEST(TapCycle, SamplingEveryKStepsJamsAtASampleAfterHoldSteps)
{
  const long every = 10, hold = 50;
  TapCycle cycle(1, 1e-3, hold, 100000, true, every);
  cycle.set_flight_steps(25);
  // Settling from the start: samples at steps 10, 20, ...; quiet from step 1 on.
  long step = 0;
  TapEvent e = TapEvent::None;
  while (e == TapEvent::None) {
    const bool sampled = cycle.needs_sample();
    EXPECT_EQ(sampled, (step + 1) % every == 0);
    // A loud value on non-sampling steps must not matter.
    e = cycle.advance(sampled ? 0.0 : 1.0);
    ++step;
  }
  EXPECT_EQ(e, TapEvent::Record);
  EXPECT_EQ(step, 60);  // first quiet sample at 10, 10..60 spans 51 >= 50 steps
  cycle.start_flight();
  for (long s = 1; s < 25; ++s) {
    EXPECT_FALSE(cycle.needs_sample());  // no allreduce during the flight
    cycle.advance(0.0);
  }
}

TEST(TapCycle, ALoudSampleRestartsTheHold)
{
  TapCycle cycle(1, 1e-3, 30, 100000, true, 10);
  std::vector<double> samples = {0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0};
  long step = 0;
  for (double value : samples) {
    for (int k = 0; k < 10; ++k) {
      ++step;
      TapEvent e = cycle.advance(value);
      if (e == TapEvent::Record) {
        EXPECT_EQ(step, 70);  // quiet again from step 40: 40..70 is 31 steps
        return;
      }
    }
  }
  FAIL() << "never jammed";
}

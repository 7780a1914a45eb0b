// Unit tests of fix tap's pure logic: argument parsing, energy-to-lift conversion,
// the tap cycle with its jam detection, and its restart state.

#include <cmath>
#include <sstream>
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

TEST(TapCycle, EnergyAtTheThresholdOrJustAboveIsNotQuiet)
{
  // Quiet is KE below the threshold: at it, or twice it, the count starts again.
  TapCycle cycle(2, 1e-3, 2, 1000, true);
  for (double ke : {1e-4, 1e-3, 1e-4, 2e-3, 1e-4})
    EXPECT_EQ(cycle.advance(ke), TapEvent::None) << ke;
  EXPECT_EQ(cycle.advance(9.99e-4), TapEvent::Record);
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

TEST(JamSteps, TimesBecomeStepsOfTheTimestep)
{
  const TapSettings settings =
      parse_tap_arguments(words("energy 3 taps 2 hold_time 3e-3 sample_time 6e-5 max_time 2.4"));
  // 3e-3 / 6e-6 is 500.00000000000006 in floating point: still 500 steps.
  const tapcell::JamSteps fine = tapcell::jam_steps(settings, 6e-6);
  EXPECT_EQ(fine.hold, 500);
  EXPECT_EQ(fine.every, 10);
  EXPECT_EQ(fine.max_steps, 400000);
  // The same times at a coarser timestep: fewer steps, the same seconds (rounded up).
  const tapcell::JamSteps coarse = tapcell::jam_steps(settings, 1.4e-5);
  EXPECT_EQ(coarse.hold, 215);        // 214.3 -> 215: never shorter than asked
  EXPECT_EQ(coarse.every, 5);         // 4.29 -> 5
  EXPECT_EQ(coarse.max_steps, 171429);
  EXPECT_GE(coarse.hold * 1.4e-5, 3e-3);
  // A sampling interval shorter than the timestep samples every step.
  EXPECT_EQ(tapcell::steps_in(1e-7, 6e-6), 1);
}

TEST(JamSteps, StepKeywordsStayInSteps)
{
  const TapSettings settings = parse_tap_arguments(words("energy 3 taps 2 hold 70 every 7"));
  const tapcell::JamSteps steps = tapcell::jam_steps(settings, 2e-5);
  EXPECT_EQ(steps.hold, 70);
  EXPECT_EQ(steps.every, 7);
  EXPECT_EQ(steps.max_steps, 2000000);
}

TEST(JamSteps, OneKeywordOfEachPairAndHoldShorterThanMax)
{
  EXPECT_NE(parse_error("energy 3 taps 2 hold 5 hold_time 1e-3").find("'hold_time' and 'hold'"),
            std::string::npos);
  EXPECT_NE(parse_error("energy 3 taps 2 sample_time 1e-4 every 3").find("'every' and "
                                                                        "'sample_time'"),
            std::string::npos);
  EXPECT_NE(parse_error("energy 3 taps 2 max_time 2 max_steps 5").find("'max_steps'"),
            std::string::npos);
  EXPECT_NE(parse_error("energy 3 taps 2 hold_time 0").find("'hold_time'"), std::string::npos);
  EXPECT_NE(parse_error("energy 3 taps 2 hold_time 1 max_time 0.5").find("smaller than "
                                                                        "'max_time'"),
            std::string::npos);
  // Mixed units are checked once dt is known: 0.01 s is 1000 steps of 1e-5, max 500 steps.
  const TapSettings mixed = parse_tap_arguments(words("energy 3 taps 2 hold_time 0.01 "
                                                      "max_steps 500"));
  EXPECT_THROW(tapcell::jam_steps(mixed, 1e-5), TapArgumentError);
  EXPECT_NO_THROW(tapcell::jam_steps(mixed, 1e-4));
}

TEST(JamSteps, TheCycleUsesTheStepsSetForTheRun)
{
  // Constructed with a hold of 1000 steps, set to 20 for the run's timestep.
  TapCycle cycle(1, 1e-3, 1000, 100000, true, 1);
  cycle.set_jam_steps(tapcell::JamSteps{20, 1, 100000});
  long step = 0;
  while (cycle.advance(0.0) == TapEvent::None) ++step;
  EXPECT_EQ(step + 1, 20);
}

TEST(ContactTimes, TheCellsGrains)
{
  // d_p 2 mm, rho 2500 kg/m^3, E 5e6 Pa, nu 0.45; impact at the lift speed of 3 m g d_p.
  const double speed = tapcell::lift_speed(3.0, 9.81, 0.002);
  const tapcell::ContactTimes t = tapcell::contact_times(0.002, 2500, 5e6, 0.45, speed);
  // Rayleigh: pi R sqrt(rho/G)/(0.1631 nu + 0.8766), G = E/(2(1+nu)) = 1.7241e6 Pa.
  EXPECT_NEAR(t.rayleigh, 3.14159265 * 0.001 * std::sqrt(2500 / 1.72413793e6) / 0.950,
              1e-9);
  EXPECT_NEAR(t.rayleigh, 1.259e-4, 1e-7);
  // Hertz, two grains: m* = m/2 = 5.236e-6 kg, R* = 0.5 mm, E* = E/(2(1-nu^2)) = 3.135e6
  // Pa, v = sqrt(2 * 3 g d_p) = 0.3431 m/s: t = 2.87 (m*^2 / (R* E*^2 v))^(1/5).
  const double pi = 3.14159265358979, m_pair = pi / 6 * 8e-9 * 2500 / 2;
  const double e_star = 5e6 / (2 * (1 - 0.45 * 0.45)), v = std::sqrt(2 * 3 * 9.81 * 0.002);
  EXPECT_NEAR(t.hertz_pair,
              2.87 * std::pow(m_pair * m_pair / (0.0005 * e_star * e_star * v), 0.2), 1e-10);
  EXPECT_NEAR(t.hertz_pair, 3.163e-4, 1e-7);
  // A flat wall of the grains' material doubles m* and R*, E* stays: (4 / 2)^(1/5).
  EXPECT_NEAR(t.hertz_wall / t.hertz_pair, std::pow(2.0, 0.2), 1e-12);
  // 2.87 (m^2 / (R E*^2 v))^(1/5) = 2.87 (1.0966e-10 / (1e-3 * 9.827e12 * 0.3431))^(1/5)
  EXPECT_NEAR(t.hertz_wall, 3.633e-4, 1e-7);
  // Faster impacts are shorter: t ~ v^(-1/5).
  const tapcell::ContactTimes fast = tapcell::contact_times(0.002, 2500, 5e6, 0.45, 32 * speed);
  EXPECT_NEAR(fast.hertz_pair / t.hertz_pair, 0.5, 1e-12);
  EXPECT_EQ(fast.rayleigh, t.rayleigh);
}

TEST(TableRows, AResumeAppendsOnlyToTheTapsUpToItsRestart)
{
  const std::string head = "# fix tap tap: one row per jammed state\n"
                           "# layout c_cg: groups\ntap step time jammed\n";
  auto error = [&](const std::string &rows, long tap) {
    std::istringstream in(head + rows);
    return tapcell::table_rows_error(in, tap);
  };
  EXPECT_EQ(error("0 0 0 1\n1 10 1 1\n2 20 2 1\n", 2), "");
  EXPECT_EQ(error("1 10 1 1\n2 20 2 1\n", 2), "");                 // began with a lift
  // the taps after the restart's are the resumed run's to make again: they go
  EXPECT_EQ(error("0 0 0 1\n1 10 1 1\n2 20 2 1\n3 30 3 1\n", 1), "");
  EXPECT_EQ(error("0 0 0 1\n2 20 2 1\n", 2),
            "line 5: a row of tap 2 where tap 1 comes next (taps missing)");
  EXPECT_EQ(error("0 0 0 1\n1 10 1 1\n1 10 1 1\n2 20 2 1\n", 2),
            "line 6: a row of tap 1 where tap 2 comes next (a repeated tap)");
  EXPECT_EQ(error("0 0 0 1\n3 30 3 1\n1 10 1 1\n", 1),
            "line 6: a row of tap 1 after one of tap 3 (the rows are out of sequence)");
  // the message names the first later row
  EXPECT_EQ(error("0 0 0 1\n3 30 3 1\n4 40 4 1\n1 10 1 1\n", 1),
            "line 7: a row of tap 1 after one of tap 3 (the rows are out of sequence)");
  EXPECT_EQ(error("0 0 0 1\n1 10 1 1\n", 3),
            "the rows end at tap 1, the restart file is at tap 3: rows are missing");
  EXPECT_EQ(error("2 20 2 1\n3 30 3 1\n", 3),
            "line 4: the first row is of tap 2 (a table begins at tap 0 or 1): rows are missing");
  EXPECT_EQ(error("", 0), "no row of tap 0 or before it");
  // a word that is not a whole number does not make a row
  EXPECT_EQ(error("0 0 0 1\n-1 0 0 0\n1x 0 0 0\n", 0), "");
}

TEST(DumpCut, FramesAfterTheRestartStepGo)
{
  const std::string frame1 = "ITEM: TIMESTEP\n100\nITEM: NUMBER OF ATOMS\n1\nITEM: ATOMS id\n1\n";
  const std::string frame2 = "ITEM: TIMESTEP\n250\nITEM: NUMBER OF ATOMS\n1\nITEM: ATOMS id\n1\n";
  const std::string frame3 = "ITEM: TIMESTEP\n400\nITEM: NUMBER OF ATOMS\n1\nITEM: ATOMS id\n1\n";
  const std::string dump = frame1 + frame2 + frame3;
  auto cut = [&](const std::string &text, long long step) {
    std::istringstream in(text);
    return tapcell::dump_cut_offset(in, step);
  };
  EXPECT_EQ(cut(dump, 250), static_cast<long long>((frame1 + frame2).size()));
  EXPECT_EQ(cut(dump, 100), static_cast<long long>(frame1.size()));
  EXPECT_EQ(cut(dump, 99), 0);
  EXPECT_EQ(cut(dump, 400), -1);                       // every frame is kept
  // A frame cut off after its header, or inside its step, goes too.
  EXPECT_EQ(cut(frame1 + "ITEM: TIMESTEP\n", 1000), static_cast<long long>(frame1.size()));
  EXPECT_EQ(cut(frame1 + "ITEM: TIMESTEP\n2x", 1000), static_cast<long long>(frame1.size()));
}

TEST(Gravity, DownwardAlongMinusZOnly)
{
  const double down[3] = {0.0, 0.0, -9.81};
  EXPECT_DOUBLE_EQ(tapcell::checked_gravity(down, false, 0.0), 9.81);
  EXPECT_DOUBLE_EQ(tapcell::checked_gravity(down, false, 9.81), 9.81);
  auto message = [](const double g[3], bool periodic, double keyword) -> std::string {
    try {
      tapcell::checked_gravity(g, periodic, keyword);
    } catch (const TapArgumentError &e) {
      return e.what();
    }
    return "";
  };
  const double none[3] = {0.0, 0.0, 0.0}, sideways[3] = {9.81, 0.0, 0.0},
               up[3] = {0.0, 0.0, 9.81};
  EXPECT_NE(message(none, false, 0.0).find("float"), std::string::npos);
  EXPECT_NE(message(sideways, false, 0.0).find("along -z"), std::string::npos);
  EXPECT_NE(message(up, false, 0.0).find("along -z"), std::string::npos);
  EXPECT_NE(message(down, true, 0.0).find("periodic in z"), std::string::npos);
  EXPECT_NE(message(down, false, 19.62).find("disagrees"), std::string::npos);
}

TEST(DiskRoom, AFullDiskHasNoRoom)
{
  EXPECT_TRUE(tapcell::disk_has_room(2e6, 1e6));
  EXPECT_FALSE(tapcell::disk_has_room(5e5, 1e6));
  EXPECT_FALSE(tapcell::disk_has_room(0.0, 0.0));     // nothing left: a write was cut
  EXPECT_TRUE(tapcell::disk_has_room(-1.0, 10.0));    // cannot be asked: not blocked
}

// Sensor Logger messages → app packets: every documented convention (iOS default, iOS
// standardised, Android; watch and AirPods in g and in m/s²) with a heading offset of the
// reference frame, detected from the readings; batching, reordering, duplicates; bad input
// counted; contradictions and missing sensors refused with one line.
#include "live/sensorlogger.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "core/error.h"
#include "io/archive.h"
#include "live/doctor.h"
#include "live/live_fixtures.h"
#include "live/message_sources.h"
#include "live/outputs.h"
#include "live/replay.h"
#include "live/sensorlogger_recording.h"
#include "live/sockets.h"

namespace mp::live {
namespace {

constexpr double kHeading = 0.9;  // rad: the app's reference frame turned about its vertical

std::vector<RecordedPacket> session_packets(double rate_hz = 30) {
  const auto seq = testing::smooth_sequence(20);
  ReplayOptions o;
  o.data = "unused.h5";
  o.calibrate_seconds = 0.5;
  o.phone_hz = o.watch_hz = o.headphone_hz = rate_hz;
  return dataset_packets(o, seq.acc, seq.ori, seq.frames, 30, 1.7e9);
}

struct Collected {
  std::map<int, std::vector<DevicePacket>> by_device;
  std::vector<std::string> messages;
};

Collected run_adapter(const std::vector<std::string>& bodies, SensorLoggerOptions options = {}) {
  Collected c;
  SensorLoggerAdapter adapter(options, [&](const DevicePacket& p, double) {
    c.by_device[static_cast<int>(p.device)].push_back(p);
  });
  adapter.on_message = [&](const std::string& m) { c.messages.push_back(m); };
  double t = 0;
  for (const auto& b : bodies) adapter.receive(b, t += 0.01);
  adapter.finish();
  return c;
}

std::vector<std::string> bodies_of(const std::vector<SlTimedMessage>& messages) {
  std::vector<std::string> out;
  for (const auto& m : messages) out.push_back(m.body);
  return out;
}

// The adapter gives back the packets it was made from, with the reference frame turned by the
// heading (calibration's first step takes that out, docs/method.md §11.3).
void expect_round_trip(const std::vector<RecordedPacket>& sent, const Collected& got) {
  std::map<int, std::vector<DevicePacket>> want;
  for (const auto& r : sent) {
    const auto p = *parse_packet(r.payload).packet;
    want[static_cast<int>(p.device)].push_back(p);
  }
  ASSERT_EQ(got.by_device.size(), want.size());
  const Eigen::Quaterniond heading(Eigen::AngleAxisd(kHeading, Eigen::Vector3d::UnitZ()));
  for (const auto& [d, packets] : want) {
    const auto& out = got.by_device.at(d);
    ASSERT_EQ(out.size(), packets.size()) << device_name(static_cast<Device>(d));
    const double t0 = out.front().unix_s - packets.front().unix_s;
    for (size_t i = 0; i < out.size(); ++i) {
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(out[i].acc_g[k], packets[i].acc_g[k], 1e-9);
      const auto& a = packets[i].quat_xyzw;
      const Eigen::Quaterniond expected =
          heading * Eigen::Quaterniond(a[3], a[0], a[1], a[2]).normalized();
      const auto& b = out[i].quat_xyzw;
      EXPECT_GT(std::abs(expected.dot(Eigen::Quaterniond(b[3], b[0], b[1], b[2]))), 1 - 1e-9);
      EXPECT_NEAR(out[i].unix_s - packets[i].unix_s, t0, 2e-6);  // one clock for all
    }
  }
}

struct ConventionCase {
  const char* name;
  SlConventionMode mode;
  // What detection must report per kind (phone, watch, headphone).
  const char* phone;
  const char* watch;
  const char* headphone;
};

class Conventions : public ::testing::TestWithParam<ConventionCase> {};

TEST_P(Conventions, AreDetectedAndUndoneForEveryDevice) {
  const auto& c = GetParam();
  const auto packets = session_packets();
  const auto messages = to_sensorlogger_messages(packets, c.mode, kHeading, 0.2, "phone-1", "s1");
  const auto got = run_adapter(bodies_of(messages));
  expect_round_trip(packets, got);
  std::string all;
  for (const auto& m : got.messages) all += m + "\n";
  EXPECT_NE(all.find(std::string("phone (deviceId phone-1) → right_phone: ") + c.phone),
            std::string::npos)
      << all;
  EXPECT_NE(all.find(std::string("watch (deviceId phone-1) → left_watch: ") + c.watch),
            std::string::npos)
      << all;
  EXPECT_NE(all.find(std::string("headphone (deviceId phone-1) → left_headphone: ") + c.headphone),
            std::string::npos)
      << all;
  EXPECT_NE(all.find("30 Hz"), std::string::npos) << all;
}

INSTANTIATE_TEST_SUITE_P(
    SensorLogger, Conventions,
    ::testing::Values(
        ConventionCase{"IosDefault", SlConventionMode::kIos,
                       "iOS axes, acceleration in m/s², gravity in m/s², quaternion device→world",
                       "iOS axes, acceleration in g, gravity in g, quaternion device→world",
                       "iOS axes, acceleration in g, gravity in m/s², quaternion device→world"},
        ConventionCase{
            "IosStandardised", SlConventionMode::kStandardised,
            "Android axes, acceleration in m/s², gravity in m/s², quaternion world→device",
            "Android axes, acceleration in m/s², gravity in m/s², quaternion world→device",
            "Android axes, acceleration in m/s², gravity in m/s², quaternion world→device"},
        ConventionCase{
            "Android", SlConventionMode::kAndroid,
            "Android axes, acceleration in m/s², gravity in m/s², quaternion device→world",
            "Android axes, acceleration in m/s², gravity in m/s², quaternion device→world",
            "Android axes, acceleration in m/s², gravity in m/s², quaternion device→world"}),
    [](const auto& case_info) { return std::string(case_info.param.name); });

TEST(SensorLoggerAdapter, TheOverrideTakesTheDocumentedConventionsWithoutGravity) {
  const auto packets = session_packets();
  auto messages =
      to_sensorlogger_messages(packets, SlConventionMode::kStandardised, kHeading, 0.2, "p", "s");
  // Gravity off in the app: detection cannot run, --conventions standardised still works.
  std::vector<std::string> bodies;
  for (const auto& m : messages) {
    auto body = m.body;
    for (size_t at; (at = body.find("\"name\":\"gravity\"")) != std::string::npos;)
      body.replace(at, 16, "\"name\":\"magnetometer\"");
    bodies.push_back(body);
  }
  SensorLoggerOptions options;
  options.conventions = SlConventionMode::kStandardised;
  const auto got = run_adapter(bodies, options);
  expect_round_trip(packets, got);
  EXPECT_THROW(run_adapter(bodies), Error);  // detecting needs gravity: refused
  try {
    run_adapter(bodies);
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kBadInput);
    EXPECT_NE(std::string(e.what()).find("turn on Gravity"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
}

TEST(SensorLoggerAdapter, OutOfOrderAndDuplicatedMessagesGiveTheSamePackets) {
  const auto packets = session_packets();
  const auto bodies =
      bodies_of(to_sensorlogger_messages(packets, SlConventionMode::kIos, kHeading, 0.1, "p", "s"));
  ASSERT_GT(bodies.size(), 12u);
  std::vector<std::string> shuffled;
  for (size_t i = 0; i + 1 < bodies.size(); i += 2) {  // every pair swapped
    shuffled.push_back(bodies[i + 1]);
    shuffled.push_back(bodies[i]);
    if (i % 6 == 0) shuffled.push_back(bodies[i]);  // and some sent twice
  }
  if (bodies.size() % 2) shuffled.push_back(bodies.back());
  SensorLoggerOptions options;
  Collected got;
  SensorLoggerAdapter adapter(options, [&](const DevicePacket& p, double) {
    got.by_device[static_cast<int>(p.device)].push_back(p);
  });
  adapter.on_message = [](const std::string&) {};
  for (const auto& b : shuffled) adapter.receive(b, 0);
  adapter.finish();
  expect_round_trip(packets, got);
  EXPECT_GT(adapter.counters().reordered, 0);
  EXPECT_GT(adapter.counters().duplicates, 0);
  EXPECT_EQ(adapter.counters().gaps_skipped, 0);
}

TEST(SensorLoggerAdapter, ALostMessageIsSkippedAfterTheWait) {
  const auto packets = session_packets();
  const auto bodies =
      bodies_of(to_sensorlogger_messages(packets, SlConventionMode::kIos, kHeading, 0.1, "p", "s"));
  SensorLoggerOptions options;
  int64_t n = 0;
  SensorLoggerAdapter adapter(options, [&](const DevicePacket&, double) { ++n; });
  adapter.on_message = [](const std::string&) {};
  for (size_t i = 0; i < 12; ++i) {
    if (i != 8) adapter.receive(bodies[i], 0);  // message 8 never arrives
  }
  const int64_t before = n;
  adapter.flush(0.1);  // still waiting
  EXPECT_EQ(n, before);
  adapter.flush(1.0);  // waited long enough: 9..11 go through
  EXPECT_GT(n, before);
  EXPECT_EQ(adapter.counters().gaps_skipped, 1);
  adapter.receive(bodies[8], 1.1);  // arrives after all
  EXPECT_EQ(adapter.counters().late, 1);
}

TEST(SensorLoggerAdapter, BadInputIsCountedAndDropped) {
  const auto packets = session_packets();
  const auto good =
      bodies_of(to_sensorlogger_messages(packets, SlConventionMode::kIos, kHeading, 0.2, "p", "s"));
  SensorLoggerOptions options;
  options.max_body_bytes = 1 << 16;
  int64_t n = 0;
  SensorLoggerAdapter adapter(options, [&](const DevicePacket&, double) { ++n; });
  adapter.on_message = [](const std::string&) {};
  adapter.receive(good[0], 0);
  adapter.receive("{\"messageId\": 1, \"payload\": [", 0);           // malformed JSON
  adapter.receive("[1, 2, 3]", 0);                                   // not a message
  adapter.receive(std::string("\xff\xfe{}", 4), 0);                  // not UTF-8
  adapter.receive(std::string(options.max_body_bytes + 1, ' '), 0);  // huge
  adapter.receive(
      R"({"messageId":1,"sessionId":"s","deviceId":"p","payload":[)"
      R"({"name":"teleporter","time":1,"values":{}},)"
      R"({"name":"accelerometer","time":1700000000500000000,"values":{"x":"NaN","y":0,"z":0}},)"
      R"({"name":"orientation","time":1700000000500000000,"values":{"qx":0,"qy":0,"qz":0,"qw":0}},)"
      R"({"name":"location","time":1700000000500000000,"values":{"latitude":1}},)"
      R"({"nome":"x"}]})",
      0);
  adapter.receive(R"({"messageId":2,"sessionId":"another","deviceId":"p","payload":[]})", 0);
  const auto& c = adapter.counters();
  EXPECT_EQ(c.malformed, 4);  // the cut JSON, the array, the bytes, the reading without a name
  EXPECT_EQ(c.oversized, 1);
  EXPECT_EQ(c.unknown_reading, 1);
  EXPECT_EQ(c.bad_value, 2);  // NaN, zero quaternion
  EXPECT_EQ(c.other_sensors, 1);
  EXPECT_EQ(c.other_session, 1);
  for (size_t i = 2; i < good.size(); ++i) adapter.receive(good[i], 0);
  adapter.finish();
  EXPECT_GT(n, 0);  // still working after all of it
}

// Found by fuzzing under UBSan: a time of -2^63 overflowed the difference to the first reading's.
TEST(SensorLoggerAdapter, TimesOutsideTheEpochRangeAreBadValues) {
  const auto good = bodies_of(
      to_sensorlogger_messages(session_packets(), SlConventionMode::kIos, kHeading, 0.2, "p", "s"));
  int64_t n = 0;
  SensorLoggerAdapter adapter({}, [&](const DevicePacket&, double) { ++n; });
  adapter.on_message = [](const std::string&) {};
  adapter.receive(good[0], 0);
  adapter.receive(
      R"({"messageId":1,"sessionId":"s","deviceId":"p","payload":[)"
      R"({"name":"accelerometer","time":-9223372036854775808,"values":{"x":0,"y":0,"z":0}},)"
      R"({"name":"accelerometer","time":18446744073709551615,"values":{"x":0,"y":0,"z":0}},)"
      R"({"name":"accelerometer","time":1e30,"values":{"x":0,"y":0,"z":0}},)"
      R"({"name":"accelerometer","time":-1,"values":{"x":0,"y":0,"z":0}}]})",
      0);
  EXPECT_EQ(adapter.counters().bad_value, 4);
  for (size_t i = 2; i < good.size(); ++i) adapter.receive(good[i], 0);
  adapter.finish();
  EXPECT_GT(n, 0);
}

TEST(SensorLoggerAdapter, ContradictingReadingsAreRefusedWithOneLine) {
  const auto packets = session_packets();
  auto bodies =
      bodies_of(to_sensorlogger_messages(packets, SlConventionMode::kIos, 0, 0.2, "p", "s"));
  // The phone's gravity from another device: x and y swapped, so it is vertical for neither
  // quaternion direction while the phone is upright.
  for (auto& b : bodies) {
    for (size_t at = 0; (at = b.find("\"name\":\"gravity\",", at)) != std::string::npos; ++at) {
      const size_t y = b.find("\"y\":", at), x = b.find("\"x\":", at);
      b[y + 1] = 'x';
      b[x + 1] = 'y';
    }
  }
  try {
    run_adapter(bodies);
    FAIL() << "accepted";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("phone (deviceId p): readings contradict each other"), std::string::npos)
        << what;
    EXPECT_EQ(what.find('\n'), std::string::npos);
  }
}

TEST(SensorLoggerAdapter, AMissingOrientationIsRefused) {
  const auto packets = session_packets();
  auto bodies =
      bodies_of(to_sensorlogger_messages(packets, SlConventionMode::kIos, 0, 0.2, "p", "s"));
  for (auto& b : bodies) {
    for (size_t at; (at = b.find("\"name\":\"orientation\"")) != std::string::npos;)
      b.replace(at, 20, "\"name\":\"compass\"");
  }
  SensorLoggerOptions options;
  options.required_after_s = 1;
  try {
    run_adapter(bodies, options);
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no orientation readings; turn on Orientation"),
              std::string::npos)
        << e.what();
  }
}

TEST(SensorLoggerAdapter, ASecondPhoneNeedsASiteAndGetsOneByDeviceId) {
  const auto packets = session_packets();
  const auto a =
      bodies_of(to_sensorlogger_messages(packets, SlConventionMode::kIos, 0, 0.2, "phone-a", "s1"));
  const auto b = bodies_of(
      to_sensorlogger_messages(packets, SlConventionMode::kAndroid, 0, 0.2, "phone-b", "s2"));
  std::vector<std::string> both;
  for (size_t i = 0; i < a.size(); ++i) {
    both.push_back(a[i]);
    if (i < b.size()) both.push_back(b[i]);
  }
  SensorLoggerOptions unmapped;
  {
    int64_t dropped = 0;
    SensorLoggerAdapter adapter(unmapped, [](const DevicePacket&, double) {});
    adapter.on_message = [](const std::string&) {};
    for (const auto& m : both) adapter.receive(m, 0);
    dropped = adapter.counters().unmapped;
    EXPECT_GT(dropped, 0);
  }
  SensorLoggerOptions mapped;
  mapped.sites = parse_sites("phone=rp,watch=lw,headphone=h,phone-b=lp");
  const auto got = run_adapter(both, mapped);
  EXPECT_TRUE(got.by_device.count(static_cast<int>(Device::kLeftPhone)));
  EXPECT_TRUE(got.by_device.count(static_cast<int>(Device::kRightPhone)));
}

TEST(HttpPushServer, AFullQueueAnswers503AndCountsWhatItDropped) {
  // Nobody drains the queue (a stalled live loop): past its capacity every post is refused.
  auto server = make_http_push_server({"127.0.0.1", 0, 0}, "--sensorlogger", 1 << 10);
  HttpPoster poster("127.0.0.1", server->port());
  int refused = 0;
  for (int i = 0; i < 4100; ++i) refused += poster.post("/data", "{}") == 503;
  EXPECT_EQ(refused, 4);
  EXPECT_EQ(server->dropped(), 4);
  int drained = server->poll(0, 5000, [](std::string_view, double) {});
  EXPECT_EQ(drained, 4096);
  EXPECT_EQ(poster.post("/data", "{}"), 200);  // room again
}

TEST(HttpPushServer, SeenUntilStaysAtTheLastMessageHandedOutWhileOthersWait) {
  // The receive clock the reorder wait runs on: a loop that was busy has messages queued, and
  // for it time has only reached the last one it took.
  auto server = make_http_push_server({"127.0.0.1", 0, 0}, "--sensorlogger", 1 << 10);
  HttpPoster poster("127.0.0.1", server->port());
  ASSERT_EQ(poster.post("/data", "{\"n\":1}"), 200);
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  ASSERT_EQ(poster.post("/data", "{\"n\":2}"), 200);
  std::this_thread::sleep_for(std::chrono::milliseconds(60));  // the loop is busy
  std::vector<double> received;
  auto take = [&](std::string_view, double receive_s) { received.push_back(receive_s); };
  const double before = steady_seconds();
  ASSERT_EQ(server->poll(0, 1, take), 1);
  EXPECT_EQ(server->seen_until(), received[0]);  // the second still waits
  EXPECT_LT(server->seen_until(), before - 0.08);
  ASSERT_EQ(server->poll(0, 10, take), 1);
  EXPECT_GT(received[1], received[0] + 0.025);  // stamped when it arrived, not when taken
  EXPECT_LT(received[1], before);
  EXPECT_GE(server->seen_until(), before);  // nothing waits: seen up to the poll
}

TEST(HttpPushServer, RefusesAPortInUseAndStopsRightAfterStarting) {
  auto first = make_http_push_server({"127.0.0.1", 0, 0}, "--sensorlogger", 1 << 10);
  const int port = first->port();
  try {
    make_http_push_server({"127.0.0.1", port, port}, "--sensorlogger", 1 << 10);
    FAIL() << "a second server bound port " << port;
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kBadInput);
    EXPECT_NE(std::string(e.what()).find("already in use"), std::string::npos) << e.what();
  }
  // Destroyed at once, before its thread may have started listening: must not hang.
  for (int i = 0; i < 50; ++i) make_http_push_server({"127.0.0.1", 0, 0}, "--sensorlogger", 64);
  HttpPoster poster("127.0.0.1", port);
  EXPECT_EQ(poster.post("/data", "{}"), 200);
}

TEST(SensorLoggerFlags, SitesAndConventionsNameTheFlag) {
  EXPECT_EQ(parse_sites("phone=lw").by_kind[0], Device::kLeftWatch);
  for (const char* bad : {"phone", "phone=xx", "=lw"}) {
    try {
      parse_sites(bad);
      FAIL() << bad;
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind("--sites ", 0), 0u) << e.what();
    }
  }
  EXPECT_EQ(parse_conventions("android"), SlConventionMode::kAndroid);
  EXPECT_THROW(parse_conventions("martian"), Error);
}

std::vector<SlReading> readings_of(const std::vector<RecordedPacket>& packets,
                                   SlConventionMode mode) {
  std::vector<SlReading> out;
  for (const auto& r : packets) {
    const auto p = *parse_packet(r.payload).packet;
    const std::string type = device_type(p.device);
    const SlKind kind = type == "phone"   ? SlKind::kPhone
                        : type == "watch" ? SlKind::kWatch
                                          : SlKind::kHeadphone;
    for (auto& reading : to_sensorlogger_readings(p, kind, mode, kHeading))
      out.push_back(std::move(reading));
  }
  return out;
}

TEST(SensorLoggerRecording, AZipExportReadsBackIntoTheSameReadings) {
  const std::string dir = ::testing::TempDir() + "/sl_recording";
  std::filesystem::create_directories(dir);
  const auto packets = session_packets();
  const auto readings = readings_of(packets, SlConventionMode::kIos);
  write_sensorlogger_zip(dir + "/rec.zip", readings, {{"platform", "ios"}, {"version", "3"}});
  ASSERT_TRUE(is_sensorlogger_recording(dir + "/rec.zip"));
  const auto rec = read_sensorlogger_recording(dir + "/rec.zip");
  EXPECT_EQ(rec.readings.size(), readings.size());
  EXPECT_EQ(rec.metadata.at("platform"), "ios");
  EXPECT_EQ(rec.rows.at("Orientation.csv"), rec.rows.at("Accelerometer.csv"));
  // Through the adapter, as live reads it: the packets it was made from.
  expect_round_trip(packets, run_adapter(bodies_of(recording_messages(rec, 0.2))));
  // The unzipped folder reads the same.
  const io::ZipArchive zip(dir + "/rec.zip");
  std::filesystem::create_directories(dir + "/unzipped");
  for (const auto& name : zip.names()) std::ofstream(dir + "/unzipped/" + name) << zip.read(name);
  ASSERT_TRUE(is_sensorlogger_recording(dir + "/unzipped"));
  const auto folder = read_sensorlogger_recording(dir + "/unzipped");
  ASSERT_EQ(folder.readings.size(), rec.readings.size());
  EXPECT_EQ(folder.readings.back().time_ns, rec.readings.back().time_ns);
  EXPECT_EQ(folder.readings.back().values, rec.readings.back().values);
  // Not an export: one line naming it.
  try {
    read_sensorlogger_recording(dir);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(dir, 0), 0u) << e.what();
  }
}

TEST(Doctor, AGoodExportHasNoProblemAndABadOneSaysWhatToChange) {
  const std::string dir = ::testing::TempDir() + "/sl_doctor";
  std::filesystem::create_directories(dir);
  const auto packets = session_packets();
  auto readings = readings_of(packets, SlConventionMode::kStandardised);
  write_sensorlogger_zip(dir + "/good.zip", readings,
                         {{"platform", "ios"}, {"standardisation", "true"}});
  const auto good = run_doctor(dir + "/good.zip", 0.5);
  EXPECT_EQ(good.problems, 0) << good.text;
  EXPECT_NE(good.text.find("orientation: 50 readings, 30.0 Hz"), std::string::npos) << good.text;
  EXPECT_NE(good.text.find("conventions: phone (deviceId recording) → right_phone: Android axes"),
            std::string::npos)
      << good.text;
  EXPECT_NE(good.text.find("no problem found"), std::string::npos);
  // Orientation off, a 0.5 s gap in the watch and a phone that moves while calibrating.
  std::vector<SlReading> bad;
  for (auto r : readings) {
    if (r.name == "orientation") continue;
    const double t = static_cast<double>(r.time_ns) * 1e-9 - 1.7e9;
    if (r.name == "wrist motion" && t > 0.9 && t < 1.4) continue;
    bad.push_back(std::move(r));
  }
  write_sensorlogger_zip(dir + "/bad.zip", bad, {{"platform", "ios"}});
  const auto report = run_doctor(dir + "/bad.zip", 0.5);
  EXPECT_NE(report.text.find("problem: no Orientation.csv: turn on Orientation"), std::string::npos)
      << report.text;
  EXPECT_NE(report.text.find("problem: wrist motion: 1 gaps"), std::string::npos) << report.text;
  EXPECT_GE(report.problems, 2);
}

TEST(Doctor, ReadsALiveRecordingToo) {
  const std::string dir = ::testing::TempDir() + "/sl_doctor_csv";
  std::filesystem::create_directories(dir);
  const auto packets = session_packets();
  {
    PacketRecorder recorder(dir + "/packets.csv");
    for (const auto& p : packets) recorder.add(p);
    recorder.close();
  }
  const auto report = run_doctor(dir + "/packets.csv", 0.5);
  EXPECT_EQ(report.problems, 0) << report.text;
  EXPECT_NE(report.text.find("right_phone: 50 readings, 30.0 Hz"), std::string::npos)
      << report.text;
}

}  // namespace
}  // namespace mp::live

// The `live` socket loop (docs/method.md §11).
#include "live/live_job.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "body/body_model.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/log.h"
#include "infer/model.h"
#include "infer/physics_hook.h"
#include "infer/translation.h"
#include "live/message_sources.h"
#include "live/outputs.h"
#include "live/sensorlogger.h"
#include "live/sensorlogger_recording.h"
#include "live/sockets.h"

namespace mp::live {

namespace {

constexpr int kPollMs = 10;                // socket wait per loop, ms
constexpr int kMaxDatagramsPerPoll = 512;  // then the ticks run, so a flood cannot stall output
constexpr double kStatusEvery_s = 10;      // a status line on stderr this often

// Shown by Sensor Logger (a 499 answer's text, once per recording) while calibrating (§11.3).
std::string calibration_instructions(double seconds) {
  char text[400];
  std::snprintf(
      text, sizeof text,
      "MobilePoser is calibrating. 1) Hold the phone upright, screen facing forward (away "
      "from you), top edge up, still for %g s. 2) Then stand in a T-pose (arms "
      "straight out to the sides) for %g s. Poses start after that.",
      seconds, seconds);
  return text;
}

std::string beside(const std::string& path, const std::string& name) {
  const auto parent = std::filesystem::path(path).parent_path();
  return parent.empty() ? name : (parent / name).string();
}

}  // namespace

void LiveOptions::validate() const {
  MP_CHECK_INPUT(duration_s >= 0,
                 "live: --duration " + std::to_string(duration_s) + ": must be >= 0");
  MP_CHECK_INPUT(idle_exit_s >= 0,
                 "live: --idle-exit " + std::to_string(idle_exit_s) + ": must be >= 0");
  MP_CHECK_INPUT(!(low_latency && session.compat),
                 "live: --low-latency cannot be combined with --compat");
  parse_endpoint(listen, "--listen", true);
  MP_CHECK_INPUT(
      (sensorlogger.empty() ? 0 : 1) + (mqtt.empty() ? 0 : 1) + (recording.empty() ? 0 : 1) <= 1,
      "live: --sensorlogger, --mqtt and a recording: give at most one");
  if (!sensorlogger.empty()) parse_endpoint(sensorlogger, "--sensorlogger", false);
  if (!mqtt.empty()) parse_endpoint(mqtt, "--mqtt", false);
  parse_sites(sites);
  parse_conventions(conventions);
  if (!send.empty()) parse_endpoint(send, "--send", false);
  if (!unity.empty()) parse_endpoint(unity, "--unity", false);
  session.validate();
  if (physics) physics_options.validate();
}

LiveSummary run_live(const LiveOptions& options) {
  options.validate();
  MP_CHECK_INPUT(!options.weights.empty(),
                 "live: --weights: missing; give a model file (.pth or .npz)");
  const auto model = infer::load_model(options.weights);
  const auto body = body::BodyModel::load(options.body_model);
  std::unique_ptr<physics::PhysicsOptimizer> optimizer;
  if (options.physics) optimizer = infer::make_physics_optimizer(*body, options.physics_options);
  infer::StreamingOptions streaming;
  streaming.compat = options.session.compat;
  streaming.low_latency = options.low_latency;
  streaming.rest_feet = infer::rest_feet(*body);
  streaming.physics.optimizer = optimizer.get();
  const infer::StreamingPipeline pipeline(model, infer::floor_height(*body), streaming);
  return run_live(options, pipeline);
}

LiveSummary run_live(const LiveOptions& options, const infer::StreamingPipeline& pipeline) {
  options.validate();
  auto session_options = options.session;
  if (!options.calibration_file.empty())
    session_options.calibration = load_calibration(options.calibration_file);
  const auto listen = parse_endpoint(options.listen, "--listen", true);

  // Everything that can fail on bad flags fails before the first packet.
  SensorLoggerOptions sl_options;
  sl_options.sites = parse_sites(options.sites);
  sl_options.conventions = parse_conventions(options.conventions);
  std::unique_ptr<UdpReceiver> receiver;
  std::unique_ptr<MessageSource> source;
  if (!options.sensorlogger.empty()) {
    source = make_http_push_server(parse_endpoint(options.sensorlogger, "--sensorlogger", false),
                                   "--sensorlogger", sl_options.max_body_bytes);
  } else if (!options.mqtt.empty()) {
    source = make_mqtt_subscriber(parse_endpoint(options.mqtt, "--mqtt", false), options.mqtt_topic,
                                  "--mqtt");
  } else if (options.recording.empty()) {
    receiver = std::make_unique<UdpReceiver>(listen, "--listen");
  }
  std::vector<SlTimedMessage> recorded;
  if (!options.recording.empty())
    recorded = recording_messages(read_sensorlogger_recording(options.recording), 0.2);
  std::unique_ptr<UdpSender> sender;
  int send_port = 0;
  if (!options.send.empty()) {
    const auto e = parse_endpoint(options.send, "--send", false);
    sender = std::make_unique<UdpSender>(e.host, "--send");
    send_port = e.first_port;
  }
  std::unique_ptr<TcpTextServer> unity;
  if (!options.unity.empty())
    unity =
        std::make_unique<TcpTextServer>(parse_endpoint(options.unity, "--unity", false), "--unity");
  std::unique_ptr<PacketRecorder> recorder;
  if (!options.record.empty()) recorder = std::make_unique<PacketRecorder>(options.record);
  if (!options.out.empty()) core::AtomicFile probe(options.out);  // folder exists and is writable

  LiveSummary summary;
  summary.listen = source                       ? source->describe()
                   : !options.recording.empty() ? options.recording
                                                : options.listen;
  if (source) summary.ports = {source->port()};
  if (receiver) summary.ports = receiver->ports();
  summary.latency_frames = pipeline.latency_frames();
  summary.mode =
      options.low_latency ? "low latency" : (options.session.compat ? "window, compat" : "window");
  if (options.physics) summary.mode += ", physics";

  FrameCollector collector;
  LiveSession session(pipeline, session_options, [&](const LiveFrame& frame) {
    if (!options.out.empty()) collector.add(frame);
    if (sender) sender->send(send_port, frame_json(frame));
    if (unity) unity->broadcast(unity_text(frame.output));
  });
  std::string calibration_path = options.calibration_out;
  if (calibration_path.empty()) {
    calibration_path = !options.out.empty()      ? beside(options.out, "calibration.json")
                       : !options.record.empty() ? beside(options.record, "calibration.json")
                                                 : "calibration.json";
  }
  session.on_calibrated = [&](const Calibration& c) {
    save_calibration(calibration_path, c);
    summary.calibration_written = calibration_path;
    core::log_info("live: wrote " + calibration_path);
  };

  const double start = steady_seconds();
  std::unique_ptr<SensorLoggerAdapter> adapter;
  if (source || !options.recording.empty()) {
    adapter = std::make_unique<SensorLoggerAdapter>(sl_options, [&](const DevicePacket& packet,
                                                                    double receive_s) {
      session.receive_packet(packet, receive_s);
      if (recorder) {
        recorder->add({receive_s - start, static_cast<int>(packet.device), format_packet(packet)});
      }
    });
    if (source && !session_options.calibration)
      source->set_answer(499, calibration_instructions(session_options.calibrate_seconds));
  }

  std::string ports_text = summary.ports.empty() ? "" : std::to_string(summary.ports.front());
  if (summary.ports.size() > 1) ports_text += "-" + std::to_string(summary.ports.back());
  const std::string where = source                       ? source->describe()
                            : !options.recording.empty() ? "recording " + options.recording
                                                         : "UDP " + listen.host + ":" + ports_text;
  core::log_info(std::string(options.recording.empty() ? "live: listening on " : "live: ") + where +
                 " (" + summary.mode + ", latency " + std::to_string(summary.latency_frames) +
                 " frames)" +
                 (session_options.calibration ? "" : "; calibration starts with the first packet"));
  if (options.on_listening) options.on_listening(summary.ports);

  double last_packet = start, last_status = start;
  bool any_input = false, answered_streaming = false;
  int64_t status_frames = 0;
  if (!options.recording.empty()) {
    // Offline: the session decides every tick from device time alone, so no waiting is needed;
    // the reorder wait runs on the recorded receive clock, as it does live.
    for (const auto& m : recorded) {
      if (core::interrupted()) break;
      adapter->flush(start + m.send_s);
      adapter->receive(m.body, start + m.send_s);
      session.process();
    }
    summary.stop_reason = core::interrupted() ? "Ctrl-C" : "end of recording";
  }
  // One poll of the input; what it hands over goes through the session. input_seen_s: the
  // steady time up to which everything received has been handed over.
  double input_seen_s = start;
  auto poll_input = [&](int wait_ms) {
    int n = 0;
    if (source) {
      // The reorder wait runs on the receive clock: a held message has waited until this one
      // arrived, however long it sat in the queue.
      n = source->poll(wait_ms, kMaxDatagramsPerPoll, [&](std::string_view body, double receive_s) {
        adapter->flush(receive_s);
        adapter->receive(body, receive_s);
      });
      input_seen_s = source->seen_until();
      adapter->flush(input_seen_s);
    } else {
      double last_receive_s = input_seen_s;
      n = receiver->poll(
          wait_ms, kMaxDatagramsPerPoll,
          [&](std::string_view bytes, size_t size, int port_index, double receive_s) {
            last_receive_s = receive_s;
            session.receive(bytes, size, receive_s);
            if (recorder && size == bytes.size() && size <= kMaxPacketBytes &&
                is_valid_utf8(bytes)) {
              recorder->add({receive_s - start, port_index, std::string(bytes)});
            }
          });
      input_seen_s = n < kMaxDatagramsPerPoll ? steady_seconds() : last_receive_s;
    }
    if (n > 0) {
      last_packet = steady_seconds();
      any_input = true;
    }
    session.process();
    return n;
  };
  while (options.recording.empty()) {
    const double now = steady_seconds();
    if (core::interrupted()) {
      summary.stop_reason = "Ctrl-C";
      break;
    }
    if (options.duration_s > 0 && now - start >= options.duration_s) {
      summary.stop_reason = "--duration";
      break;
    }
    const int n = poll_input(kPollMs);
    // Idle only when a poll found nothing waiting: a loop that was busy running ticks has input
    // queued, and stopping then would lose it. Counted from the first packet: waiting for the
    // app to start is not idling.
    if (options.idle_exit_s > 0 && any_input && n == 0 &&
        steady_seconds() - last_packet >= options.idle_exit_s) {
      summary.stop_reason = "--idle-exit";
      break;
    }
    if (source && !answered_streaming && session.phase() == Phase::kStreaming) {
      source->set_answer(200, "ok");
      answered_streaming = true;
    }
    if (unity) unity->accept_clients();
    if (now - last_status >= kStatusEvery_s) {
      const auto& c = session.counters();
      char line[160];
      std::snprintf(line, sizeof line, "live: %lld frames (%.1f/s), combo %s, %lld datagrams",
                    static_cast<long long>(c.emitted),
                    (c.emitted - status_frames) / (now - last_status),
                    session.combo().empty() ? "none" : session.combo().c_str(),
                    static_cast<long long>(c.datagrams));
      core::log_info(line);
      last_status = now;
      status_frames = c.emitted;
    }
  }
  // What had arrived when the loop stopped (Ctrl-C, --duration) is still used: nothing received
  // is lost. Only that: a sender that keeps sending does not hold the stop up.
  if (options.recording.empty()) {
    const double stopped_s = steady_seconds();
    while (input_seen_s < stopped_s && poll_input(0) > 0) {
    }
  }
  if (adapter) {
    adapter->finish();
    summary.sensorlogger_counts = adapter->counters().describe();
    if (source && source->dropped() > 0)
      summary.sensorlogger_counts +=
          "; " + std::to_string(source->dropped()) + " dropped by a full queue";
    summary.conventions = adapter->conventions_found();
  }
  session.finish();
  summary.wall_s = steady_seconds() - start;
  summary.counters = session.counters();
  summary.latency_median_ms = percentile(summary.counters.latency_ms, 0.5);
  summary.latency_p99_ms = percentile(summary.counters.latency_ms, 0.99);
  for (int d = 0; d < kNumDevices; ++d) {
    const double span = summary.counters.last_t[d] - summary.counters.first_t[d];
    if (summary.counters.samples[d] > 1 && span > 0)
      summary.rate_hz[d] = (summary.counters.samples[d] - 1) / span;
  }
  if (!options.out.empty()) {
    if (collector.write(options.out, session_options.fps)) {
      summary.out = options.out;
      summary.written_frames = collector.size();
    } else {
      core::log_warning("live: no frame was emitted; " + options.out + " not written");
    }
  }
  if (recorder) {
    recorder->close();
    summary.record = options.record;
    summary.recorded_packets = recorder->count();
  }
  return summary;
}

std::string format_summary(const LiveSummary& s) {
  const auto& c = s.counters;
  char line[256];
  std::string out;
  std::snprintf(line, sizeof line,
                "live (%s, stopped by %s after %.1f s): %lld frames out, %lld datagrams, %lld "
                "calibration ticks, "
                "%lld paused ticks, %lld combo switches\n",
                s.mode.c_str(), s.stop_reason.c_str(), s.wall_s, static_cast<long long>(c.emitted),
                static_cast<long long>(c.datagrams), static_cast<long long>(c.calibration_ticks),
                static_cast<long long>(c.paused_ticks), static_cast<long long>(c.combo_switches));
  out += line;
  std::string faults;
  for (int f = 0; f < kNumFaults; ++f) {
    faults += std::string(f ? ", " : "") + fault_name(static_cast<Fault>(f)) + " " +
              std::to_string(c.faults[f]);
  }
  out += "  ignored: " + faults + "\n";
  std::string rates;
  for (int d = 0; d < kNumDevices; ++d) {
    if (c.samples[d] == 0) continue;
    std::snprintf(line, sizeof line, "%s%s %lld samples %.1f Hz", rates.empty() ? "" : ", ",
                  device_name(static_cast<Device>(d)), static_cast<long long>(c.samples[d]),
                  s.rate_hz[d]);
    rates += line;
  }
  out += "  devices: " + (rates.empty() ? std::string("none") : rates) + "\n";
  std::snprintf(
      line, sizeof line,
      "  latency packet-in -> pose-out: median %.2f ms, p99 %.2f ms (+ %d frames look-ahead)\n",
      s.latency_median_ms, s.latency_p99_ms, s.latency_frames);
  out += line;
  if (!s.sensorlogger_counts.empty()) {
    out += "  sensorlogger: " + s.sensorlogger_counts + "\n";
    for (const auto& found : s.conventions) out += "  conventions: " + found + "\n";
  }
  return out;
}

}  // namespace mp::live

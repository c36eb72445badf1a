# The live path: the app's wire format, per-device clocks and resampling, calibration, combo
# switching, sockets, outputs, recording and replay (docs/method.md §11, D19); Sensor Logger's
# HTTP Push and MQTT as sources (docs/sensor-logger.md).
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
pkg_check_modules(MOSQUITTO REQUIRED IMPORTED_TARGET libmosquitto)
mp_library(live
  SOURCES packet.cpp slot_map.cpp device_stream.cpp calibration.cpp combo_tracker.cpp session.cpp
          outputs.cpp sockets.cpp live_job.cpp replay.cpp sensorlogger.cpp sensorlogger_conventions.cpp
          sensorlogger_messages.cpp
          sensorlogger_recording.cpp message_sources.cpp doctor.cpp
  DEPS mp::infer Eigen3::Eigen
  PRIVATE_DEPS PkgConfig::CPP_HTTPLIB PkgConfig::MOSQUITTO)
mp_use_torch_pch(mp_live)

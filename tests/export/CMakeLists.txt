mp_test(export
  SOURCES onnx_model_test.cpp onnx_runtime_test.cpp export_job_test.cpp
  DEPS mp::export)

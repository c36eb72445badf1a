# Deployment formats: the whole pipeline as ONNX (ONNX 1.12 protobuf classes, checker and shape
# inference from libonnx-dev), run in ONNX Runtime through node for the checks and `bench export`.
find_package(Protobuf REQUIRED)
find_package(ONNX REQUIRED)
mp_library(export
  SOURCES detail/graph_builder.cpp onnx_model.cpp onnx_runtime.cpp export_job.cpp
  DEPS mp::infer mp::models mp_torch onnx onnx_proto)
mp_use_torch_pch(mp_export)

// The frame fields of the project's HDF5 dataset
// (docs/architecture.md "Data formats the project owns") and the conversion of a SequenceRecord's
// tensors to their stored form, shared by the writer (dataset_writer.cpp) and the reader
// (dataset_reader.cpp). Only src/io includes it.
#pragma once

#include <ATen/core/Tensor.h>
#include <hdf5.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "io/dataset_file.h"

namespace mp::io::detail {

struct FieldSpec {
  const char* name;                 // "acc": stored as /frames/acc
  std::vector<hsize_t> frame_dims;  // one frame's dims
  bool is_u8;                       // uint8, else float32
};

constexpr size_t kNumFields = 7;

// acc, ori, pose, tran, joints, contact, present: the order of the file's fields everywhere.
const std::vector<FieldSpec>& field_specs();
// kBadInput "unknown dataset field '<name>'".
const FieldSpec& field_spec(const std::string& name);
// {frames, frame_dims...}
std::vector<int64_t> field_shape(const FieldSpec& spec, int64_t frames);

// The record's tensors in field_specs() order.
std::array<const at::Tensor*, kNumFields> record_fields(const SequenceRecord& record);

// `tensor` checked against [frames, frame_dims...] (kBadInput "<sequence>: <name>: expected
// shape ...") and converted to the stored dtype, contiguous.
at::Tensor prepare(const at::Tensor& tensor, const FieldSpec& spec, int64_t frames,
                   const std::string& sequence);

}  // namespace mp::io::detail

// The dataset's frame fields and their stored form (io/detail/dataset_fields.h).
#include "io/detail/dataset_fields.h"

#include <ATen/ATen.h>

#include "core/error.h"
#include "core/tensor_check.h"

namespace mp::io::detail {

const std::vector<FieldSpec>& field_specs() {
  static const std::vector<FieldSpec> specs = {
      {"acc", {kNumSlots, 3}, false}, {"ori", {kNumSlots, 3, 3}, false},
      {"pose", {24, 3, 3}, false},    {"tran", {3}, false},
      {"joints", {24, 3}, false},     {"contact", {2}, true},
      {"present", {kNumSlots}, true}};
  return specs;
}

const FieldSpec& field_spec(const std::string& name) {
  for (const auto& spec : field_specs()) {
    if (name == spec.name) return spec;
  }
  throw Error::bad_input("unknown dataset field '" + name + "'");
}

std::vector<int64_t> field_shape(const FieldSpec& spec, int64_t frames) {
  std::vector<int64_t> shape{frames};
  for (hsize_t d : spec.frame_dims) shape.push_back(static_cast<int64_t>(d));
  return shape;
}

std::array<const at::Tensor*, kNumFields> record_fields(const SequenceRecord& record) {
  return {&record.acc,    &record.ori,     &record.pose,   &record.tran,
          &record.joints, &record.contact, &record.present};
}

at::Tensor prepare(const at::Tensor& tensor, const FieldSpec& spec, int64_t frames,
                   const std::string& sequence) {
  try {
    MP_CHECK_SHAPE(tensor, field_shape(spec, frames), spec.name);
  } catch (const Error& e) {
    throw e.with_file(sequence);
  }
  return tensor.to(spec.is_u8 ? at::kByte : at::kFloat).contiguous();
}

}  // namespace mp::io::detail

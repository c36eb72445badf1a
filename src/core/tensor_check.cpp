// Shape checks.
#include "core/tensor_check.h"

#include <sstream>

namespace mp::core {

std::string shape_string(const std::vector<int64_t>& dims) {
  std::ostringstream out;
  out << '[';
  const char* names[] = {"N", "M", "K", "L"};
  int unnamed = 0;
  for (size_t i = 0; i < dims.size(); ++i) {
    if (i) out << ',';
    if (dims[i] < 0) {
      out << names[unnamed < 4 ? unnamed : 3];
      ++unnamed;
    } else {
      out << dims[i];
    }
  }
  out << ']';
  return out.str();
}

std::string shape_string(const at::Tensor& tensor) {
  if (!tensor.defined()) return "undefined";
  return shape_string(std::vector<int64_t>(tensor.sizes().begin(), tensor.sizes().end()));
}

void check_shape(const at::Tensor& tensor, const std::vector<int64_t>& dims,
                 const std::string& where) {
  bool ok = tensor.defined() && tensor.dim() == static_cast<int64_t>(dims.size());
  for (size_t i = 0; ok && i < dims.size(); ++i) {
    if (dims[i] >= 0 && tensor.size(static_cast<int64_t>(i)) != dims[i]) ok = false;
  }
  if (!ok) {
    throw Error::bad_input(where + ": expected shape " + shape_string(dims) + ", found " +
                           shape_string(tensor));
  }
}

}  // namespace mp::core

// mp::Error helpers.
#include "core/error.h"

namespace mp {

Error Error::with_file(const std::string& path) const {
  const std::string message = what();
  if (path.empty() || message.rfind(path + ":", 0) == 0) return *this;
  return Error(kind_, path + ": " + message);
}

}  // namespace mp

// AtomicFile.
#include "core/atomic_file.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <system_error>

#include "core/error.h"

namespace mp::core {
namespace fs = std::filesystem;

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)), temp_path_(path_ + ".tmp") {
  const fs::path parent = fs::path(path_).parent_path();
  const std::string dir = parent.empty() ? "." : parent.string();
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw Error::bad_input(path_ + ": cannot write: folder '" + dir + "' does not exist");
  }
  if (access(dir.c_str(), W_OK) != 0) {
    throw Error::bad_input(path_ + ": cannot write: folder '" + dir + "' is not writable");
  }
  if (fs::is_directory(path_, ec)) {
    throw Error::bad_input(path_ + ": cannot write: it is a folder");
  }
  fs::remove(temp_path_, ec);
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_path_, ec);
  }
}

void AtomicFile::commit() {
  std::error_code ec;
  fs::rename(temp_path_, path_, ec);
  if (ec)
    throw Error::bad_input(path_ + ": cannot rename from " + temp_path_ + ": " + ec.message());
  committed_ = true;
}

void write_file_atomically(const std::string& path, const char* bytes, size_t size) {
  AtomicFile file(path);
  {
    std::ofstream out(file.temp_path(), std::ios::binary | std::ios::trunc);
    out.write(bytes, static_cast<std::streamsize>(size));
    out.close();
    if (!out) throw Error::bad_input(path + ": cannot write");
  }
  file.commit();
}

void create_directories(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw Error::bad_input(dir + ": cannot create folder" + (ec ? ": " + ec.message() : ""));
  }
}

}  // namespace mp::core

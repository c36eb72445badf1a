// NpzReader and NpzWriter: key <-> "<key>.npy" member naming and error context on top of the
// zip layer (detail/zip.cpp) and the npy codec (npy.cpp).
#include "io/npz.h"

#include <algorithm>

#include "core/error.h"
#include "io/detail/zip.h"

namespace mp::io {
namespace {

constexpr char kSuffix[] = ".npy";
constexpr size_t kSuffixSize = 4;

bool ends_with_suffix(const std::string& name) {
  return name.size() > kSuffixSize &&
         name.compare(name.size() - kSuffixSize, kSuffixSize, kSuffix) == 0;
}

}  // namespace

NpzReader::NpzReader(const std::string& path)
    : path_(path), zip_(std::make_shared<const detail::ZipReader>(path)) {}

std::vector<std::string> NpzReader::keys() const {
  // numpy's NpzFile names a member by its name without ".npy", other members by their name.
  std::vector<std::string> keys;
  for (const std::string& name : zip_->names()) {
    keys.push_back(ends_with_suffix(name) ? name.substr(0, name.size() - kSuffixSize) : name);
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return keys;
}

std::string NpzReader::member_name(const std::string& key) const {
  if (zip_->contains(key + kSuffix)) return key + kSuffix;
  return zip_->contains(key) ? key : std::string();
}

bool NpzReader::has(const std::string& key) const { return !member_name(key).empty(); }

NpyArray NpzReader::read(const std::string& key) const {
  const std::string member = member_name(key);
  if (member.empty()) {
    std::string found;
    for (const std::string& k : keys()) found += (found.empty() ? "" : ", ") + k;
    throw Error::bad_input(path_ + ": " + key + ": missing; found keys [" + found + "]");
  }
  const std::vector<uint8_t> bytes = zip_->read(member);
  return parse_npy(bytes.data(), bytes.size(), path_ + ": " + key);
}

at::Tensor NpzReader::tensor(const std::string& key) const { return read(key).to_tensor(); }

at::Tensor NpzReader::float_tensor(const std::string& key) const { return read(key).to_float(); }

NpzWriter::NpzWriter(const std::string& path, bool compress)
    : zip_(std::make_unique<detail::ZipWriter>(path, compress)) {}

NpzWriter::~NpzWriter() = default;
NpzWriter::NpzWriter(NpzWriter&&) noexcept = default;
NpzWriter& NpzWriter::operator=(NpzWriter&&) noexcept = default;

void NpzWriter::add(const std::string& key, const at::Tensor& tensor) {
  add_npy(key, encode_npy(tensor));
}

void NpzWriter::add_npy(const std::string& key, std::vector<uint8_t> npy_bytes) {
  MP_CHECK(zip_ != nullptr, "NpzWriter used after move");
  if (key.empty()) throw Error::bad_input("NpzWriter: empty key");
  zip_->add(key + kSuffix, std::move(npy_bytes));
}

void NpzWriter::add_string(const std::string& key, const std::string& value, bool as_bytes) {
  add_npy(key, encode_npy_strings({value}, as_bytes));
}

void NpzWriter::close() {
  MP_CHECK(zip_ != nullptr, "NpzWriter used after move");
  zip_->close();
}

}  // namespace mp::io

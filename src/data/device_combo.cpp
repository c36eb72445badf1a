// Device combos.
#include "data/device_combo.h"

#include <algorithm>
#include <sstream>

#include "core/error.h"

namespace mp::data {

std::array<bool, kNumSlots> DeviceCombo::mask() const {
  std::array<bool, kNumSlots> m{};
  for (int s : slots) m[s] = true;
  return m;
}

namespace {
std::string name_of(const std::vector<int>& slots) {
  std::string name;
  for (int s : slots) name += (name.empty() ? "" : "_") + std::string(slot_names()[s]);
  return name;
}
}  // namespace

const std::vector<DeviceCombo>& default_combos() {
  static const std::vector<DeviceCombo> combos = [] {
    const std::vector<std::vector<int>> slots = {{0, 3, 4}, {1, 3, 4}, {0, 2, 4}, {1, 2, 4},
                                                 {0, 2},    {0, 3},    {1, 2},    {1, 3},
                                                 {2, 4},    {3, 4},    {2},       {3}};
    std::vector<DeviceCombo> out;
    for (const auto& s : slots) out.push_back({name_of(s), s});
    return out;
  }();
  return combos;
}

std::vector<DeviceCombo> up_to_three_device_combos() {
  std::vector<DeviceCombo> out;
  for (int size = 1; size <= 3; ++size) {
    for (int bits = 1; bits < (1 << kNumSlots); ++bits) {
      if (__builtin_popcount(bits) != size) continue;
      std::vector<int> slots;
      for (int s = 0; s < kNumSlots; ++s) {
        if (bits & (1 << s)) slots.push_back(s);
      }
      out.push_back({name_of(slots), slots});
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const DeviceCombo& a, const DeviceCombo& b) {
    return a.slots.size() != b.slots.size() ? a.slots.size() < b.slots.size() : a.slots < b.slots;
  });
  return out;
}

std::vector<DeviceCombo> plausible_combos() {
  std::vector<DeviceCombo> out;
  for (const char* name :
       {"lw_rw_h", "rw_lp_rp", "lw_rw_rp", "lw_rp_h", "rw_rp_h", "lw_lp_rp", "lw_rw_lp", "lw_lp_h",
        "rw_lp_h", "lw_rw",    "lw_lp",    "lw_rp",   "lw_h",    "rw_lp",    "rw_rp",    "rw_h",
        "lp_rp",   "lp_h",     "rp_h",     "lw",      "rw",      "lp",       "rp",       "h"}) {
    out.push_back(parse_combo(name));
  }
  return out;
}

DeviceCombo parse_combo(const std::string& name) {
  std::vector<int> slots;
  std::stringstream parts(name);
  for (std::string part; std::getline(parts, part, '_');) {
    const auto& names = slot_names();
    const auto it =
        std::find_if(names.begin(), names.end(), [&](const char* n) { return part == n; });
    if (it == names.end()) {
      throw Error::bad_input("device combo '" + name + "': unknown slot '" + part +
                             "' (slots: lw, rw, lp, rp, h)");
    }
    const int slot = static_cast<int>(it - names.begin());
    if (std::find(slots.begin(), slots.end(), slot) != slots.end()) {
      throw Error::bad_input("device combo '" + name + "': slot '" + part + "' repeated");
    }
    slots.push_back(slot);
  }
  if (slots.empty()) throw Error::bad_input("device combo '" + name + "': no slots");
  std::sort(slots.begin(), slots.end());
  return {name_of(slots), slots};
}

std::vector<DeviceCombo> combos_from_names(const std::vector<std::string>& names) {
  if (names.empty() || (names.size() == 1 && names[0] == "default")) return default_combos();
  if (names.size() == 1 && names[0] == "up_to_3") return up_to_three_device_combos();
  if (names.size() == 1 && names[0] == "plausible") return plausible_combos();
  std::vector<DeviceCombo> out;
  for (const auto& n : names) out.push_back(parse_combo(n));
  return out;
}

}  // namespace mp::data

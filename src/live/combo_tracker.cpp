// Combo switching of the live path (D19).
#include "live/combo_tracker.h"

#include "core/error.h"
#include "data/sensor_set.h"

namespace mp::live {

std::optional<data::DeviceCombo> trained_combo_of(const std::array<bool, data::kNumSlots>& slots) {
  for (const auto& c : data::default_combos()) {
    if (c.mask() == slots) return c;
  }
  return std::nullopt;
}

std::string slot_set_name(const std::array<bool, data::kNumSlots>& slots) {
  std::string name;
  for (int s = 0; s < data::kNumSlots; ++s) {
    if (slots[s]) name += (name.empty() ? "" : "_") + std::string(data::slot_names()[s]);
  }
  return name.empty() ? "none" : name;
}

ComboTracker::ComboTracker(const std::string& fixed) {
  if (fixed.empty()) return;
  const auto parsed = data::parse_combo(fixed);
  fixed_ = trained_combo_of(parsed.mask());
  MP_CHECK_INPUT(fixed_.has_value(),
                 "live: --combo " + fixed + ": not one of the 12 trained combos");
}

bool ComboTracker::update(const std::array<bool, data::kNumSlots>& active) {
  std::optional<data::DeviceCombo> next;
  std::string reason;
  bool any = false;
  for (bool a : active) any = any || a;
  if (fixed_) {
    std::string missing;
    for (int s : fixed_->slots) {
      if (!active[s]) missing += (missing.empty() ? "" : "_") + std::string(data::slot_names()[s]);
    }
    if (missing.empty()) {
      next = fixed_;
    } else {
      reason = "combo " + fixed_->name + " needs " + missing;
    }
  } else if (!any) {
    reason = "no device";
  } else {
    next = trained_combo_of(active);
    if (!next) reason = "slots " + slot_set_name(active) + " are not a trained combo";
  }
  const bool changed = !started_ || next.has_value() != combo_.has_value() ||
                       (next && next->name != combo_->name) || (!next && reason != reason_);
  started_ = true;
  combo_ = next;
  reason_ = reason;
  return changed;
}

}  // namespace mp::live
